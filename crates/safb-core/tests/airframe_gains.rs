//! Defaults from the airframe (MODEL.md §9.4): `TrackingGains::for_airframe`
//! and `PidGains::for_airframe` against the rule worked by hand, step by
//! step, in plain f64 from the presets' published constants; continuity and
//! monotonicity; f32 against f64; the refusals. Every check runs for f32
//! and f64.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use safb_core::{Airframe, AirframePreset, Error, Hold, Params, Pid, PidGains, Tracking, TrackingGains};

/// The constants the rule reads, as published (MODEL.md §3, §9.2).
#[derive(Clone, Copy)]
struct Constants {
    mass: f64,
    gravity: f64,
    ix: f64,
    iy: f64,
    /// k_f Ωmax², one rotor's largest thrust [N].
    rotor_thrust: f64,
    /// |r_y|, |r_x| [m].
    roll_lever: f64,
    pitch_lever: f64,
    /// τ_m [s].
    tau: f64,
}

/// Table 1 at thrust-to-weight 2: 4 k_f Ωmax² = 2 m g.
const PAPER: Constants = Constants {
    mass: 0.65,
    gravity: 9.81,
    ix: 7.5e-3,
    iy: 7.5e-3,
    rotor_thrust: 2.0 * 0.65 * 9.81 / 4.0,
    roll_lever: 0.23,
    pitch_lever: 0.23,
    tau: 0.0,
};

/// PX4 SIH: 5 N per rotor (k_f 5e-6 at 1 000 rad/s), 0.17 m per axis.
const QUADX: Constants = Constants {
    mass: 1.0,
    gravity: 9.81,
    ix: 0.025,
    iy: 0.025,
    rotor_thrust: 5e-6 * 1000.0 * 1000.0,
    roll_lever: 0.17,
    pitch_lever: 0.17,
    tau: 0.05,
};

/// The Crazyflie: k_f 2.3e-8 at 2 500 rad/s, arm 0.043 m on an X frame.
fn crazyflie() -> Constants {
    let lever = 0.043 / 2f64.sqrt();
    Constants {
        mass: 0.030,
        gravity: 9.81,
        ix: 1.43e-5,
        iy: 1.43e-5,
        rotor_thrust: 2.3e-8 * 2500.0 * 2500.0,
        roll_lever: lever,
        pitch_lever: lever,
        tau: 0.072,
    }
}

/// Every step of the rule, worked in f64 straight from MODEL.md §9.4.
#[derive(Debug, Clone, Copy)]
struct Rule {
    thrust_to_weight: f64,
    tilt_max: f64,
    authority: f64,
    attitude: f64,
    scale: f64,
    outer: f64,
    altitude: f64,
    pid_altitude: f64,
    /// The command filters' ωn.
    filter: f64,
    /// κ, the scale of the b̂ rates of roll, pitch and yaw.
    lag_margin: f64,
}

fn rule(c: Constants) -> Rule {
    let thrust_to_weight = 4.0 * c.rotor_thrust / (c.mass * c.gravity);
    let tilt_max = 35f64.to_radians().min((1.5 / (0.9 * thrust_to_weight)).acos());
    let authority = (2.0 * c.rotor_thrust * c.roll_lever / c.ix).min(2.0 * c.rotor_thrust * c.pitch_lever / c.iy);
    let by_authority = (2.0 * authority / tilt_max).sqrt() / 2.5;
    let by_motor = if c.tau > 0.0 { 0.72 / c.tau } else { f64::INFINITY };
    let attitude = by_motor.min(25.0).min(by_authority);
    let by_thrust = 2.0 * (thrust_to_weight - 1.0).sqrt();
    let altitude = if c.tau > 0.0 { by_thrust.min(2.0 * 0.72 / c.tau / 10.0) } else { by_thrust };
    let pid_altitude = if c.tau > 0.0 { (0.72 / c.tau / 10.0).min(1.0) } else { 1.0 };
    let filter = (2.5 * attitude).min(1.5 * by_motor);
    let lag_margin = if c.tau > 0.0 { 1.0 - attitude / by_motor } else { 1.0 };
    Rule {
        thrust_to_weight,
        tilt_max,
        authority,
        attitude,
        scale: attitude / 10.0,
        outer: (0.25 * attitude).min(3.0),
        altitude,
        pid_altitude,
        filter,
        lag_margin,
    }
}

