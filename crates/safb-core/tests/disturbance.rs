//! External disturbances (constant, step, Gauss–Markov gust) and the
//! first-order motor lag.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic, clippy::needless_range_loop)]

mod common;
use common::Float;
use nalgebra::{Vector3, Vector4};
use safb_core::{Disturbance, DisturbanceProcess, Error, Gust, MotorLag, NormalStream, Wrench};

fn gust_components<T: Float>(w: &Wrench<T>) -> [f64; 6] {
    [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z].map(common::Float::to)
}

fn gust_is_stationary_gauss_markov<T: Float>() {
    const TICKS: usize = 200_000;
    let (dt, tau) = (0.01, 0.1);
    let sigma = [0.3, 0.3, 0.3, 0.02, 0.02, 0.02];
    let gust = Gust { force: T::f(0.3), torque: T::f(0.02), time_constant: T::f(tau), seed: 21 };
    let mut p = DisturbanceProcess::new(Disturbance { gust: Some(gust), ..Disturbance::default() }, T::f(dt)).unwrap();
    let a = (-dt / tau).exp();
    assert!((p.correlation().to() - a).abs() < 4.0 * T::EPS);
    let mut prev = gust_components(&p.next(T::zero()));
    let (mut sum, mut sum2, mut lag1) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    for k in 1..=TICKS {
        let now = gust_components(&p.next(T::f(k as f64 * dt)));
        for i in 0..6 {
            sum[i] += now[i];
            sum2[i] += now[i] * now[i];
            lag1[i] += now[i] * prev[i];
        }
        prev = now;
    }
    let n = TICKS as f64;
    for i in 0..6 {
        let mean = sum[i] / n;
        let var = sum2[i] / n - mean * mean;
        let rho = (lag1[i] / n - mean * mean) / var;
        // E[g] = 0. The mean of n samples of an AR(1) of correlation a has
        // variance σ²(1 + a)/((1 − a) n) to leading order: four of its σ.
        let standard_error = sigma[i] * ((1.0 + a) / ((1.0 - a) * n)).sqrt();
        assert!(mean.abs() < 4.0 * standard_error, "axis {i}: mean {mean}, standard error {standard_error}");
        assert!(
            (var / (sigma[i] * sigma[i]) - 1.0).abs() < 0.05,
            "axis {i}: variance {var} vs {}",
            sigma[i] * sigma[i]
        );
        assert!((rho - a).abs() < 0.02, "axis {i}: lag-1 autocorrelation {rho} vs {a}");
    }
}
for_both_floats!(gust_is_stationary_gauss_markov);

/// Across many seeds the gust has mean 0 and variance σ² at the first tick already
/// (the stationary start) and still at a later one.
fn gust_starts_stationary<T: Float>() {
    const SEEDS: u64 = 20_000;
    let dt = T::f(0.01);
    let (mut first, mut later) = (0.0, 0.0);
    let mut mean = 0.0;
    for seed in 0..SEEDS {
        let gust = Gust { force: T::f(2.0), torque: T::zero(), time_constant: T::f(0.05), seed };
        let mut p = DisturbanceProcess::new(Disturbance { gust: Some(gust), ..Disturbance::default() }, dt).unwrap();
        let w0 = p.next(T::zero());
        assert_eq!(w0.torque, Vector3::zeros());
        first += w0.force.x.to().powi(2);
        mean += w0.force.x.to() / SEEDS as f64;
        for _ in 0..9 {
            p.next(T::zero());
        }
        later += p.next(T::zero()).force.y.to().powi(2);
    }
    // E[g₀] = 0: four standard errors σ/√SEEDS.
    assert!(mean.abs() < 4.0 * 2.0 / (SEEDS as f64).sqrt(), "tick 0: mean {mean}");
    for (when, s) in [("tick 0", first), ("tick 10", later)] {
        let var = s / SEEDS as f64;
        assert!((var / 4.0 - 1.0).abs() < 0.05, "{when}: variance {var} vs 4");
    }
}
for_both_floats!(gust_starts_stationary);

