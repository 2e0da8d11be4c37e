//! The seeded normal stream and the measurement noise built on it.
#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // step counts from durations, f32 from f64
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic, clippy::needless_range_loop)]

mod common;
use common::Float;
use nalgebra::Vector3;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use safb_core::{Error, MeasurementNoise, NoiseLevels, NormalStream, State};

/// Mean and (n − 1) variance, accumulated in f64.
fn moments(xs: impl Iterator<Item = f64>) -> (f64, f64, usize) {
    let (mut n, mut sum, mut sum2) = (0usize, 0.0, 0.0);
    for x in xs {
        n += 1;
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / n as f64;
    (mean, (sum2 - n as f64 * mean * mean) / (n as f64 - 1.0), n)
}

fn stream_is_standard_normal<T: Float>() {
    const N: usize = 200_000;
    let mut s = NormalStream::new(12345);
    let (mean, var, n) = moments((0..N).map(|_| s.sample::<T>().to()));
    assert_eq!(n, N);
    assert!(mean.abs() < 4.0 / (N as f64).sqrt(), "mean {mean}");
    assert!((var - 1.0).abs() < 0.01, "variance {var}");
    // The tails are there too: P(|n| > 3) = 0.27 %.
    let mut s = NormalStream::new(12345);
    let tail = (0..N).filter(|_| s.sample::<T>().to().abs() > 3.0).count() as f64 / N as f64;
    assert!((tail - 0.0027).abs() < 0.0006, "tail fraction {tail}");
}
for_both_floats!(stream_is_standard_normal);

/// The first `N` Box–Muller pairs rebuilt from the raw generator words
/// (xoshiro256++ seeded by SplitMix64, `rand_xoshiro`'s `seed_from_u64`)
/// with std math: u = ((w >> 11) + 1)/2⁵³ ∈ (0, 1], r = √(−2 ln u1),
/// (r cos 2πu2, r sin 2πu2).
fn independent_pairs<const N: usize>(seed: u64) -> [(f64, f64); N] {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let u = |x: u64| ((x >> 11) + 1) as f64 / 2f64.powi(53);
    core::array::from_fn(|_| {
        let u1 = u(rng.next_u64());
        let u2 = u(rng.next_u64());
        assert!(u1 > 0.0 && u1 <= 1.0 && u2 > 0.0 && u2 <= 1.0);
        let r = (-2.0 * u1.ln()).sqrt();
        let angle = 2.0 * std::f64::consts::PI * u2;
        (r * angle.cos(), r * angle.sin())
    })
}

/// The stream is the independent rebuild, value for value (to the last
/// bits the two math libraries may differ in), for a few seeds and the
/// first eight values: a change of generator, seeding or mapping shows
/// here. The narrow samples are the wide ones rounded.
fn fixed_seed_values_are_stable<T: Float>() {
    for seed in [0, 1, 42, u64::MAX] {
        let mut s = NormalStream::new(seed);
        for (k, (n1, n2)) in independent_pairs::<4>(seed).into_iter().enumerate() {
            let (a, b) = (s.next_f64(), s.next_f64());
            assert!((a - n1).abs() < 1e-15, "seed {seed}, pair {k}: {a} vs {n1}");
            assert!((b - n2).abs() < 1e-15, "seed {seed}, pair {k}: {b} vs {n2}");
        }
        let a = NormalStream::new(seed).next_f64();
        let mut s = NormalStream::new(seed);
        assert_eq!(s.sample::<T>(), T::f(a), "seed {seed}");
    }
}
for_both_floats!(fixed_seed_values_are_stable);

fn same_seed_same_sequence_and_f32_is_f64_rounded<T: Float>() {
    let mut a = NormalStream::new(7);
    let mut b = NormalStream::new(7);
    let mut wide = NormalStream::new(7);
    let mut other = NormalStream::new(8);
    let mut differ = 0;
    for _ in 0..10_001 {
        let x = a.sample::<T>();
        assert_eq!(x.to().to_bits(), b.sample::<T>().to().to_bits());
        let w = wide.next_f64();
        assert_eq!(x.to().to_bits(), T::f(w).to().to_bits(), "not the f64 draw rounded");
        if other.sample::<T>() != x {
            differ += 1;
        }
    }
    assert!(differ > 10_000, "seeds 7 and 8 agree on {} draws", 10_001 - differ);
    // f32 and f64 streams of a seed, side by side.
    let mut s32 = NormalStream::new(99);
    let mut s64 = NormalStream::new(99);
    for _ in 0..1_000 {
        assert_eq!(s32.sample::<f32>().to_bits(), (s64.sample::<f64>() as f32).to_bits());
    }
}
for_both_floats!(same_seed_same_sequence_and_f32_is_f64_rounded);

fn state<T: Float>() -> State<T> {
    State {
        attitude: Vector3::new(T::f(0.1), T::f(-0.2), T::f(0.3)),
        rates: Vector3::new(T::f(-0.0), T::f(0.5), T::f(-1.0)),
        position: Vector3::new(T::f(1.0), T::f(2.0), T::f(-3.0)),
        velocity: Vector3::new(T::f(0.25), T::f(-0.5), T::f(0.0)),
    }
}

fn groups<T: Float>(s: &State<T>) -> [Vector3<T>; 4] {
    [s.attitude, s.rates, s.position, s.velocity]
}

fn noise_has_the_set_levels<T: Float>() {
    const CALLS: usize = 50_000;
    let levels =
        NoiseLevels { angle: T::f(0.01), rate: T::f(0.05), position: T::f(0.02), velocity: T::f(0.1), seed: 3 };
    let sigmas = [0.01, 0.05, 0.02, 0.1];
    let x = state::<T>();
    let mut noise = MeasurementNoise::new(levels).unwrap();
    assert_eq!(noise.levels(), &levels);
    let mut sum = [[0.0f64; 3]; 4];
    let mut sum2 = [[0.0f64; 3]; 4];
    for _ in 0..CALLS {
        let m = noise.measure(&x);
        for (g, (mg, xg)) in groups(&m).iter().zip(groups(&x)).enumerate() {
            for i in 0..3 {
                let e = mg[i].to() - xg[i].to();
                sum[g][i] += e;
                sum2[g][i] += e * e;
            }
        }
    }
    let n = CALLS as f64;
    for g in 0..4 {
        for i in 0..3 {
            let mean = sum[g][i] / n;
            let sd = ((sum2[g][i] - n * mean * mean) / (n - 1.0)).sqrt();
            assert!((sd / sigmas[g] - 1.0).abs() < 0.02, "group {g} axis {i}: sd {sd} vs {}", sigmas[g]);
            assert!(mean.abs() < 5.0 * sigmas[g] / n.sqrt(), "group {g} axis {i}: mean {mean}");
        }
    }
}
for_both_floats!(noise_has_the_set_levels);

fn bits<T: Float>(s: &State<T>) -> Vec<u64> {
    s.to_paper_array().iter().map(|v| v.to().to_bits()).collect()
}

fn zero_levels_give_the_state_back<T: Float>() {
    let x = state::<T>();
    let mut noise = MeasurementNoise::new(NoiseLevels { seed: 11, ..NoiseLevels::<T>::default() }).unwrap();
    assert!(noise.levels().is_off());
    for _ in 0..100 {
        assert_eq!(bits(&noise.measure(&x)), bits(&x));
    }
    // A group off is returned exactly while the others are noisy.
    let mut noise = MeasurementNoise::new(NoiseLevels { position: T::f(0.1), ..NoiseLevels::<T>::default() }).unwrap();
    let m = noise.measure(&x);
    assert_eq!(bits(&State { position: x.position, ..m }), bits(&x));
    assert_ne!(m.position, x.position);
}
for_both_floats!(zero_levels_give_the_state_back);

fn twelve_draws_per_call_in_order<T: Float>() {
    let one = T::one();
    let all = NoiseLevels { angle: one, rate: one, position: one, velocity: one, seed: 5 };
    let mut noise = MeasurementNoise::new(all).unwrap();
    let mut reference = NormalStream::new(5);
    for _ in 0..3 {
        let m = noise.measure(&State::zeros());
        let expected: Vec<T> = (0..12).map(|_| reference.sample::<T>()).collect();
        let order = [m.attitude, m.rates, m.position, m.velocity];
        let got: Vec<T> = order.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        assert_eq!(got, expected);
    }
    // Switching the angle noise on does not shift the velocity noise.
    let only_velocity = NoiseLevels { velocity: one, seed: 5, ..NoiseLevels::default() };
    let mut a = MeasurementNoise::new(only_velocity).unwrap();
    let mut b = MeasurementNoise::new(NoiseLevels { angle: one, ..only_velocity }).unwrap();
    for _ in 0..10 {
        assert_eq!(a.measure(&State::zeros()).velocity, b.measure(&State::zeros()).velocity);
    }
}
for_both_floats!(twelve_draws_per_call_in_order);

#[allow(clippy::needless_pass_by_value)] // takes what the constructor returns
fn invalid_name<T>(r: Result<T, Error>) -> &'static str {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        Err(e) => panic!("wrong error {e:?}"),
        Ok(_) => panic!("accepted"),
    }
}

