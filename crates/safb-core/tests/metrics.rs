//! Run metrics against hand-computed cases: a sine error, a step with a
//! known overshoot and settling, clipped ticks, the last-window mean, the
//! effort of a constant input, rotor speeds, tilt, estimates and
//! finiteness. Every check runs for f32 and f64.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::Vector3;
use safb_core::{Error, Input, Metrics, MetricsConfig, Params, Quadrotor, State, Tick};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

fn plant<T: Float>() -> Quadrotor<T> {
    Quadrotor::new(Params::<T>::paper().with_thrust_to_weight(T::f(2.0))).unwrap()
}

/// A row at t with the position, the reference and the input (others zero).
fn row<T: Float>(k: usize, t: f64, position: Vector3<T>, reference: Vector3<T>, input: Input<T>) -> Tick<T, [T; 2]> {
    let mut state = State::zeros();
    state.position = position;
    Tick {
        k,
        time: T::f(t),
        state,
        omega_r: T::zero(),
        input,
        estimates: [T::zero(); 2],
        saturated: false,
        saturation: safb_core::Saturation::NONE,
        cos_tilt: T::one(),
        reference: Some(reference),
        body: None,
        attitude_setpoint: None,
    }
}

fn hover<T: Float>() -> Input<T> {
    let p = Params::<T>::paper();
    Input { thrust: p.mass * p.gravity, ..Input::default() }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn sine_error_has_rms_amplitude_over_root_two<T: Float>() {
    // x − x_ref = A sin(2π t / P) over two whole periods, sampled at P/1000.
    let (a, period, n) = (0.3, 2.0, 2000);
    let quad = plant::<T>();
    let mut m = Metrics::new(MetricsConfig::new(T::f(4.0), v3(0.0, 0.0, 1.0))).unwrap();
    for k in 0..n {
        let t = k as f64 * period / 1000.0;
        let e = a * (core::f64::consts::TAU * t / period).sin();
        m.record(&row(k, t, v3(e, 0.0, 1.0), v3(0.0, 0.0, 1.0), hover()), &quad, false);
    }
    let s = m.summary();
    let tol = 1e-9 + 10.0 * T::EPS;
    assert!(close(s.position_rms, a / 2f64.sqrt(), tol), "RMS {} vs {}", s.position_rms, a / 2f64.sqrt());
    assert!(close(s.position_max, a, tol), "max {}", s.position_max);
    assert_eq!(s.ticks, n as u64);
    assert!(s.finite);
}
for_both_floats!(sine_error_has_rms_amplitude_over_root_two);

fn step_with_a_known_overshoot_and_settling<T: Float>() {
    // z: 1 → 3 m. Linear rise to 3.2 m by t = 1 s, linear return to 3 m by
    // t = 2 s, then held: overshoot 10 %, |e| = 0.2 (2 − t) on [1, 2]:
    // above 5 cm until t = 1.75 s, above 2 % of 2 m (4 cm) until t = 1.8 s.
    let dt = 1e-3;
    let quad = plant::<T>();
    let mut m = Metrics::new(MetricsConfig::new(T::f(4.0), v3(0.0, 0.0, 1.0))).unwrap();
    for k in 0..=4000 {
        let t = k as f64 * dt;
        let z = if t <= 1.0 {
            1.0 + 2.2 * t
        } else if t <= 2.0 {
            3.2 - 0.2 * (t - 1.0)
        } else {
            3.0
        };
        m.record(&row(k, t, v3(0.0, 0.0, z), v3(0.0, 0.0, 3.0), hover()), &quad, false);
    }
    let s = m.summary();
    let tol = 1e-6 + 1e3 * T::EPS; // f32 rounds the positions
    assert!(close(s.overshoot_percent[2], 10.0, 100.0 * tol), "overshoot {:?}", s.overshoot_percent);
    assert_eq!(s.overshoot_percent[0], 0.0, "no step in x");
    assert_eq!(s.overshoot_percent[1], 0.0, "no step in y");
    assert!(close(s.settling_time_band, 1.75, dt + tol), "into 5 cm at {}", s.settling_time_band);
    assert!(close(s.settling_time_fraction, 1.8, dt + tol), "into 2 % at {}", s.settling_time_fraction);
    assert!(close(s.position_max, 2.0, tol), "max {}", s.position_max);
    assert!(close(s.min_altitude, 1.0, tol));
}
for_both_floats!(step_with_a_known_overshoot_and_settling);

fn a_step_never_reached_has_a_negative_overshoot<T: Float>() {
    let quad = plant::<T>();
    let mut m = Metrics::new(MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0))).unwrap();
    for (k, x) in [0.0, 4.0, 9.0].into_iter().enumerate() {
        m.record(&row(k, k as f64, v3(x, 0.0, 1.0), v3(10.0, 0.0, 1.0), hover()), &quad, false);
    }
    let o = m.summary().overshoot_percent[0];
    assert!(close(o, -10.0, 1e-4), "{o}");
}
for_both_floats!(a_step_never_reached_has_a_negative_overshoot);