fn gust_draws_six_normals_per_tick_in_order<T: Float>() {
    // Rebuilds the recursion from the stream itself: g₀ = n₀…n₅, then gₖ₊₁ = a·gₖ + sqrt(1 − a²)·n.
    let (dt, tau) = (T::f(0.01), T::f(0.02));
    let gust = Gust { force: T::one(), torque: T::one(), time_constant: tau, seed: 4 };
    let mut p = DisturbanceProcess::new(Disturbance { gust: Some(gust), ..Disturbance::default() }, dt).unwrap();
    let a = p.correlation();
    let b = (T::one() - a * a).sqrt();
    let mut s = NormalStream::new(4);
    let mut g: Vec<T> = (0..6).map(|_| s.sample::<T>()).collect();
    for k in 0..5 {
        let w = p.next(T::zero());
        let got = [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z];
        assert_eq!(got.to_vec(), g, "tick {k}");
        g = g.iter().map(|&gi| gi * a + s.sample::<T>() * b).collect();
    }
}
for_both_floats!(gust_draws_six_normals_per_tick_in_order);

fn step_is_zero_before_and_exact_after<T: Float>() {
    let force = Vector3::new(T::f(0.5), T::f(-0.2), T::f(0.1));
    let torque = Vector3::new(T::f(0.01), T::f(-0.0), T::f(-0.02));
    let dt = T::f(0.001);
    let step = Disturbance { force, torque, start_time: T::f(0.5), gust: None };
    assert!(!step.is_off());
    let mut p = DisturbanceProcess::new(step, dt).unwrap();
    let (mut before, mut after) = (0, 0);
    for k in 0..1_000 {
        let t = T::f(f64::from(k)) * dt;
        let w = p.next(t);
        if t < T::f(0.5) {
            assert!(w.is_zero(), "t = {t}: {w:?}");
            before += 1;
        } else {
            assert_eq!(w, Wrench { force, torque }, "t = {t}");
            after += 1;
        }
    }
    // 500 ticks each side of t = 0.5 s, give or take the ticks k·dt rounds across it in f32.
    assert!(before > 490 && after > 490, "{before} {after}");
    // start_time 0: from the first tick.
    let mut p = DisturbanceProcess::new(Disturbance { start_time: T::zero(), ..step }, dt).unwrap();
    assert_eq!(p.next(T::zero()), Wrench { force, torque });
    // Off: always zero.
    let mut off = DisturbanceProcess::new(Disturbance::<T>::default(), dt).unwrap();
    assert!(Disturbance::<T>::default().is_off());
    assert!((0..10).all(|k| off.next(T::f(f64::from(k))).is_zero()));
}
for_both_floats!(step_is_zero_before_and_exact_after);

fn step_adds_to_the_gust<T: Float>() {
    let gust = Gust { force: T::f(0.1), torque: T::f(0.01), time_constant: T::f(0.2), seed: 8 };
    let force = Vector3::new(T::f(1.0), T::zero(), T::zero());
    let with = Disturbance { force, start_time: T::f(0.05), gust: Some(gust), ..Disturbance::default() };
    let without = Disturbance { force: Vector3::zeros(), ..with };
    let dt = T::f(0.01);
    let (mut p, mut q) = (DisturbanceProcess::new(with, dt).unwrap(), DisturbanceProcess::new(without, dt).unwrap());
    for k in 0..10 {
        let t = T::f(f64::from(k)) * dt;
        let (w, g) = (p.next(t), q.next(t));
        let expected = if t >= T::f(0.05) { g.force + force } else { g.force };
        assert_eq!(w.force, expected, "t = {t}");
        assert_eq!(w.torque, g.torque);
    }
}
for_both_floats!(step_adds_to_the_gust);