fn bad_levels_are_named<T: Float>() {
    type Setter<T> = fn(&mut NoiseLevels<T>, T);
    let fields: [(&str, Setter<T>); 4] = [
        ("noise.angle", |l, v| l.angle = v),
        ("noise.rate", |l, v| l.rate = v),
        ("noise.position", |l, v| l.position = v),
        ("noise.velocity", |l, v| l.velocity = v),
    ];
    for (name, set) in fields {
        for bad in [T::f(-0.1), T::f(f64::NAN), T::f(f64::INFINITY)] {
            let mut l = NoiseLevels::default();
            set(&mut l, bad);
            assert_eq!(invalid_name(l.validate()), name);
            assert_eq!(invalid_name(MeasurementNoise::new(l)), name);
        }
    }
    assert!(NoiseLevels::<T>::default().validate().is_ok());
}
for_both_floats!(bad_levels_are_named);

#[test]
fn levels_round_trip_through_serde() {
    let l = NoiseLevels::<f64> { angle: 0.01, rate: 0.02, position: 0.03, velocity: 0.04, seed: 9 };
    let json = serde_json::to_string(&l).unwrap();
    assert_eq!(serde_json::from_str::<NoiseLevels<f64>>(&json).unwrap(), l);
    let partial: NoiseLevels<f64> = serde_json::from_str(r#"{"rate": 0.5}"#).unwrap();
    assert_eq!(partial, NoiseLevels { rate: 0.5, ..NoiseLevels::default() });
    assert!(serde_json::from_str::<NoiseLevels<f64>>(r#"{"angel": 0.5}"#).is_err());
}
