//! The tracking law of MODEL.md §6: its special case is the paper's law, its
//! Lyapunov function does not rise, projection keeps every estimate in its
//! bounds, saturation freezes the adaptation, and it leaves no offset under
//! a heavier plant or a constant wind.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::Vector3;
use safb_core::{
    ClosedLoop, Controller, Disturbance, Estimates, Hold, NoiseLevels, PaperFigure, Params, Quadrotor, Reference,
    Saturation, ShapedSetpoint, Shaping, State, Tracking, TrackingGains,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

/// The studies' vehicle: the paper's parameters with rotors at T/W 2.
fn nominal<T: Float>() -> Params<T> {
    Params::paper().with_thrust_to_weight(T::f(2.0))
}

/// At rest in hover at (0, 0, 1).
fn hover_state<T: Float>() -> State<T> {
    let mut x = State::zeros();
    x.position.z = T::f(1.0);
    x
}

fn setpoint<T: Float>(x: f64, y: f64, z: f64) -> ShapedSetpoint<T> {
    ShapedSetpoint::new(v3(x, y, z), T::f(0.0), Shaping::default()).unwrap()
}

/// The true values of the 13 estimates for a plant (no disturbance: d = 0).
fn truth<T: Float>(p: &Params<T>) -> [T; 13] {
    let phi = Estimates::true_values(&Quadrotor::new(*p).unwrap()).values;
    core::array::from_fn(|k| if k < 10 { phi[k] } else { T::f(0.0) })
}

/// §6.1: with c1 = kI = ks = 0, no d terms, no robustification and
/// constant set-points the tracking law is the paper's law. Both loops run
/// side by side over the nine figures; every state must agree to 1e-12 in
/// f64 (the special case divides U1 by b̂ and cos φ cos θ separately, the
/// paper's law by their product: an ulp a tick) and to f32 rounding
/// accumulated over 10⁴ ticks in f32.
fn special_case_is_the_paper_law<T: Float>() {
    let tol = if T::EPS > 1e-10 { 2e-5 } else { 1e-12 };
    for figure in PaperFigure::ALL {
        let scenario = figure.scenario::<T>();
        let mut paper = scenario.closed_loop().unwrap();
        let plant = *paper.plant();
        let estimates = Estimates::true_values(&plant);
        let special = Tracking::paper_special_case(estimates, &scenario.gains, scenario.setpoint, scenario.dt).unwrap();
        let mut tracking = ClosedLoop::new(plant, special, scenario.initial_state).unwrap();
        let mut worst = 0.0f64;
        for _ in 0..scenario.steps().unwrap() {
            let a = paper.tick().unwrap();
            let b = tracking.tick().unwrap();
            for (p, q) in a.state.to_paper_array().iter().zip(b.state.to_paper_array().iter()) {
                worst = worst.max((p.to() - q.to()).abs());
            }
            for (p, q) in a.estimates.values.iter().zip(b.estimates.iter()) {
                worst = worst.max((p.to() - q.to()).abs() / p.to().abs().max(1.0));
            }
        }
        assert!(worst <= tol, "figure {}: the special case departs by {worst:e} (tolerance {tol:e})", figure.figure);
        // And it regulates like the paper's law.
        assert!(figure.residual_percent(tracking.state()) < 1.0);
    }
}
for_both_floats!(special_case_is_the_paper_law);

/// One tick by hand: command, rotor map and clip, adapt, RK4.
fn manual_tick<T: Float, R: Reference<T>>(
    ctrl: &mut Tracking<T, R>,
    plant: &Quadrotor<T>,
    x: &mut State<T>,
    omega_r: &mut T,
    t: T,
) -> (safb_core::TrackingCommand<T>, Saturation, [T; 13]) {
    let cmd = Controller::command(ctrl, t, x, *omega_r).unwrap();
    let commanded = plant.rotor_speeds_squared(&cmd.input);
    let (clipped, saturated) = plant.clip_speeds_squared(&commanded);
    let sat = if saturated { Saturation::of_rotors(&commanded, &clipped) } else { Saturation::NONE };
    let (applied, new_omega_r) = plant.rotor_output(&clipped);
    let before = ctrl.estimates();
    Controller::adapt(ctrl, &cmd, &applied, &sat).unwrap();
    *x = plant.step(x, &applied, new_omega_r, ctrl.dt());
    *omega_r = new_omega_r;
    (cmd, sat, before)
}

/// §6.1: along a nominal run (no noise, no saturation, no leakage, no dead
/// zone) each channel's V = ½e1² + ½kI ξ² + ½e2² + ½θ̃ᵀΓ⁻¹θ̃ + b̃²/(2γb)
/// does not rise, with the estimates starting 20 % off.
///
/// In continuous time V̇ = −D, D = c1 e1² + c2 e2² + ks e2 sat(e2/ε) ≥ 0.
/// The loop is discrete: a zero-order hold over dt, forward-Euler
/// adaptation and a command filter stepped by semi-implicit Euler each make
/// the one-tick change ΔV = −dt·D + O(dt²), and at dt = 1 ms the O(dt²)
/// part (dt² times the squares of the loop's rates, the fastest the command
/// filter's 2ζωn = 35 s⁻¹: ≤ 1.3·10⁻³ W against the slowest channel's
/// decay dt·2 min(c1, c2)·W = 4·10⁻³ W, W = ½(e1² + e2²)) is below half the
/// decay. So V must fall every tick by at least ½dt·D of the tick before.
/// Near rest D vanishes and the held Ωr (the law uses Ωr_k, the rotors
/// deliver Ωr_{k+1}) and rounding remain: 16 ε V plus (ε·scale)². With
/// wrong estimates the plant's acceleration differs from the law's by
/// m = b̃u + θ̃ᵀY over the held tick; the adaptation cancels the e2·m cross
/// term to first order only, leaving ≤ ½(dt·m)² (a turning point: from
/// e2 = 0 the tick ends at e2 = dt·m): we allow 2(dt·m)². V must also end
/// below where it started in every channel.
fn lyapunov_does_not_rise<T: Float>() {
    let p = nominal::<T>();
    let plant = Quadrotor::new(p).unwrap();
    let gains = TrackingGains::<T> { leakage: T::f(0.0), dead_zone_factor: T::f(0.0), ..Default::default() };
    let reference = ShapedSetpoint::new(v3(0.1, -0.1, 1.1), T::f(0.1), Shaping::default()).unwrap();
    let tunings = [gains.roll, gains.pitch, gains.yaw, gains.altitude];
    let mut ctrl = Tracking::new(p, gains, reference, T::f(1e-3)).unwrap();
    let truth = truth(&p);
    let mut start = truth;
    for (k, e) in start.iter_mut().enumerate().take(10) {
        *e *= T::f(if k % 2 == 0 { 0.8 } else { 1.2 });
    }
    ctrl.set_estimates(&start).unwrap();
    let (mut x, mut omega_r) = (hover_state::<T>(), T::f(0.0));
    x.rates = v3(0.05, -0.05, 0.02);
    let eps = T::EPS;
    let mut previous: Option<([f64; 4], [f64; 4], [f64; 4])> = None; // (V, D, m)
    let (mut first, mut last) = ([0.0; 4], [0.0; 4]);
    for k in 0..8000 {
        let t = T::f(f64::from(k) * 1e-3);
        let cmd = Controller::command(&mut ctrl, t, &x, omega_r).unwrap();
        let v = ctrl.lyapunov(&x, &truth).map(common::Float::to);
        let d = ctrl.diagnostics();
        // D = c1 e1² + c2 e2² + ks e2 sat(e2/ε), the continuous-time decay rate.
        let w: [f64; 4] = core::array::from_fn(|c| {
            let (e1, e2) = (d.tracking_error[c].to(), d.sliding_surface[c].to());
            let g = &tunings[c];
            let sat = (e2 / g.epsilon.to()).clamp(-1.0, 1.0);
            g.c1.to() * e1 * e1 + g.c2.to() * e2 * e2 + g.k_s.to() * e2 * sat
        });
        // The unmatched acceleration per channel, from the truth: m = b̃u + θ̃ᵀY.
        let est = ctrl.estimates();
        let err: [f64; 13] = core::array::from_fn(|i| (truth[i].to() - est[i].to()).abs());
        let (w_, u) = (x.rates.map(common::Float::to), cmd.input);
        let om = omega_r.to();
        let m = [
            err[0] * u.roll_force.to().abs() + err[1] * (w_.y * om).abs() + err[2] * (w_.y * w_.z).abs() + err[10],
            err[3] * u.pitch_force.to().abs() + err[4] * (w_.x * om).abs() + err[5] * (w_.x * w_.z).abs() + err[11],
            err[6] * u.yaw_moment.to().abs() + err[7] * (w_.x * w_.y).abs() + err[12],
            err[9] * u.thrust.to().abs() + err[8],
        ];
        let commanded = plant.rotor_speeds_squared(&cmd.input);
        let (clipped, saturated) = plant.clip_speeds_squared(&commanded);
        assert!(!saturated, "tick {k}: the nominal run must not saturate: {:?} {:?}", cmd.input, commanded);
        let (applied, new_omega_r) = plant.rotor_output(&clipped);
        Controller::adapt(&mut ctrl, &cmd, &applied, &Saturation::NONE).unwrap();
        x = plant.step(&x, &applied, new_omega_r, T::f(1e-3));
        omega_r = new_omega_r;
        if k == 0 {
            first = v;
        }
        if let Some((v_prev, w_prev, m_prev)) = previous {
            for c in 0..4 {
                let allowed = -0.5 * 1e-3 * w_prev[c]
                    + 2.0 * (1e-3 * m_prev[c]).powi(2)
                    + 16.0 * eps * v_prev[c]
                    + (eps * 10.0).powi(2);
                assert!(
                    v[c] - v_prev[c] <= allowed,
                    "tick {k}, channel {c}: ΔV = {:e}, above {allowed:e} (V = {:e})",
                    v[c] - v_prev[c],
                    v_prev[c]
                );
            }
        }
        previous = Some((v, w, m));
        last = v;
    }
    for c in 0..4 {
        // The estimate terms only fall as far as the estimates converge, so
        // compare against the tracking part's start.
        assert!(last[c] < first[c], "channel {c}: V went from {:e} to {:e}", first[c], last[c]);
    }
}
for_both_floats!(lyapunov_does_not_rise);

/// §6.2: from adversarial starts (on and beyond the bounds, 0.5× and 2×
/// the truth) and under twice the design noise for 120 s, every estimate
/// stays inside its projection bounds at every tick.
fn projection_holds_under_noise<T: Float>() {
    let p = nominal::<T>();
    let plant = Quadrotor::new(p).unwrap();
    let truth = truth(&p);
    let template = Tracking::new(p, TrackingGains::default(), setpoint::<T>(0.0, 0.0, 1.0), T::f(1e-3)).unwrap();
    let (lower, upper) = template.bounds();
    let starts: [[T; 13]; 4] = [
        lower,
        core::array::from_fn(|k| upper[k] + (upper[k] - lower[k])), // beyond: clamped onto the bounds
        core::array::from_fn(|k| truth[k] * T::f(0.5)),
        core::array::from_fn(|k| truth[k] * T::f(2.0)),
    ];
    let noise = NoiseLevels {
        angle: T::f(2.0 * 0.5f64.to_radians()),
        rate: T::f(0.1),
        position: T::f(0.02),
        velocity: T::f(0.1),
        seed: 11,
    };
    for (i, start) in starts.iter().enumerate() {
        let mut ctrl = template.clone();
        ctrl.set_estimates(start).unwrap();
        for (k, (&e, (&lo, &hi))) in ctrl.estimates().iter().zip(lower.iter().zip(upper.iter())).enumerate() {
            assert!(lo <= e && e <= hi, "start {i}: estimate {k} = {e} set outside [{lo}, {hi}]");
        }
        let mut sim = ClosedLoop::new(plant, ctrl, hover_state()).unwrap().with_noise(noise).unwrap();
        for tick in 0..120_000 {
            let row = sim.tick().unwrap();
            for (k, (&e, (&lo, &hi))) in row.estimates.iter().zip(lower.iter().zip(upper.iter())).enumerate() {
                assert!(lo <= e && e <= hi, "start {i}, tick {tick}: estimate {k} = {e} outside [{lo}, {hi}]");
            }
        }
        // Lost: farther than 10 noise σ's (2 cm) of position from the hover.
        assert!((sim.state().position - v3(0.0, 0.0, 1.0)).norm().to() < 0.2, "start {i}: lost the hover");
    }
}
for_both_floats!(projection_holds_under_noise);

/// §6.2, anti-windup. (a) In a raw (unshaped) 2 m climb at T/W 2 the
/// thrust caps and the rotors clip; while a channel saturates its
/// estimates and integral state must not move. (b) In the 2 m step of §8 S3
/// (to (2, 0, 3), shaped) the control coefficients' estimates stay within
/// 2 % of the truth (adapting through saturation drove φ̂10 to 0.71 of its
/// value). A raw step is no test of (b): its first e2 is −c1·2 m = −4 m/s
/// with exact estimates, and the gradient law moves φ̂10 by ~10 % on that
/// alone, outside saturation — which is why set-points are shaped.
fn saturation_freezes_adaptation<T: Float>() {
    let p = nominal::<T>();
    let plant = Quadrotor::new(p).unwrap();
    let truth = truth(&p);
    let reference = Hold::new(v3(0.0, 0.0, 3.0), T::f(0.0)).unwrap();
    let mut ctrl = Tracking::new(p, TrackingGains::default(), reference, T::f(1e-3)).unwrap();
    let (mut x, mut omega_r) = (hover_state::<T>(), T::f(0.0));
    let mut saturated_ticks = 0;
    for k in 0..12_000 {
        let xi_before = ctrl.diagnostics().integral;
        let (_, sat, before) = manual_tick(&mut ctrl, &plant, &mut x, &mut omega_r, T::f(f64::from(k) * 1e-3));
        let after = ctrl.estimates();
        let d = ctrl.diagnostics();
        // (saturated, the channel's estimates, its ξ slot)
        let channels: [(bool, &[usize], usize); 4] = [
            (sat.roll, &[0, 1, 2, 10], 0),
            (sat.pitch, &[3, 4, 5, 11], 1),
            (sat.yaw, &[6, 7, 12], 2),
            (sat.thrust || d.thrust_capped, &[8, 9], 3),
        ];
        for (c, (frozen, indices, slot)) in channels.into_iter().enumerate() {
            if frozen {
                saturated_ticks += 1;
                assert!(d.channels[c].frozen, "tick {k}: channel {c} saturated but not flagged frozen");
                for &i in indices {
                    assert_eq!(before[i], after[i], "tick {k}: estimate {i} moved while channel {c} saturated");
                }
                assert_eq!(xi_before[slot], d.integral[slot], "tick {k}: ξ of channel {c} moved while saturated");
            } else {
                assert!(!d.channels[c].frozen, "tick {k}: channel {c} frozen without saturating");
            }
        }
    }
    assert!(saturated_ticks > 100, "the raw 2 m climb must saturate ({saturated_ticks} channel-ticks)");
    // After 12 s: the altitude's slowest pole (−0.46 s⁻¹, MODEL.md §6.4) leaves e^(−5.5) ≈ 0.4 % of the 2 m.
    assert!((x.position - v3(0.0, 0.0, 3.0)).norm().to() < 0.01, "did not reach the climb: {:?}", x.position);

    let mut sim = ClosedLoop::new(
        plant,
        Tracking::new(p, TrackingGains::default(), setpoint::<T>(2.0, 0.0, 3.0), T::f(1e-3)).unwrap(),
        hover_state(),
    )
    .unwrap();
    let mut min_ratio = f64::INFINITY;
    for _ in 0..15_000 {
        let row = sim.tick().unwrap();
        for i in [0, 3, 6, 9] {
            min_ratio = min_ratio.min(row.estimates[i].to() / truth[i].to());
        }
    }
    // 2 %: an order under the 29 % MODEL.md §6.2 saw when adapting through saturation.
    assert!(min_ratio >= 0.98, "a control coefficient's estimate fell to {min_ratio} of its true value");
}
for_both_floats!(saturation_freezes_adaptation);

/// §6.1 (Barbalat): with the plant 30 % heavier than the controller
/// believes, the hover error is below 1 mm after 20 s (the paper's law
/// keeps an offset, MODEL.md §4). The bound: the altitude channel's
/// slowest pole is −0.46 s⁻¹ (MODEL.md §6.4), so after 20 s its transient
/// is e^(−9.2) ≈ 10⁻⁴ of its start, and the start (the weight deficit,
/// g(1 − 1/1.3) = 2.3 m/s², against the channel's 1 + c1 c2 + kI = 6 s⁻²)
/// is some decimetres: a few 10⁻⁵ m.
fn no_offset_with_a_heavier_plant<T: Float>() {
    let p = nominal::<T>();
    let heavy = Quadrotor::new(Params { mass: p.mass * T::f(1.3), ..p }).unwrap();
    let ctrl = Tracking::new(p, TrackingGains::default(), setpoint::<T>(0.0, 0.0, 1.0), T::f(1e-3)).unwrap();
    let mut sim = ClosedLoop::new(heavy, ctrl, hover_state()).unwrap();
    for k in 0..25_000 {
        let row = sim.tick().unwrap();
        if k >= 20_000 {
            let e = (row.state.position - v3(0.0, 0.0, 1.0)).norm().to();
            assert!(e < 1e-3, "t = {} s: hover error {e} m", f64::from(k) * 1e-3);
        }
    }
}
for_both_floats!(no_offset_with_a_heavier_plant);

/// §8 S4: a constant wind force (0.3 N along x) and body roll torque
/// (0.005 N·m) leave no steady error: the integral states and the
/// disturbance estimates take them up. The bounds: the push is
/// 0.3 N / 0.65 kg = 0.46 m/s², against the x loop's 1 + c1 c2 + kI =
/// 3.3 s⁻² stiffness about 14 cm at most, so above 1 cm; the x loop's
/// slowest pole is −0.30 s⁻¹ (MODEL.md §6.4), e^(−0.3·50) ≈ 3·10⁻⁷ of that
/// is left after 50 s, under 10⁻⁴ m.
fn constant_wind_leaves_no_steady_error<T: Float>() {
    let p = nominal::<T>();
    let plant = Quadrotor::new(p).unwrap();
    let ctrl = Tracking::new(p, TrackingGains::default(), setpoint::<T>(0.0, 0.0, 1.0), T::f(1e-3)).unwrap();
    let wind = Disturbance { force: v3(0.3, 0.0, 0.0), torque: v3(0.005, 0.0, 0.0), ..Disturbance::default() };
    let mut sim = ClosedLoop::new(plant, ctrl, hover_state()).unwrap().with_disturbance(wind).unwrap();
    let mut peak = 0.0f64;
    for k in 0..60_000 {
        let row = sim.tick().unwrap();
        let e = (row.state.position - v3(0.0, 0.0, 1.0)).norm().to();
        peak = peak.max(e);
        if k >= 50_000 {
            assert!(e < 1e-4, "t = {} s: error {e} m under constant wind", f64::from(k) * 1e-3);
        }
    }
    assert!(peak > 0.01, "the wind must push the vehicle first (peak {peak} m)");
}
for_both_floats!(constant_wind_leaves_no_steady_error);

/// A seeded noise run is reproducible bit for bit; another seed differs.
fn seeded_noise_is_reproducible<T: Float>() {
    let p = nominal::<T>();
    let run = |seed: u64| {
        let ctrl = Tracking::new(p, TrackingGains::default(), setpoint::<T>(0.0, 0.0, 1.0), T::f(1e-3)).unwrap();
        let noise = NoiseLevels {
            angle: T::f(0.5f64.to_radians()),
            rate: T::f(0.05),
            position: T::f(0.01),
            velocity: T::f(0.05),
            seed,
        };
        let mut sim =
            ClosedLoop::new(Quadrotor::new(p).unwrap(), ctrl, hover_state()).unwrap().with_noise(noise).unwrap();
        sim.simulate(3000).unwrap()
    };
    let (a, b, c) = (run(5), run(5), run(6));
    assert_eq!(a, b, "the same seed must give the same run");
    assert_ne!(a.last().unwrap().state, c.last().unwrap().state, "another seed must give another run");
}
for_both_floats!(seeded_noise_is_reproducible);

/// `Scenario::tracking_loop` (static dispatch) runs the closed loop that
/// `Scenario::simulation` (through `AnyController`) runs, bit for bit,
/// noise and wind included.
fn tracking_loop_is_the_simulation<T: Float>() {
    let mut s = safb_core::Scenario::<T> { controller: safb_core::ControllerSpec::default(), ..Default::default() };
    s.controller.law = safb_core::Law::Tracking;
    s.noise = NoiseLevels { angle: T::f(0.01), rate: T::f(0.05), position: T::f(0.01), velocity: T::f(0.05), seed: 3 };
    s.disturbance =
        safb_core::Disturbance { force: v3(0.3, 0.0, 0.0), torque: v3(0.005, 0.0, 0.0), ..Default::default() };
    let (mut any, mut fixed) = (s.simulation().unwrap(), s.tracking_loop().unwrap());
    for _ in 0..2000 {
        let (a, b) = (any.tick().unwrap(), fixed.tick().unwrap());
        assert_eq!((a.state, a.input, a.estimates.as_ref()), (b.state, b.input, &b.estimates[..]));
    }
}
for_both_floats!(tracking_loop_is_the_simulation);

/// A configuration error names its field.
#[test]
fn bad_gains_are_refused_by_name() {
    let p = nominal::<f64>();
    let bad = |g: TrackingGains<f64>| match Tracking::new(p, g, setpoint::<f64>(0.0, 0.0, 1.0), 1e-3) {
        Err(safb_core::Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected a refusal, got {other:?}"),
    };
    let d = TrackingGains::<f64>::default();
    assert_eq!(bad(TrackingGains { tilt_max: 2.0, ..d }), "tilt_max");
    assert_eq!(bad(TrackingGains { thrust_to_weight: 1.0, ..d }), "thrust_to_weight");
    let mut g = d;
    g.roll.epsilon = 0.0;
    assert_eq!(bad(g), "roll.epsilon");
    let mut g = d;
    g.altitude.c2 = f64::NAN;
    assert_eq!(bad(g), "altitude.c2");
    assert!(Tracking::new(p, d, setpoint::<f64>(0.0, 0.0, 1.0), 0.0).is_err());
}
