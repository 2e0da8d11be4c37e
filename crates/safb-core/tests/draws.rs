//! The core's one generator as sweeps and studies use it: run seeds that
//! depend on (seed, run) alone, uniforms on the grid of `next_unit`, and the
//! sweep distributions' moments against their formulas.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::cast_precision_loss)]

use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use safb_core::{run_seed, Distribution, NormalStream};

/// SplitMix64's finaliser, written out again.
fn mix(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[test]
fn run_seed_is_the_documented_hash() {
    const G: u64 = 0x9E37_79B9_7F4A_7C15;
    for (seed, run) in [(0u64, 0u64), (7, 3), (u64::MAX, u64::MAX), (1, 1 << 40)] {
        let key = mix(seed.wrapping_add(G));
        assert_eq!(run_seed(seed, run), mix(key.wrapping_add(run.wrapping_add(1).wrapping_mul(G))));
    }
    // Distinct over runs and over seeds (a bijection of the run for a fixed seed).
    let mut seen: Vec<u64> = (0..10_000).map(|i| run_seed(5, i)).chain((0..10_000).map(|s| run_seed(s, 5))).collect();
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen.len(), 19_999); // run_seed(5, 5) twice
}

#[test]
fn next_unit_is_the_top_53_bits_of_xoshiro() {
    let mut stream = NormalStream::new(42);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    for _ in 0..1000 {
        let want = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        assert_eq!(stream.next_unit().to_bits(), want.to_bits());
    }
}

fn moments(d: Distribution, n: u64) -> (f64, f64, f64, f64) {
    let xs: Vec<f64> = (0..n).map(|i| d.sample(&mut NormalStream::new(run_seed(9, i)))).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, var.sqrt(), lo, hi)
}

#[test]
fn uniform_draws_have_the_uniform_moments() {
    let n = 20_000;
    let (mean, std, lo, hi) = moments(Distribution::Uniform { low: 0.5, high: 0.9 }, n);
    let sd = 0.4 / 12f64.sqrt();
    assert!((mean - 0.7).abs() < 4.0 * sd / (n as f64).sqrt(), "{mean}");
    assert!((std - sd).abs() < 0.02 * sd, "{std}");
    assert!((0.5..0.9).contains(&lo) && (0.5..0.9).contains(&hi) && lo < 0.501 && hi > 0.899);
}

#[test]
fn normal_draws_have_the_normal_moments_and_clip() {
    let n = 20_000;
    let (mean, std, _, _) = moments(Distribution::Normal { mean: 0.01, std: 0.002, low: None, high: None }, n);
    assert!((mean - 0.01).abs() < 4.0 * 0.002 / (n as f64).sqrt(), "{mean}");
    assert!((std - 0.002).abs() < 0.03 * 0.002, "{std}");
    let clipped = Distribution::Normal { mean: 0.65, std: 1.0, low: Some(0.3), high: Some(1.0) };
    let (_, _, lo, hi) = moments(clipped, 500);
    assert_eq!((lo, hi), (0.3, 1.0));
    // Φ(−0.35) of the draws sit on the lower clip.
    let at_low = (0..n).filter(|&i| clipped.sample(&mut NormalStream::new(run_seed(9, i))) == 0.3).count();
    assert!((at_low as f64 / n as f64 - 0.3632).abs() < 0.015, "{at_low}");
}

#[test]
fn the_studys_monte_carlo_draws_are_xoshiros_uniforms_in_order() {
    use safb_core::{study, Law};
    let runs = study::monte_carlo(Law::Tracking, 40, 2026);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64);
    for s in &runs {
        let p = s.params;
        let plant = [s.plant.mass, s.plant.inertia_x, s.plant.inertia_y, s.plant.inertia_z, s.plant.rotor_inertia];
        let nominal = [p.mass, p.inertia_x, p.inertia_y, p.inertia_z, p.rotor_inertia];
        for (got, x) in plant.into_iter().zip(nominal) {
            assert_eq!(got.unwrap().to_bits(), (x * uniform(0.7, 1.3)).to_bits());
        }
        for a in s.initial_state.attitude.iter() {
            assert_eq!(a.to_bits(), uniform(-0.3, 0.3).to_bits());
        }
    }
}