fn close(what: &str, got: f64, want: f64, rel: f64) {
    assert!((got - want).abs() <= rel * want.abs(), "{what}: {got} against {want} (relative {rel})");
}

/// The tolerance of a gain computed in T from constants rounded to T.
fn tol<T: Float>() -> f64 {
    64.0 * T::EPS
}

fn check_tracking<T: Float>(g: &TrackingGains<T>, r: &Rule) {
    let rel = tol::<T>();
    let (s, a, w) = (r.scale, r.altitude, r.outer);
    let channel = |name: &str, t: &safb_core::ChannelTuning<T>, want: [f64; 5]| {
        for (field, (got, want)) in ["c1", "c2", "k_i", "k_s", "epsilon"]
            .iter()
            .zip([t.c1, t.c2, t.k_i, t.k_s, t.epsilon].into_iter().zip(want))
        {
            close(&format!("{name}.{field}"), got.to(), want, rel);
        }
    };
    channel("roll", &g.roll, [10.0 * s, 12.0 * s, 20.0 * s * s, s, 0.2]);
    channel("pitch", &g.pitch, [10.0 * s, 12.0 * s, 20.0 * s * s, s, 0.2]);
    channel("yaw", &g.yaw, [4.0 * s, 5.0 * s, 4.0 * s * s, 0.5 * s, 0.2]);
    channel("altitude", &g.altitude, [2.0 * a, 2.0 * a, a * a, 0.2 * a, 0.1]);
    close("horizontal.c1", g.horizontal.c1.to(), w, rel);
    close("horizontal.c2", g.horizontal.c2.to(), w, rel);
    close("horizontal.k_i", g.horizontal.k_i.to(), 0.16 * w * w, rel);
    assert_eq!(g.horizontal.k_s, T::zero());
    close("horizontal.epsilon", g.horizontal.epsilon.to(), 1.0, rel);
    close("tilt_max", g.tilt_max.to(), r.tilt_max, rel);
    close("thrust_to_weight", g.thrust_to_weight.to(), r.thrust_to_weight, rel);
    close("thrust_cap", g.thrust_cap.to(), 0.9, rel);
    close("command_filter_omega", g.command_filter_omega.to(), r.filter, rel);
    assert_eq!(g.command_filter_zeta, T::one());
    // What the rule leaves alone is §6.4's (the lead's §9.5 values included).
    let d = TrackingGains::<T>::default();
    for (k, (got, default)) in g.adaptation_rate.into_iter().zip(d.adaptation_rate).enumerate() {
        let scale = match k {
            0 | 3 | 6 => r.lag_margin,
            9 => a * a,
            _ => 1.0,
        };
        if scale == 1.0 {
            assert_eq!(got, default, "adaptation_rate[{k}]");
        } else {
            close(&format!("adaptation_rate[{k}]"), got.to(), default.to() * scale, rel);
        }
    }
    assert_eq!(g.disturbance_gamma, d.disturbance_gamma);
    assert_eq!(g.leakage, d.leakage);
    assert_eq!(g.design_noise, d.design_noise);
    assert_eq!(g.dead_zone_factor, d.dead_zone_factor);
    assert_eq!(g.parameter_uncertainty, d.parameter_uncertainty);
    assert_eq!(g.gravity_uncertainty, d.gravity_uncertainty);
    assert_eq!(g.disturbance_fraction, d.disturbance_fraction);
    assert_eq!(g.thrust_floor, d.thrust_floor);
    assert_eq!(g.feedback_cutoff, d.feedback_cutoff);
    g.validate().unwrap();
}