fn counts_clipped_ticks<T: Float>() {
    let quad = plant::<T>();
    let mut m = Metrics::new(MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0))).unwrap();
    for k in 0..100 {
        let mut r = row(k, k as f64 * 0.01, v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 1.0), hover());
        r.saturated = k % 3 == 0; // 0, 3, …, 99: 34 rows
        m.record(&r, &quad, k < 5);
    }
    let s = m.summary();
    assert_eq!(s.saturated_ticks, 34);
    assert!(close(s.saturated_fraction, 0.34, 1e-12));
    assert_eq!(s.bound_hits, 5);
}
for_both_floats!(counts_clipped_ticks);

fn last_window_mean_is_signed_per_axis<T: Float>() {
    // 20 s at 10 ms: e = (1, 1, 0) before t = 10 s, (0.25, −0.5, 0.125) from it on.
    let quad = plant::<T>();
    let mut config = MetricsConfig::new(T::f(20.0), v3(0.0, 0.0, 1.0));
    config.last_window = T::f(10.0);
    let mut m = Metrics::new(config).unwrap();
    for k in 0..2000 {
        let t = k as f64 * 0.01;
        let e = if k < 1000 { v3(1.0, 1.0, 0.0) } else { v3(0.25, -0.5, 0.125) };
        m.record(&row(k, t, v3(0.0, 0.0, 1.0) + e, v3(0.0, 0.0, 1.0), hover()), &quad, false);
    }
    let mean = m.summary().last_window_mean;
    let tol = 1e-6;
    assert!(close(mean[0], 0.25, tol) && close(mean[1], -0.5, tol) && close(mean[2], 0.125, tol), "{mean:?}");
}
for_both_floats!(last_window_mean_is_signed_per_axis);

fn effort_of_a_constant_input_is_u_squared_times_duration<T: Float>() {
    // N + 1 rows (a run's N ticks and the final row), each input held until the next row.
    let u = Input { thrust: T::f(6.0), roll_force: T::f(0.1), pitch_force: T::f(-0.2), yaw_moment: T::f(0.01) };
    let (n, dt) = (5000, 1e-3);
    let quad = plant::<T>();
    let mut m = Metrics::new(MetricsConfig::new(T::f(5.0), v3(0.0, 0.0, 1.0))).unwrap();
    for k in 0..=n {
        m.record(&row(k, k as f64 * dt, v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 1.0), u), &quad, false);
    }
    let s = m.summary();
    let duration = n as f64 * dt;
    let sq = |v: T| v.to() * v.to();
    let attitude = sq(u.roll_force) + sq(u.pitch_force) + sq(u.yaw_moment);
    let all = sq(u.thrust) + attitude;
    let tol = 1e-9 + 1e4 * T::EPS;
    assert!(close(s.effort, all * duration, tol * all * duration), "{} vs {}", s.effort, all * duration);
    assert!(close(s.attitude_effort, attitude * duration, tol * attitude * duration), "{}", s.attitude_effort);
}
for_both_floats!(effort_of_a_constant_input_is_u_squared_times_duration);

fn rotor_fraction_tilt_and_estimates<T: Float>() {
    let quad = plant::<T>();
    let mut config = MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0));
    let mut truth = [T::zero(); 13];
    truth[0] = T::f(2.0); // truth[1] = 0: not scored
    config.truth = Some(truth);
    let mut m = Metrics::new(config).unwrap();
    let mut r = row(0, 0.0, v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 1.0), hover());
    r.state.attitude = v3(0.3, 0.4, 0.1);
    r.cos_tilt = T::f(0.3f64.cos() * 0.4f64.cos());
    r.estimates = [T::f(2.5), T::f(7.0)];
    m.record(&r, &quad, false);
    let s = m.summary();
    // Hover at thrust-to-weight 2: Ω/Ωmax = 1/√2.
    assert!(close(s.peak_rotor_fraction, 0.5f64.sqrt(), 1e-5), "{}", s.peak_rotor_fraction);
    let tilt = (0.3f64.cos() * 0.4f64.cos()).acos();
    assert!(close(s.max_tilt, tilt, 1e-6), "{}", s.max_tilt);
    assert!(close(s.attitude_max, 0.5, 1e-6));
    assert!(close(s.yaw_max, 0.1, 1e-6));
    assert!(close(s.estimate_excursion, 0.25, 1e-6), "{}", s.estimate_excursion);
    assert_eq!(s.estimate_excursion_index, Some(0));
}
for_both_floats!(rotor_fraction_tilt_and_estimates);

