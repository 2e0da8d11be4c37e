//! The tracking law's tilt cone and thrust limits (MODEL.md §6.2), on every
//! tick of closed-loop flights: a 10 m step (shaped and raw), a circle, the
//! figure-8, waypoints and samples, each in still air and in wind.
//!
//! The law's raw attitude command (φ_d, θ_d) is not part of its output; it
//! is recovered from what the command filters did, by inverting their
//! documented recurrence (semi-implicit Euler of
//! q̈_c = ωn²(q_raw − q_c) − 2ζωn q̇_c, started at rest at the measured
//! attitude): q_c,k = q_k − e1_k from the diagnostics, then
//!
//! ```text
//! q̇_c,k+1 = (q_c,k+1 − q_c,k)/dt     q̈_c,k = (q̇_c,k+1 − q̇_c,k)/dt
//! q_raw,k = q_c,k + (q̈_c,k + 2ζωn q̇_c,k)/ωn²
//! ```
//!
//! θ_d = atan2(F_fwd, F_z), φ_d = asin(F_lat/|F|) make cos φ_d cos θ_d =
//! F_z/|F|, so |F_h| ≤ F_z tan(tilt_max) ⟺ cos φ_d cos θ_d ≥ cos(tilt_max).
//! The recovery divides rounding of q_c (one ulp of q) by (ωn dt)², which
//! sets the tolerance.

#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // tick counts from durations
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::Vector3;
use safb_core::{
    AttitudeTrig, Circle, ClosedLoop, Controller, Disturbance, Gust, Hold, Lissajous, Params, Quadrotor, Reference,
    Sample, Samples, ShapedSetpoint, Shaping, State, Tracking, TrackingGains, Waypoint, Waypoints,
};

/// What a flight showed, for the assertions that need the whole run.
#[derive(Debug, Default)]
struct Flight {
    /// Ticks with `tilt_limited`.
    limited: usize,
    /// Ticks checked.
    ticks: usize,
    /// The largest achieved tilt acos(cos φ cos θ) \[rad\].
    max_tilt: f64,
    /// Ticks with `thrust_capped`.
    capped: usize,
    /// Ticks where F_z sat on its floor.
    floored: usize,
    /// `tilt_limited` at tick 0.
    limited_at_start: bool,
}