fn check_pid<T: Float>(g: &PidGains<T>, r: &Rule) {
    let rel = tol::<T>();
    let (s, o, a) = (r.scale, r.outer / 2.5, r.pid_altitude);
    let three = |name: &str, got: [T; 3], want: [f64; 3]| {
        for (axis, (got, want)) in ["0", "1", "2"].iter().zip(got.into_iter().zip(want)) {
            close(&format!("{name}[{axis}]"), got.to(), want, rel);
        }
    };
    let deg = f64::to_radians;
    three("position_p", g.position_p, [o, o, a]);
    three("velocity_p", g.velocity_p, [2.5 * o, 2.5 * o, 4.0 * a]);
    three("velocity_i", g.velocity_i, [0.8 * o * o, 0.8 * o * o, 2.0 * a * a]);
    three("velocity_d", g.velocity_d, [0.0, 0.0, 0.0]);
    three("attitude_p", g.attitude_p, [6.5 * s, 6.5 * s, 2.8 * s]);
    three("rate_limit", g.rate_limit, [deg(220.0) * s, deg(220.0) * s, deg(200.0) * s]);
    three("rate_p", g.rate_p, [25.0 * s, 25.0 * s, 10.0 * s]);
    three("rate_i", g.rate_i, [33.0 * s * s, 33.0 * s * s, 5.0 * s * s]);
    three("rate_d", g.rate_d, [0.02, 0.02, 0.0]);
    three("rate_integral_limit", g.rate_integral_limit, [30.0 * s * s, 30.0 * s * s, 5.0 * s * s]);
    let tilt = 45f64.to_radians().min((2f64.sqrt() / r.thrust_to_weight).acos());
    close("tilt_max", g.tilt_max.to(), tilt, rel);
    close("thrust_max", g.thrust_max.to(), r.thrust_to_weight, rel);
    close("thrust_min", g.thrust_min.to(), 0.1, rel);
    close("speed_limit_horizontal", g.speed_limit_horizontal.to(), 5.0, rel);
    close("rate_derivative_cutoff", g.rate_derivative_cutoff.to(), 30.0, rel);
    g.validate().unwrap();
}

/// The paper's vehicle: every step by hand, and §6.4's attitude gains
/// within a few %.
fn paper_vehicle_gets_the_flown_gains<T: Float>() {
    let r = rule(PAPER);
    // The hand-worked numbers: α = m g L / Ix, the cone acos(1.5/1.8).
    close("T/W", r.thrust_to_weight, 2.0, 1e-15);
    close("tilt_max", r.tilt_max.to_degrees(), 33.557_309_76, 1e-9);
    close("alpha", r.authority, 0.65 * 9.81 * 0.23 / 7.5e-3, 1e-14);
    close("alpha", r.authority, 195.546, 1e-6);
    close("omega_att", r.attitude, 10.336_350, 1e-6);
    close("omega_out", r.outer, 2.584_087, 1e-6);
    let g = TrackingGains::<T>::for_airframe(&Airframe::paper()).unwrap();
    check_tracking(&g, &r);
    let d = TrackingGains::<T>::default();
    for (got, flown) in [(g.roll.c1, d.roll.c1), (g.roll.c2, d.roll.c2), (g.yaw.c1, d.yaw.c1), (g.yaw.c2, d.yaw.c2)] {
        close("attitude gain against §6.4", got.to(), flown.to(), 0.035);
    }
    close("roll.k_i against §6.4", g.roll.k_i.to(), d.roll.k_i.to(), 0.07);
    close("command filter against §6.4", g.command_filter_omega.to(), d.command_filter_omega.to(), 0.035);
    // The altitude channel: §6.4's time-scaled by a = 2 √(T/W − 1) = 2.
    close("altitude", r.altitude, 2.0, 1e-15);
    close("altitude.c1 against §6.4", g.altitude.c1.to(), 2.0 * d.altitude.c1.to(), 1e-6);
    close("altitude.k_i against §6.4", g.altitude.k_i.to(), 4.0 * d.altitude.k_i.to(), 1e-6);

    let p = PidGains::<T>::for_airframe(&Airframe::paper()).unwrap();
    check_pid(&p, &r);
    let d = PidGains::<T>::default();
    for (name, got, flown, rel) in [
        ("attitude_p", p.attitude_p, d.attitude_p, 0.035),
        ("rate_p", p.rate_p, d.rate_p, 0.035),
        ("rate_i", p.rate_i, d.rate_i, 0.07),
        ("position_p", p.position_p, d.position_p, 0.035),
        ("velocity_p", p.velocity_p, d.velocity_p, 0.035),
        ("velocity_i", p.velocity_i, d.velocity_i, 0.07),
    ] {
        for (got, flown) in got.into_iter().zip(flown) {
            close(name, got.to(), flown.to(), rel);
        }
    }
    close("tilt_max", p.tilt_max.to(), d.tilt_max.to(), 1e-6);
    close("thrust_max", p.thrust_max.to(), d.thrust_max.to(), 1e-6);
}
for_both_floats!(paper_vehicle_gets_the_flown_gains);