/// A closed loop's rows carry cos φ cos θ of their own state.
fn rows_carry_their_cos_tilt<T: Float>() {
    let mut scenario = safb_core::Scenario::<T>::paper(4).unwrap();
    scenario.initial_state.attitude.y = T::f(-0.2);
    let mut sim = scenario.closed_loop().unwrap();
    for _ in 0..200 {
        let row = sim.tick().unwrap();
        let (phi, theta) = (row.state.attitude.x.to(), row.state.attitude.y.to());
        assert!(close(row.cos_tilt.to(), phi.cos() * theta.cos(), 4.0 * T::EPS), "{}", row.cos_tilt.to());
    }
    let last = sim.peek().unwrap();
    let (phi, theta) = (last.state.attitude.x.to(), last.state.attitude.y.to());
    assert!(close(last.cos_tilt.to(), phi.cos() * theta.cos(), 4.0 * T::EPS));
}
for_both_floats!(rows_carry_their_cos_tilt);

fn a_non_finite_row_marks_the_run<T: Float>() {
    let quad = plant::<T>();
    let mut m = Metrics::new(MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0))).unwrap();
    m.record(&row(0, 0.0, v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 1.0), hover()), &quad, false);
    assert!(m.summary().finite);
    m.record(&row(1, 0.001, v3(f64::NAN, 0.0, 1.0), v3(0.0, 0.0, 1.0), hover()), &quad, false);
    let s = m.summary();
    assert!(!s.finite);
    assert!(s.position_rms.is_finite() && s.position_max.is_finite(), "the NaN row stays out of the sums");
}
for_both_floats!(a_non_finite_row_marks_the_run);

fn bad_config_is_rejected_by_name<T: Float>() {
    let mut config = MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0));
    config.last_window = T::zero();
    assert!(matches!(Metrics::new(config), Err(Error::InvalidParameter { name: "last_window", .. })));
    let mut config = MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0));
    config.settle_band = T::f(-0.05);
    assert!(matches!(Metrics::new(config), Err(Error::InvalidParameter { name: "settle_band", .. })));
}
for_both_floats!(bad_config_is_rejected_by_name);

/// The lag against a reference the vehicle follows exactly `tau` late.
/// On a circle r(t) = (A cos ωt, A sin ωt, 1) flown as p(t) = r(t − τ),
/// e·ṙ = −A²ω sin ωτ and |ṙ|² = A²ω² on every row; the central difference
/// scales ṙ by sin(ωh)/(ωh) on a uniform grid of step h, so the least
/// squares τ̂ = −Σe·ṙ/Σ|ṙ|² is h·sin(ωτ)/sin(ωh) exactly (→ τ as τ, h → 0).
/// Rows before `late_from` are off by 5 m and must not count.
fn lag_of_a_circle_flown_late_is_h_sin_omega_tau_over_sin_omega_h<T: Float>() {
    let (a, omega, tau, h) = (1.5, 0.8, 0.12, 1e-3);
    let quad = plant::<T>();
    let mut config = MetricsConfig::new(T::f(12.0), v3(0.0, 0.0, 1.0));
    config.late_from = T::f(2.0);
    let mut m = Metrics::new(config).unwrap();
    let circle = |t: f64| [a * (omega * t).cos(), a * (omega * t).sin(), 1.0];
    for k in 0..=12_000 {
        let t = k as f64 * h;
        let [rx, ry, rz] = circle(t);
        let [px, py, pz] = circle(t - tau);
        let off = if t < 2.0 { 5.0 } else { 0.0 };
        m.record(&row(k, t, v3(px + off, py, pz), v3(rx, ry, rz), hover()), &quad, false);
    }
    let expected = h * (omega * tau).sin() / (omega * h).sin();
    let lag = m.summary().reference_lag.unwrap();
    // f32: times and positions rounded to 2⁻²⁴ relative, averaged over 10⁴ rows.
    let tol = 1e-12 + 1e3 * T::EPS * tau;
    assert!(close(lag, expected, tol), "lag {lag} vs {expected}");
    // sin(ωτ)/ω = τ(1 − (ωτ)²/6 + …): near τ.
    assert!((expected - tau).abs() < 1.01 * tau * (omega * tau).powi(2) / 6.0, "the closed form is near τ: {expected}");
}
for_both_floats!(lag_of_a_circle_flown_late_is_h_sin_omega_tau_over_sin_omega_h);