/// L1 norm of the impulse response of q̈ = ωn²(u − q) − 2ζωn q̇ (ζ < 1):
/// successive lobes shrink by ρ = exp(−πζ/√(1 − ζ²)) and the areas sum to
/// 1 with alternating signs, so ‖h‖₁ = (1 + ρ)/(1 − ρ). The filtered
/// command's norm is at most ‖h‖₁ times the raw command's largest norm.
fn filter_gain(zeta: f64) -> f64 {
    if zeta >= 1.0 {
        return 1.0;
    }
    let rho = (-core::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    (1.0 + rho) / (1.0 - rho)
}

/// The largest √(φ² + θ²) with cos φ cos θ ≥ cos(tilt): on the boundary,
/// scanned finely in the ratio of θ to φ.
fn cone_radius(tilt: f64) -> f64 {
    let c = tilt.cos();
    (0..=10_000)
        .map(|i| {
            let phi = tilt * f64::from(i) / 10_000.0;
            let theta = (c / phi.cos()).clamp(-1.0, 1.0).acos();
            phi.hypot(theta)
        })
        .fold(0.0, f64::max)
}

/// Flies `reference` from hover at (0, 0, 1) for `seconds`, checking every
/// tick, and returns what the run showed.
fn fly<T: Float, R: Reference<T> + Clone>(reference: R, wind: bool, seconds: f64, start: State<T>) -> Flight {
    let nominal = Params::<T>::paper().with_thrust_to_weight(T::f(2.0));
    let plant = Quadrotor::new(nominal).unwrap();
    let gains = TrackingGains::<T>::default();
    let dt = 1e-3;
    let ctrl = Tracking::new(nominal, gains, reference, T::f(dt)).unwrap();
    let mut sim = ClosedLoop::new(plant, ctrl, start).unwrap();
    if wind {
        let gust = Gust { force: T::f(0.1), torque: T::f(1e-3), time_constant: T::f(0.5), seed: 7 };
        let d = Disturbance {
            force: Vector3::new(T::f(0.3), T::f(-0.2), T::f(0.0)),
            torque: Vector3::new(T::f(0.005), T::f(0.0), T::f(0.0)),
            start_time: T::f(0.5),
            gust: Some(gust),
        };
        sim = sim.with_disturbance(d).unwrap();
    }
    let tilt_max = gains.tilt_max.to();
    let cos_tilt = tilt_max.cos();
    let (omega, zeta) = (gains.command_filter_omega.to(), gains.command_filter_zeta.to());
    let mg = nominal.mass.to() * nominal.gravity.to();
    let cap = gains.thrust_cap.to() * gains.thrust_to_weight.to() * mg;
    let floor = gains.thrust_floor.to() * mg;
    // One ulp of an angle of order 1 through the recovery, with room for the
    // two differences and the difference of the measured state.
    let tol = 16.0 * T::EPS / (omega * dt).powi(2);
    // The margin: the filtered command's norm is at most ‖h‖₁ times the
    // cone's largest radius R (the triangle inequality on the convolution;
    // ‖h‖₁ = 1.097 at ζ = 0.7, R = 35.7° at 35°: 39.0°), and a tilt is at
    // most |(φ, θ)| (spherical Pythagoras: cos c = cos a cos b gives
    // c ≤ √(a² + b²)). The attitude loop, which lags its command, is held to
    // the same bound: the vehicle may not overshoot what it was asked for.
    let filtered_bound = filter_gain(zeta) * cone_radius(tilt_max);
    let mut flight = Flight::default();
    // (q_c,k, q̇_c,k) of roll and pitch, and tick k's flags, awaiting q_c,k+1.
    let mut previous: Option<([f64; 2], [f64; 2], bool, usize)> = None;
    let ticks = (seconds / dt) as usize;
    for k in 0..ticks {
        let x = *sim.state();
        let mut commanded = None;
        sim.tick_with(|u| {
            commanded = Some(u);
            u
        })
        .unwrap_or_else(|e| panic!("tick {k}: {e:?}"));
        let u = commanded.unwrap();
        let d = sim.controller().diagnostics();
        let (phi, theta) = (x.attitude.x.to(), x.attitude.y.to());
        let filtered = [phi - d.tracking_error[0].to(), theta - d.tracking_error[1].to()];
        if let Some((q, rate, limited, at)) = previous {
            let next_rate = [(filtered[0] - q[0]) / dt, (filtered[1] - q[1]) / dt];
            let raw: [f64; 2] = core::array::from_fn(|i| {
                let accel = (next_rate[i] - rate[i]) / dt;
                q[i] + (accel + 2.0 * zeta * omega * rate[i]) / (omega * omega)
            });
            let cos_raw = raw[0].cos() * raw[1].cos();
            assert!(
                cos_raw >= cos_tilt - tol,
                "tick {at}: raw command ({:.4}°, {:.4}°) leaves the cone: cos φ_d cos θ_d = {cos_raw} < {cos_tilt}",
                raw[0].to_degrees(),
                raw[1].to_degrees()
            );
            if limited {
                assert!(
                    (cos_raw - cos_tilt).abs() <= tol,
                    "tick {at}: tilt_limited, but the command is not on the cone: {cos_raw} vs {cos_tilt}"
                );
            }
            previous = Some((filtered, next_rate, d.tilt_limited, k));
        } else {
            assert!((filtered[0] - phi).abs() <= T::EPS && (filtered[1] - theta).abs() <= T::EPS);
            previous = Some((filtered, [0.0; 2], d.tilt_limited, k));
            flight.limited_at_start = d.tilt_limited;
        }
        flight.limited += usize::from(d.tilt_limited);
        flight.ticks += 1;
        assert!(
            filtered[0].hypot(filtered[1]) <= filtered_bound * (1.0 + tol),
            "tick {k}: filtered command |(φ_c, θ_c)| = {}° > ‖h‖₁·R = {}°",
            filtered[0].hypot(filtered[1]).to_degrees(),
            filtered_bound.to_degrees()
        );
        let cos_measured = AttitudeTrig::cos_tilt_of(&x.attitude).to();
        let tilt = cos_measured.clamp(-1.0, 1.0).acos();
        flight.max_tilt = flight.max_tilt.max(tilt);
        assert!(
            tilt <= filtered_bound,
            "tick {k}: tilt {}° beyond the cone and the filter's overshoot, {}°",
            tilt.to_degrees(),
            filtered_bound.to_degrees()
        );
        // Thrust: U1 = F_z / max(cφcθ, cos tilt_max), F_z ≥ floor, U1 ≤ cap.
        let thrust = u.thrust.to();
        let rounding = 8.0 * T::EPS * cap;
        assert!(thrust <= cap + rounding, "tick {k}: U1 = {thrust} above the cap {cap}");
        if d.thrust_capped {
            assert!((thrust - cap).abs() <= rounding, "tick {k}: capped, yet U1 = {thrust} ≠ {cap}");
            flight.capped += 1;
        } else {
            let vertical = thrust * cos_measured.max(cos_tilt);
            assert!(vertical >= floor - rounding, "tick {k}: F_z = {vertical} under the floor {floor}");
            flight.floored += usize::from(vertical <= floor + rounding);
        }
    }
    flight
}

fn hover_start<T: Float>() -> State<T> {
    let mut x = State::<T>::zeros();
    x.position.z = T::f(1.0);
    x
}

fn v<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

/// A 10 m diagonal step, shaped (MODEL.md §8 S3b) and raw. Raw, the first
/// tick's horizontal demand is closed form: the low-pass starts at the raw
/// error e = −10 m per axis with ė = ξ = 0, so e2 = c1 e, α' = −kI e and
/// a = α' − e − c2 e2 = −(1 + kI + c1 c2)·e per axis, far beyond
/// g tan(tilt_max): the cone must cut at tick 0.
fn ten_metre_step<T: Float>() {
    for wind in [false, true] {
        let shaped = ShapedSetpoint::new(v(10.0, 10.0, 1.0), T::f(0.0), Shaping::default()).unwrap();
        let f = fly(shaped, wind, 8.0, hover_start::<T>());
        assert!(f.max_tilt > 5f64.to_radians(), "{f:?}");
        let raw = Hold::new(v(10.0, 10.0, 1.0), T::f(0.0)).unwrap();
        let f = fly(raw, wind, 6.0, hover_start::<T>());
        let h = TrackingGains::<f64>::default().horizontal;
        // e2 = ė + c1 e + kI ξ = c1 e; α' = −c1 ė − kI e = −kI e; a = α' − e − c2 e2.
        let e = -10.0;
        let a_axis = -(1.0 + h.k_i + h.c1 * h.c2) * e;
        let demand = a_axis * 2f64.sqrt() / 9.81;
        assert!(demand > 35f64.to_radians().tan(), "{demand}");
        assert!(f.limited_at_start && f.limited > 100, "wind {wind}: {f:?}");
    }
}
for_both_floats!(ten_metre_step);

/// A circle whose centripetal acceleration r ω² = 8 m/s² exceeds
/// g tan 35° = 6.87 m/s²: once on it, the feed-forward alone leaves the
/// cone, so the cut must be active on most ticks; and a gentle one (1 m/s²)
/// that never needs it after the start.
fn circles<T: Float>() {
    for wind in [false, true] {
        let hard = Circle::new(v(0.0, 0.0, 1.0), T::f(2.0), T::f(2.0), T::f(0.7)).unwrap();
        let f = fly(hard, wind, 5.0, hover_start::<T>());
        assert!(f.limited * 2 > f.ticks, "wind {wind}: {f:?}");
        let gentle = Circle::new(v(0.0, 0.0, 1.0), T::f(1.0), T::f(1.0), T::f(0.0)).unwrap();
        let mut start = hover_start::<T>();
        start.position.x = T::f(1.0);
        start.velocity.y = T::f(1.0);
        let f = fly(gentle, wind, 5.0, start);
        assert_eq!(f.limited, 0, "wind {wind}: {f:?}");
    }
}
for_both_floats!(circles);

/// The figure-8 of MODEL.md §8 S2, and a fast one (A = 3 m, ω = 1.5 rad/s).
fn figure_eights<T: Float>() {
    for wind in [false, true] {
        let s2 = Lissajous::figure8(T::f(1.0), T::f(0.5f64.sqrt()), T::f(1.0)).unwrap();
        fly(s2, wind, 8.0, hover_start::<T>());
        let fast = Lissajous::figure8(T::f(3.0), T::f(1.5), T::f(1.0)).unwrap();
        let f = fly(fast, wind, 5.0, hover_start::<T>());
        assert!(f.limited > 0, "wind {wind}: {f:?}");
    }
}
for_both_floats!(figure_eights);

/// Waypoints and samples, with a drop far below the start that puts F_z on
/// its floor and a climb far above that puts U1 on its cap.
fn waypoints_and_samples<T: Float>() {
    for wind in [false, true] {
        let wp = |time: f64, x: f64, y: f64, z: f64, yaw: f64| Waypoint {
            time: T::f(time),
            position: v(x, y, z),
            yaw: T::f(yaw),
        };
        let route = [wp(0.0, 4.0, 0.0, 1.0, 0.0), wp(3.0, 4.0, -5.0, 3.0, 1.0), wp(6.0, -3.0, 2.0, 1.0, -0.5)];
        fly(Waypoints::new(route, Shaping::default()).unwrap(), wind, 8.0, hover_start::<T>());
        let sample = |time: f64, x: f64, vx: f64, ax: f64| Sample {
            time: T::f(time),
            position: v(x, 0.0, 1.0),
            velocity: v(vx, 0.0, 0.0),
            acceleration: v(ax, 0.0, 0.0),
            yaw: T::f(0.0),
        };
        let dash = [sample(0.0, 0.0, 0.0, 12.0), sample(1.0, 6.0, 12.0, -12.0), sample(2.0, 12.0, 0.0, 0.0)];
        let f = fly(Samples::new(dash).unwrap(), wind, 3.0, hover_start::<T>());
        assert!(f.limited > 0, "wind {wind}: {f:?}");
        let f = fly(Hold::new(v(3.0, 0.0, -30.0), T::f(0.0)).unwrap(), wind, 1.0, hover_start::<T>());
        assert!(f.floored > 0, "wind {wind}: {f:?}");
        let f = fly(Hold::new(v(3.0, 0.0, 40.0), T::f(0.0)).unwrap(), wind, 1.0, hover_start::<T>());
        assert!(f.capped > 0, "wind {wind}: {f:?}");
    }
}
for_both_floats!(waypoints_and_samples);

/// The thrust limits at the first tick, in closed form: a target 40 m below
/// makes the altitude law ask for a negative vertical thrust, so F_z sits on
/// its floor 0.1·m g and U1 = F_z / max(cos φ cos θ, cos tilt_max), both
/// inside the cone (φ = 0.2 rad) and beyond it (φ = 0.8 rad > 35°); a
/// target 40 m above asks for more than the cap, so U1 = 0.8 × the maximum
/// thrust (T/W 2: 1.6·m g).
fn thrust_floor_and_cap_in_closed_form<T: Float>() {
    let nominal = Params::<T>::paper().with_thrust_to_weight(T::f(2.0));
    let mg = nominal.mass.to() * nominal.gravity.to();
    let cos_tilt = 35f64.to_radians().cos();
    for roll in [0.0, 0.2, 0.8] {
        let mut x = hover_start::<T>();
        x.attitude.x = T::f(roll);
        let command = |z: f64| {
            let target = Hold::new(v(0.0, 0.0, z), T::f(0.0)).unwrap();
            let mut law = Tracking::new(nominal, TrackingGains::default(), target, T::f(1e-3)).unwrap();
            law.command(T::f(0.0), &x, T::f(0.0)).unwrap()
        };
        let low = command(-39.0);
        let expected = 0.1 * mg / roll.cos().max(cos_tilt);
        let got = low.input.thrust.to();
        assert!((got - expected).abs() <= 8.0 * T::EPS * expected, "roll {roll}: U1 {got} vs {expected}");
        assert!(!low.thrust_capped);
        let high = command(41.0);
        assert!(high.thrust_capped);
        assert!((high.input.thrust.to() - 1.6 * mg).abs() <= 8.0 * T::EPS * mg, "{:?}", high.input);
    }
}
for_both_floats!(thrust_floor_and_cap_in_closed_form);