/// PX4's SIH quad: the authority term binds (α = 68 rad/s² exactly).
fn quadx_is_authority_limited<T: Float>() {
    let r = rule(QUADX);
    close("T/W", r.thrust_to_weight, 20.0 / 9.81, 1e-15);
    close("tilt_max", r.tilt_max.to_degrees(), 35.0, 1e-14); // acos(1.5/1.835) = 35.16° > 35°
    close("alpha", r.authority, 68.0, 1e-14);
    close("omega_att", r.attitude, (2.0 * 68.0 / 35f64.to_radians()).sqrt() / 2.5, 1e-15);
    close("omega_att", r.attitude, 5.968_384, 1e-6);
    assert!(r.attitude < 0.72 / 0.05);
    close("omega_out", r.outer, 1.492_096, 1e-6);
    // The authority binds the filter too; b̂ keeps 1 − 5.968/14.4 of its rate.
    close("filter", r.filter, 2.5 * 5.968_384, 1e-6);
    close("lag_margin", r.lag_margin, 1.0 - 5.968_384 / 14.4, 1e-6);
    check_tracking(&TrackingGains::<T>::for_airframe(&Airframe::quadx_1kg()).unwrap(), &r);
    check_pid(&PidGains::<T>::for_airframe(&Airframe::quadx_1kg()).unwrap(), &r);
}
for_both_floats!(quadx_is_authority_limited);

/// The Crazyflie: the 72 ms motors bind (ω_att = 0.72/0.072 = 10).
fn crazyflie_is_motor_limited<T: Float>() {
    let r = rule(crazyflie());
    close("T/W", r.thrust_to_weight, 0.575 / (0.03 * 9.81), 1e-14);
    close("tilt_max", r.tilt_max.to_degrees(), 31.455_7, 1e-5);
    close("alpha", r.authority, 611.301, 1e-6);
    close("omega_att", r.attitude, 10.0, 1e-14);
    // The thrust term binds the altitude channel: 2 √(T/W − 1) < 2 × 10/10.
    close("altitude", r.altitude, 2.0 * (0.575 / (0.03 * 9.81) - 1.0f64).sqrt(), 1e-14);
    close("altitude", r.altitude, 1.953_3, 1e-4);
    close("pid altitude", r.pid_altitude, 1.0, 1e-14);
    // The motor bounds the filter (1.5 × 10 < 2.5 × 10) and leaves b̂ no phase to adapt on.
    close("filter", r.filter, 15.0, 1e-14);
    assert_eq!(r.lag_margin, 0.0);
    let g = TrackingGains::<T>::for_airframe(&Airframe::crazyflie()).unwrap();
    assert_eq!([g.adaptation_rate[0], g.adaptation_rate[3], g.adaptation_rate[6]], [T::zero(); 3]);
    check_tracking(&g, &r);
    check_pid(&PidGains::<T>::for_airframe(&Airframe::crazyflie()).unwrap(), &r);
}
for_both_floats!(crazyflie_is_motor_limited);