/// A ramp r = (v t, 0, 1) flown τ late: e = −vτ, the central difference
/// of a line is exact, so τ̂ = τ; flown ahead (p = r + vτ) it is −τ. A
/// reference that holds still has no lag (None).
fn lag_of_a_ramp_is_tau_and_of_a_hold_is_nan<T: Float>() {
    let (v, tau, h) = (0.7, 0.25, 1e-3);
    let quad = plant::<T>();
    for sign in [1.0, -1.0] {
        let mut m = Metrics::new(MetricsConfig::new(T::f(3.0), v3(0.0, 0.0, 1.0))).unwrap();
        for k in 0..=3000 {
            let t = k as f64 * h;
            m.record(&row(k, t, v3(v * t - sign * v * tau, 0.0, 1.0), v3(v * t, 0.0, 1.0), hover()), &quad, false);
        }
        // The default late_from (10 s) is after the run's end: nothing is late.
        let s = m.summary();
        assert_eq!(s.reference_lag, None, "no late rows (late_from 10 s > 3 s)");
        let mut config = MetricsConfig::new(T::f(3.0), v3(0.0, 0.0, 1.0));
        config.late_from = T::zero();
        let mut m = Metrics::new(config).unwrap();
        for k in 0..=3000 {
            let t = k as f64 * h;
            m.record(&row(k, t, v3(v * t - sign * v * tau, 0.0, 1.0), v3(v * t, 0.0, 1.0), hover()), &quad, false);
        }
        let lag = m.summary().reference_lag.unwrap();
        let tol = 1e-9 + 1e3 * T::EPS * tau;
        assert!(close(lag, sign * tau, tol), "lag {lag} vs {}", sign * tau);
    }
    let mut config = MetricsConfig::new(T::f(1.0), v3(0.0, 0.0, 1.0));
    config.late_from = T::zero();
    let mut m = Metrics::new(config).unwrap();
    for k in 0..100 {
        m.record(&row(k, k as f64 * h, v3(0.3, 0.0, 1.0), v3(0.0, 0.0, 1.0), hover()), &quad, false);
    }
    assert_eq!(m.summary().reference_lag, None, "a hold has no lag");
}
for_both_floats!(lag_of_a_ramp_is_tau_and_of_a_hold_is_nan);

/// `MetricsSummary::FIELDS` is the struct: the same names as its serde
/// keys, and each kind the shape its value serialises to.
#[test]
fn fields_table_is_the_summary() {
    use safb_core::{MetricKind, MetricsSummary};
    let s = MetricsSummary { estimate_excursion_index: Some(1), reference_lag: Some(0.5), ..Default::default() };
    let value = serde_json::to_value(s).unwrap();
    let map = value.as_object().unwrap();
    assert_eq!(map.len(), MetricsSummary::FIELDS.len(), "one row per field");
    for f in MetricsSummary::FIELDS {
        let v = map.get(f.name).unwrap_or_else(|| panic!("{} is not a field", f.name));
        let ok = match f.kind {
            MetricKind::Score | MetricKind::MaybeNan | MetricKind::Optional => v.is_f64(),
            MetricKind::Xyz => v.as_array().is_some_and(|a| a.len() == 3),
            MetricKind::Count | MetricKind::Index => v.is_u64(),
            MetricKind::Flag => v.is_boolean(),
            _ => false,
        };
        assert!(ok, "{}: {:?} does not hold {v}", f.name, f.kind);
        let dimensionless = matches!(f.kind, MetricKind::Count | MetricKind::Index | MetricKind::Flag);
        assert_eq!(f.unit.is_empty(), dimensionless, "{}: unit {:?}", f.name, f.unit);
    }
}

/// `MetricsSummary::scores` names every `Score` and `Xyz` field of the
/// table, in order, an `Xyz` one once per axis, each with its own value.
#[test]
fn scores_are_the_tables_scores() {
    use safb_core::{MetricKind, MetricsSummary};
    let expected: Vec<&str> = MetricsSummary::FIELDS
        .iter()
        .flat_map(|f| match f.kind {
            MetricKind::Score => vec![f.name],
            MetricKind::Xyz => vec![f.name; 3],
            _ => vec![],
        })
        .collect();
    let mut s = MetricsSummary::default();
    let names: Vec<&str> = s.scores().iter().map(|(n, _)| *n).collect();
    assert_eq!(names, expected);
    assert_eq!(s.overflowed(), None);
    let value = serde_json::to_value(s).unwrap();
    for (i, (name, _)) in s.scores().into_iter().enumerate() {
        // Each score, set alone, is the one `scores` reports there.
        let mut probe = value.clone();
        let slot = &mut probe[name];
        let axis = expected.iter().take(i).filter(|n| **n == name).count();
        if slot.is_array() {
            slot[axis] = serde_json::json!(1e300);
        } else {
            *slot = serde_json::json!(1e300);
        }
        let set: MetricsSummary = serde_json::from_value(probe).unwrap();
        assert_eq!(set.scores()[i], (name, 1e300), "{name}[{axis}]");
    }
    s.effort = f64::INFINITY;
    assert_eq!(s.overflowed(), Some(("effort", f64::INFINITY)));
}