#[allow(clippy::needless_pass_by_value)] // takes what the constructor returns
fn invalid_name<T>(r: Result<T, Error>) -> &'static str {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        Err(e) => panic!("wrong error {e:?}"),
        Ok(_) => panic!("accepted"),
    }
}

fn bad_disturbances_are_named<T: Float>() {
    let dt = T::f(0.001);
    let nan = T::f(f64::NAN);
    let inf = T::f(f64::INFINITY);
    for bad in [nan, inf, -inf] {
        let mut d = Disturbance::<T>::default();
        d.force.y = bad;
        assert_eq!(invalid_name(d.validate()), "disturbance.force.y");
        assert_eq!(invalid_name(DisturbanceProcess::new(d, dt)), "disturbance.force.y");
        let mut d = Disturbance::<T>::default();
        d.torque.z = bad;
        assert_eq!(invalid_name(DisturbanceProcess::new(d, dt)), "disturbance.torque.z");
    }
    for bad in [T::f(-0.1), nan, inf] {
        let d = Disturbance { start_time: bad, ..Disturbance::default() };
        assert_eq!(invalid_name(DisturbanceProcess::new(d, dt)), "disturbance.start_time");
        let gust = |g: Gust<T>| Disturbance { gust: Some(g), ..Disturbance::default() };
        assert_eq!(
            invalid_name(DisturbanceProcess::new(gust(Gust { force: bad, ..Gust::default() }), dt)),
            "gust.force"
        );
        assert_eq!(
            invalid_name(DisturbanceProcess::new(gust(Gust { torque: bad, ..Gust::default() }), dt)),
            "gust.torque"
        );
    }
    for bad in [T::zero(), T::f(-1.0), nan, inf] {
        let g = Gust { force: T::one(), time_constant: bad, ..Gust::default() };
        assert_eq!(invalid_name(g.validate()), "gust.time_constant");
        let d = Disturbance { gust: Some(g), ..Disturbance::default() };
        assert_eq!(invalid_name(DisturbanceProcess::new(d, dt)), "gust.time_constant");
        assert_eq!(invalid_name(DisturbanceProcess::new(Disturbance::default(), bad)), "dt");
    }
    assert!(Disturbance { gust: Some(Gust::<T>::default()), ..Disturbance::default() }.is_off());
}
for_both_floats!(bad_disturbances_are_named);