/// The weaker body axis rules the authority: a shorter pitch lever or a
/// larger Iy halves α to 34 rad/s², and ω_att falls by √2.
fn the_weaker_axis_rules<T: Float>() {
    let q = Airframe::<T>::quadx_1kg();
    let mut short = q;
    for r in &mut short.rotors {
        r.position.x *= T::f(0.5);
    }
    let long_iy = Airframe { inertia: nalgebra::Vector3::new(q.inertia.x, T::f(0.05), q.inertia.z), ..q };
    let r = rule(Constants { pitch_lever: 0.085, ..QUADX });
    close("alpha", r.authority, 34.0, 1e-14);
    close("omega_att", r.attitude, 5.968_384 / 2f64.sqrt(), 1e-6);
    check_tracking(&TrackingGains::<T>::for_airframe(&short).unwrap(), &r);
    check_pid(&PidGains::<T>::for_airframe(&short).unwrap(), &r);
    let r = rule(Constants { iy: 0.05, ..QUADX });
    close("alpha", r.authority, 34.0, 1e-14);
    check_tracking(&TrackingGains::<T>::for_airframe(&long_iy).unwrap(), &r);
    // And the roll axis, the other way round.
    let long_ix = Airframe { inertia: nalgebra::Vector3::new(T::f(0.05), q.inertia.y, q.inertia.z), ..q };
    check_tracking(&TrackingGains::<T>::for_airframe(&long_ix).unwrap(), &rule(Constants { ix: 0.05, ..QUADX }));
}
for_both_floats!(the_weaker_axis_rules);

/// A slow motor slows the altitude channel too: τ_m 0.1 s gives a = 2 × 0.72
/// (below the thrust term's 2.04), the PID's a = 0.72.
fn a_slow_motor_slows_altitude<T: Float>() {
    let airframe = Airframe::<T> { motor_time_constant: T::f(0.1), ..Airframe::quadx_1kg() };
    let r = rule(Constants { tau: 0.1, ..QUADX });
    close("altitude", r.altitude, 1.44, 1e-15);
    close("pid altitude", r.pid_altitude, 0.72, 1e-15);
    close("omega_att", r.attitude, 5.968_384, 1e-6); // still the authority's
    check_tracking(&TrackingGains::<T>::for_airframe(&airframe).unwrap(), &r);
    check_pid(&PidGains::<T>::for_airframe(&airframe).unwrap(), &r);
    let r = rule(Constants { tau: 0.2, ..QUADX });
    close("omega_att", r.attitude, 3.6, 1e-15); // now the motor's
    let airframe = Airframe::<T> { motor_time_constant: T::f(0.2), ..Airframe::quadx_1kg() };
    check_tracking(&TrackingGains::<T>::for_airframe(&airframe).unwrap(), &r);
}
for_both_floats!(a_slow_motor_slows_altitude);

/// The rule is continuous in τ_m (through τ_m → 0) and in the inertia, and
/// never faster for a slower motor or a heavier body.
fn slower_motors_and_more_inertia_never_speed_up<T: Float>() {
    let with_tau = |tau: f64| {
        let a = Airframe::<T> { motor_time_constant: T::f(tau), ..Airframe::crazyflie() };
        TrackingGains::for_airframe(&a).unwrap()
    };
    let at_zero = with_tau(0.0);
    let near_zero = with_tau(1e-9);
    assert_eq!(at_zero.roll.c1, near_zero.roll.c1);
    for (k, (x, y)) in at_zero.adaptation_rate.into_iter().zip(near_zero.adaptation_rate).enumerate() {
        close(&format!("adaptation_rate[{k}] at τ_m → 0"), y.to(), x.to(), 1e-6);
    }
    let (mut last, mut last_alt) = (f64::INFINITY, f64::INFINITY);
    let (mut last_filter, mut last_b) = (f64::INFINITY, f64::INFINITY);
    for k in 0..=400 {
        let tau = f64::from(k) * 5e-4; // 0 … 0.2 s
        let g = with_tau(tau);
        let (c1, alt) = (g.roll.c1.to(), g.altitude.c1.to());
        let (filter, b) = (g.command_filter_omega.to(), g.adaptation_rate[0].to());
        assert!(c1 <= last * (1.0 + 4.0 * T::EPS), "τ_m {tau}: c1 {c1} after {last}");
        assert!(alt <= last_alt * (1.0 + 4.0 * T::EPS), "τ_m {tau}: altitude c1 {alt} after {last_alt}");
        assert!(filter <= last_filter * (1.0 + 4.0 * T::EPS), "τ_m {tau}: ωn {filter} after {last_filter}");
        assert!(b <= last_b + 4.0 * T::EPS, "τ_m {tau}: b rate {b} after {last_b}");
        (last_filter, last_b) = (filter, b);
        // Continuity: d(0.72/τ)/dτ ≤ 0.72/τ², so a step of 5e-4 s moves c1 = 10 s·... by at most this.
        if tau > 0.0 && last.is_finite() {
            let bound = 0.72 / (tau * (tau - 5e-4).max(tau / 2.0)) * 5e-4 + 1e-4 * last;
            assert!((last - c1).abs() <= bound, "τ_m {tau}: jump {last} → {c1}");
        }
        (last, last_alt) = (c1, alt);
    }
    // Over the range where the motor binds the loop does slow down: at 0.2 s, 0.72/0.2 = 3.6 rad/s.
    close("c1 at τ_m 0.2 s", last, 3.6, tol::<T>());
    let mut last = f64::INFINITY;
    for k in -40..=40 {
        let factor = 10f64.powf(f64::from(k) / 20.0); // 0.01 … 100 × the inertia
        let base = Airframe::<T>::quadx_1kg();
        let a = Airframe::<T> { inertia: base.inertia * T::f(factor), ..base };
        let c1 = TrackingGains::for_airframe(&a).unwrap().roll.c1.to();
        let p = PidGains::for_airframe(&a).unwrap().rate_p[0].to();
        assert!(c1 <= last * (1.0 + 4.0 * T::EPS), "inertia × {factor}: c1 {c1} after {last}");
        close("PID rate P follows", p, 2.5 * c1, tol::<T>());
        // ω ∝ √(1/I) while the authority binds: a step of 10^(1/20) moves c1 by at most 12 %.
        assert!(last.is_infinite() || c1 >= last / 1.13, "inertia × {factor}: jump {last} → {c1}");
        last = c1;
    }
    // Continuous through the cone's 35° corner, in Ωmax.
    let mut last = None::<f64>;
    for k in 0..=200 {
        let w = 960.0 + f64::from(k) * 0.4; // T/W 1.96 … 2.12 crosses acos(1.5/(0.9 T/W)) = 35°
        let a = Airframe::<T> { max_rotor_speed: T::f(w), ..Airframe::quadx_1kg() };
        let g = TrackingGains::for_airframe(&a).unwrap();
        let tilt = g.tilt_max.to();
        if let Some(prev) = last {
            // A step of 0.4 rad/s moves T/W ∝ Ωmax² by 2·(T/W)·0.4/Ωmax ≈ 1.6·10⁻³, and
            // acos(1.5/(0.9 T/W)) by at most (1.5/0.9)/((T/W)² sin 35°) ≈ 0.7 times that:
            // 1.2·10⁻³ rad without a jump.
            assert!((tilt - prev).abs() < 2e-3, "Ωmax {w}: tilt {prev} → {tilt}");
        }
        last = Some(tilt);
    }
}
for_both_floats!(slower_motors_and_more_inertia_never_speed_up);

/// f32 and f64 agree to f32 rounding on every preset.
#[test]
fn f32_and_f64_agree() {
    for preset in AirframePreset::ALL {
        let (a32, a64) = (preset.airframe::<f32>(), preset.airframe::<f64>());
        let (g32, g64) = (TrackingGains::for_airframe(&a32).unwrap(), TrackingGains::for_airframe(&a64).unwrap());
        let pairs = [
            (g32.roll.c1, g64.roll.c1),
            (g32.roll.k_i, g64.roll.k_i),
            (g32.yaw.c2, g64.yaw.c2),
            (g32.altitude.k_i, g64.altitude.k_i),
            (g32.horizontal.k_i, g64.horizontal.k_i),
            (g32.tilt_max, g64.tilt_max),
            (g32.thrust_to_weight, g64.thrust_to_weight),
            (g32.command_filter_omega, g64.command_filter_omega),
        ];
        for (i, (x, y)) in pairs.into_iter().enumerate() {
            close(&format!("{} tracking {i}", preset.name()), f64::from(x), y, 16.0 * f64::from(f32::EPSILON));
        }
        let (p32, p64) = (PidGains::for_airframe(&a32).unwrap(), PidGains::for_airframe(&a64).unwrap());
        let pairs = [
            (p32.rate_p[0], p64.rate_p[0]),
            (p32.rate_i[2], p64.rate_i[2]),
            (p32.velocity_i[0], p64.velocity_i[0]),
            (p32.tilt_max, p64.tilt_max),
            (p32.thrust_max, p64.thrust_max),
        ];
        for (i, (x, y)) in pairs.into_iter().enumerate() {
            close(&format!("{} pid {i}", preset.name()), f64::from(x), y, 16.0 * f64::from(f32::EPSILON));
        }
    }
}