#[test]
fn disturbance_round_trips_through_serde() {
    let d = Disturbance::<f64> {
        force: Vector3::new(0.1, 0.2, 0.3),
        torque: Vector3::new(0.0, 0.01, 0.0),
        start_time: 2.0,
        gust: Some(Gust { force: 0.5, torque: 0.05, time_constant: 0.3, seed: 17 }),
    };
    let json = serde_json::to_string(&d).unwrap();
    assert_eq!(serde_json::from_str::<Disturbance<f64>>(&json).unwrap(), d);
    let partial: Disturbance<f64> = serde_json::from_str(r#"{"start_time": 1.5, "gust": {"force": 0.2}}"#).unwrap();
    assert_eq!(partial.gust, Some(Gust { force: 0.2, ..Gust::default() }));
    assert_eq!(partial.force, Vector3::zeros());
    assert!(serde_json::from_str::<Disturbance<f64>>(r#"{"strat_time": 1.5}"#).is_err());
    assert!(serde_json::from_str::<Gust<f64>>(r#"{"tau": 1.5}"#).is_err());
}

fn motor_lag_matches_the_exponential<T: Float>() {
    let (tau, dt) = (0.05, 0.001);
    let omega0 = [0.0, 100.0, 400.0, 600.0];
    let cmd = [400.0, 300.0, 0.0, 550.0];
    let mut lag = MotorLag::new(T::f(tau), T::f(dt), Vector4::from(omega0.map(T::f))).unwrap();
    assert_eq!(lag.speeds(), Vector4::from(omega0.map(T::f)));
    let cmd_sq = Vector4::from(cmd.map(|c| T::f(c * c)));
    let a = (-dt / tau).exp();
    let tol = 100.0 * T::EPS * 600.0 / (1.0 - a);
    for k in 1..=500 {
        let flown = lag.apply(&cmd_sq);
        let speeds = lag.speeds();
        let t = f64::from(k) * dt;
        for i in 0..4 {
            let exact = cmd[i] + (omega0[i] - cmd[i]) * (-t / tau).exp();
            assert!((speeds[i].to() - exact).abs() < tol, "k {k} rotor {i}: {} vs {exact}", speeds[i]);
            assert_eq!(flown[i], speeds[i] * speeds[i], "the flown square is the state's");
        }
    }
    // After 10 τ the rotors have (nearly) reached the command: e^(−10) ≈ 4.5·10⁻⁵ of the
    // gap (under 600 rad/s) is left, under 600·10⁻⁴.
    for i in 0..4 {
        assert!((lag.speeds()[i].to() - cmd[i]).abs() < 600.0 * 1e-4, "rotor {i}");
    }
}
for_both_floats!(motor_lag_matches_the_exponential);

fn motor_lag_without_tau_is_the_identity<T: Float>() {
    let mut lag = MotorLag::new(T::zero(), T::f(0.001), Vector4::repeat(T::f(100.0))).unwrap();
    assert_eq!(lag.decay(), None);
    let mut s = NormalStream::new(1);
    for _ in 0..1_000 {
        let w = Vector4::from([(); 4].map(|()| s.sample::<T>().abs() * T::f(1e5)));
        let out = lag.apply(&w);
        for i in 0..4 {
            assert_eq!(out[i].to().to_bits(), w[i].to().to_bits());
            assert_eq!(lag.speeds()[i], w[i].sqrt());
        }
    }
    for special in [T::zero(), T::f(1e-30), T::f(4.0e6)] {
        let w = Vector4::repeat(special);
        assert_eq!(lag.apply(&w), w);
    }
}
for_both_floats!(motor_lag_without_tau_is_the_identity);

fn motor_lag_keeps_speeds_finite_and_non_negative<T: Float>() {
    let mut lag = MotorLag::new(T::f(0.02), T::f(0.001), Vector4::repeat(T::f(300.0))).unwrap();
    let junk = Vector4::new(T::f(-5.0), T::f(f64::NAN), T::f(f64::INFINITY), T::f(9.0e4));
    for _ in 0..2_000 {
        let out = lag.apply(&junk);
        assert!(out.iter().all(|w| w.is_finite() && *w >= T::zero()), "{out:?}");
    }
    // The bad commands count as 0: those rotors spin down; the last goes to 300.
    let s = lag.speeds();
    assert!(s.x.to() < 1e-6 && s.y.to() < 1e-6 && s.z.to() < 1e-6, "{s:?}");
    assert!((s.w.to() - 300.0).abs() < 1e-3);
}
for_both_floats!(motor_lag_keeps_speeds_finite_and_non_negative);

fn bad_motor_lags_are_named<T: Float>() {
    let ok = Vector4::repeat(T::f(100.0));
    for bad in [T::f(-0.01), T::f(f64::NAN), T::f(f64::INFINITY)] {
        assert_eq!(invalid_name(MotorLag::new(bad, T::f(0.001), ok)), "motor.time_constant");
        let mut w = ok;
        w.z = bad;
        assert_eq!(invalid_name(MotorLag::new(T::f(0.05), T::f(0.001), w)), "motor.initial_speeds[2]");
    }
    for bad in [T::zero(), T::f(-0.001), T::f(f64::NAN)] {
        assert_eq!(invalid_name(MotorLag::new(T::f(0.05), bad, ok)), "dt");
    }
}
for_both_floats!(bad_motor_lags_are_named);