fn refused_name<T: Float>(a: &Airframe<T>) -> &'static str {
    let e = TrackingGains::for_airframe(a).unwrap_err();
    let p = PidGains::for_airframe(a).unwrap_err();
    assert_eq!(format!("{e:?}"), format!("{p:?}"), "the two rules refuse alike");
    match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("not a parameter error: {other:?}"),
    }
}

/// An airframe the rule cannot serve is refused by the field's name.
fn refusals_name_the_field<T: Float>() {
    let q = Airframe::<T>::quadx_1kg();
    let nan = T::f(f64::NAN);
    let v = |x: f64, y: f64, z: f64| nalgebra::Vector3::new(T::f(x), T::f(y), T::f(z));
    assert_eq!(refused_name(&Airframe { gravity: T::zero(), ..q }), "gravity");
    assert_eq!(refused_name(&Airframe { mass: nan, ..q }), "mass");
    assert_eq!(refused_name(&Airframe { mass: T::f(-1.0), ..q }), "mass");
    assert_eq!(refused_name(&Airframe { inertia: v(0.0, 0.025, 0.03), ..q }), "inertia.x");
    assert_eq!(refused_name(&Airframe { inertia: v(0.025, f64::INFINITY, 0.03), ..q }), "inertia.y");
    assert_eq!(refused_name(&Airframe { thrust_coefficient: T::f(-5e-6), ..q }), "thrust_coefficient");
    assert_eq!(refused_name(&Airframe { max_rotor_speed: T::zero(), ..q }), "max_rotor_speed");
    assert_eq!(refused_name(&Airframe { motor_time_constant: T::f(-0.01), ..q }), "motor_time_constant");
    assert_eq!(refused_name(&Airframe { motor_time_constant: nan, ..q }), "motor_time_constant");
    let mut on_x_axis = q;
    for r in &mut on_x_axis.rotors {
        r.position.y = T::zero();
    }
    assert_eq!(refused_name(&on_x_axis), "rotors");
    // T/W ≤ 5/3: the cap cannot hold 1.5 × the weight (4·5e-6·Ω² = 5/3·9.81 at Ω ≈ 903.9).
    for w in [903.0, 800.0, 600.0] {
        let a = Airframe { max_rotor_speed: T::f(w), ..q };
        assert_eq!(refused_name(&a), "thrust_to_weight", "Ωmax {w}");
    }
    let just_above = Airframe { max_rotor_speed: T::f(905.0), ..q };
    let g = TrackingGains::for_airframe(&just_above).unwrap();
    assert!(g.tilt_max.to() > 0.0 && g.tilt_max.to() < 0.1);
    // So slow or so heavy that the gains would underflow (in f32 the
    // constants themselves overflow to +inf).
    let glacial = Airframe { motor_time_constant: T::f(1e200), ..q };
    assert_eq!(refused_name(&glacial), "motor_time_constant");
    let leaden = Airframe { inertia: v(1e300, 1e300, 1e300), ..q };
    assert_eq!(refused_name(&leaden), "inertia.x");
    let Error::InvalidParameter { value, .. } = TrackingGains::for_airframe(&leaden).unwrap_err() else {
        unreachable!()
    };
    assert_eq!(value, T::f(1e300).to());
}
for_both_floats!(refusals_name_the_field);

/// The gains build the laws on each preset's parameters.
fn the_laws_accept_them<T: Float>() {
    for preset in AirframePreset::ALL {
        let a = preset.airframe::<T>();
        let hold = || Hold::new(nalgebra::Vector3::new(T::zero(), T::zero(), T::one()), T::zero()).unwrap();
        let params: Params<T> = a.params();
        Tracking::new(params, TrackingGains::for_airframe(&a).unwrap(), hold(), T::f(1e-3)).unwrap();
        Pid::new(params, PidGains::for_airframe(&a).unwrap(), hold(), T::f(1e-3)).unwrap();
    }
}
for_both_floats!(the_laws_accept_them);
