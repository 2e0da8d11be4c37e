//! The PX4-style baseline (MODEL.md §7): hover, integrator clamps through
//! rotor saturation, the saturation rule, a step, the figure-8 and gain
//! validation. Every check runs for f32 and f64.

#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // tick counts from durations
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::Vector3;
use safb_core::{
    ClosedLoop, Controller, Error, Hold, Input, Lissajous, Metrics, MetricsConfig, Params, Pid, PidGains, Quadrotor,
    Reference, Saturation, ShapedSetpoint, Shaper, Shaping, State,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

/// The nominal vehicle and the plant at thrust-to-weight 2.
fn vehicle<T: Float>() -> (Params<T>, Quadrotor<T>) {
    let nominal = Params::<T>::paper();
    (nominal, Quadrotor::new(nominal.with_thrust_to_weight(T::f(2.0))).unwrap())
}

fn hover_start<T: Float>() -> State<T> {
    let mut x0 = State::zeros();
    x0.position.z = T::f(1.0);
    x0
}

fn loop_on<T: Float, R: Reference<T>>(reference: R) -> ClosedLoop<T, Pid<T, R>> {
    let (nominal, plant) = vehicle::<T>();
    let ctrl = Pid::new(nominal, PidGains::default(), reference, T::f(1e-3)).unwrap();
    ClosedLoop::new(plant, ctrl, hover_start()).unwrap()
}

fn holds_hover_with_exact_parameters<T: Float>() {
    let mut sim = loop_on::<T, _>(Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap());
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let row = sim.tick().unwrap();
        worst = worst.max((row.state.position - row.reference.unwrap()).norm().to());
    }
    // At its equilibrium from the first tick (exact parameters, the target, at rest): nothing
    // moves but rounding, under a millimetre (and a milliradian) for f32 too.
    assert!(worst < 1e-3, "hover error {worst} m");
    assert!(sim.state().attitude.norm().to() < 1e-3);
}
for_both_floats!(holds_hover_with_exact_parameters);

fn corrects_a_heavier_plant_with_its_z_integrator<T: Float>() {
    let nominal = Params::<T>::paper();
    let plant = Params { mass: T::f(1.3) * nominal.mass, ..nominal.with_thrust_to_weight(T::f(2.0)) };
    let ctrl = Pid::new(nominal, PidGains::default(), Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap(), T::f(1e-3));
    let mut sim = ClosedLoop::new(Quadrotor::new(plant).unwrap(), ctrl.unwrap(), hover_start()).unwrap();
    for _ in 0..20_000 {
        sim.tick().unwrap();
    }
    let dz = (sim.state().position.z - T::f(1.0)).to().abs();
    // The z loop's slowest pole: −0.46 s⁻¹ (s³ + 4s² + 6s + 2, MODEL.md §7), so after 20 s
    // e^(−9.2) ≈ 10⁻⁴ of the sag (the 0.3 g deficit against 6 s⁻²: decimetres) is left.
    assert!(dz < 1e-2, "z error after 20 s: {dz} m");
    // The integrator carries the missing 30 % of the weight: i_z ≈ 0.3 g.
    let iz = sim.controller().velocity_integral()[2].to();
    assert!((iz - 0.3 * 9.81).abs() < 0.1, "i_z = {iz}");
}
for_both_floats!(corrects_a_heavier_plant_with_its_z_integrator);

/// Runs `steps` ticks toward a raw (unshaped) set-point and checks every
/// integrator against its clamp on every tick; returns the saturated ticks
/// the ticks a rate integrator was frozen on and the ticks the thrust was cut.
fn integrators_in_clamps<T: Float>(target: Vector3<T>, steps: usize) -> (usize, usize, usize) {
    let mut sim = loop_on::<T, _>(Hold::new(target, T::zero()).unwrap());
    let g = PidGains::<f64>::default();
    let tol = 1e-9 + 4.0 * T::EPS;
    let (mut saturated, mut frozen, mut capped) = (0, 0, 0);
    for _ in 0..steps {
        let row = sim.tick().unwrap();
        assert!(row.state.check_finite().is_ok());
        let d = sim.controller().diagnostics();
        let i = d.integral.map(common::Float::to);
        for (k, limit) in g.rate_integral_limit.iter().enumerate() {
            assert!(i[k].abs() <= limit * (1.0 + tol), "rate integrator {k} = {} beyond {limit}", i[k]);
        }
        assert!(i[3].abs() <= 9.81 * (1.0 + tol), "z integrator {} beyond 1 g", i[3]);
        saturated += usize::from(row.saturated);
        frozen += usize::from(d.frozen());
        capped += usize::from(d.thrust_capped);
    }
    (saturated, frozen, capped)
}

fn integrators_stay_in_their_clamps_through_saturation<T: Float>() {
    let (saturated, frozen, _) = integrators_in_clamps::<T>(v3(10.0, 0.0, 1.0), 8_000);
    assert!(saturated > 0, "the 10 m step never saturated the rotors: the test proves nothing");
    assert!(frozen > 0, "saturation never froze a rate integrator");
    // The 10 m step with a 2 m climb: the horizontal thrust is cut to what
    // the 2·weight limit leaves over the vertical (vertical first).
    let (saturated, _, capped) = integrators_in_clamps::<T>(v3(10.0, 0.0, 3.0), 8_000);
    assert!(capped > 0, "the climbing step never reached the thrust limit");
    assert!(saturated > 0, "the climbing step never saturated the rotors");
    // A 4 m climb asks for more than 2·weight vertically: F_z on its bound.
    let (_, _, capped) = integrators_in_clamps::<T>(v3(0.0, 0.0, 5.0), 6_000);
    assert!(capped > 0, "the 4 m climb never reached the thrust limit");
}
for_both_floats!(integrators_stay_in_their_clamps_through_saturation);

fn saturation_freezes_a_rate_integrator_only_in_its_direction<T: Float>() {
    let (nominal, _) = vehicle::<T>();
    let fresh = || Pid::new(nominal, PidGains::default(), Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap(), T::f(1e-3));
    let mut x = hover_start::<T>();
    x.rates.x = T::f(-0.5); // rolling left: the roll rate error and its increment are > 0
    let sat = Saturation { thrust: true, roll: true, pitch: false, yaw: true };
    // The mixer delivered less roll force than asked: the increment (> 0) is frozen.
    let mut pid = fresh().unwrap();
    let cmd = pid.command(T::zero(), &x, T::zero()).unwrap();
    let u = Pid::<T, Hold<T>>::input(&cmd);
    assert!(u.roll_force > T::zero());
    let short = Input { roll_force: u.roll_force * T::f(0.5), ..u };
    pid.adapt(&cmd, &short, &sat).unwrap();
    assert_eq!(pid.rate_integral()[0], T::zero(), "integrated into the saturation");
    assert!(pid.diagnostics().channels[0].frozen);
    // More than asked (the clip fell the other way): it unwinds, so it integrates.
    let mut pid = fresh().unwrap();
    let cmd = pid.command(T::zero(), &x, T::zero()).unwrap();
    let over = Input { roll_force: u.roll_force * T::f(2.0), ..u };
    pid.adapt(&cmd, &over, &sat).unwrap();
    let expected = 33.0 * 0.5 * 1e-3; // I = 33 s⁻² (MODEL.md §7) × the 0.5 rad/s error × dt
    assert!((pid.rate_integral()[0].to() - expected).abs() < 1e-6, "{}", pid.rate_integral()[0]);
    // No saturation flag on the axis: integrates whatever was delivered.
    let mut pid = fresh().unwrap();
    let cmd = pid.command(T::zero(), &x, T::zero()).unwrap();
    pid.adapt(&cmd, &short, &Saturation { roll: false, ..sat }).unwrap();
    assert!((pid.rate_integral()[0].to() - expected).abs() < 1e-6);
}
for_both_floats!(saturation_freezes_a_rate_integrator_only_in_its_direction);

/// The 2 m step's x and z at every tick, predicted from MODEL.md §7's
/// linear loops (as for the figure-8 below: small angles, a_x = g·θ
/// following the commanded acceleration through the attitude P ka and the
/// rate P kr, G(s) = ka kr/(s² + kr s + ka kr); z's thrust acting at once)
/// driven by the shaped set-point the PID is given (p_d, v_d, a_d of the
/// shaper of MODEL.md §6.3, started at rest at the vehicle):
///
/// ```text
/// v_sp = v_d + kp (p_d − p)     a_sp = a_d + kv (v_sp − v) + ki ∫(v_sp − v)
/// ```
///
/// integrated at the loop's 1 ms (semi-implicit Euler); each tick gives
/// x, z and the thrust vector's tilt atan(|a_x|/(g + a_z)). It predicts an
/// overshoot of 0.06 % in x and none in z, the 5 cm band entered at 3.58 s,
/// and a peak tilt of 0.315 rad (18°).
fn linear_step_prediction(target: Vector3<f64>, ticks: usize) -> Vec<(f64, f64, f64)> {
    let g = PidGains::<f64>::default();
    let dt = 1e-3;
    let mut shaper = Shaper::new(Shaping::<f64>::default()).unwrap();
    shaper.reset(Vector3::new(0.0, 0.0, 1.0), 0.0);
    let (ka, kr) = (g.attitude_p[1], g.rate_p[1]);
    // Per axis: p, v, ∫e_v, and x's achieved acceleration and its rate.
    let (mut x, mut z) = ([0.0f64; 5], [1.0f64, 0.0, 0.0]);
    let mut out = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        let r = shaper.step(target, 0.0, dt);
        let command = |axis: usize, p: f64, v: f64, i: f64| {
            let e_v = r.velocity[axis] + g.position_p[axis] * (r.position[axis] - p) - v;
            (r.acceleration[axis] + g.velocity_p[axis] * e_v + g.velocity_i[axis] * i, e_v)
        };
        let (a_sp, e_v) = command(0, x[0], x[1], x[2]);
        x[4] += dt * kr * (ka * (a_sp - x[3]) - x[4]);
        x[3] += dt * x[4];
        x[2] += dt * e_v;
        x[1] += dt * x[3];
        x[0] += dt * x[1];
        let (a_z, e_vz) = command(2, z[0], z[1], z[2]);
        z[2] += dt * e_vz;
        z[1] += dt * a_z;
        z[0] += dt * z[1];
        out.push((x[0], z[0], x[3].abs().atan2(9.81 + a_z)));
    }
    out
}

/// S3 (MODEL.md §8) against `linear_step_prediction`: the overshoot within
/// 1 % of the step of the predicted, the 5 cm band entered within 20 % of
/// the predicted time (what the linear loops leave out: the rate loop's I
/// and D terms, the low-passes, the tilt's nonlinearity, as for the
/// figure-8), the peak tilt within 10 % of the predicted and under §7's
/// 45° limit. The linear loops end 6·10⁻⁵ m from the target and what they
/// leave out holds no steady error (the velocity and rate loops integrate):
/// the run must end within a tenth of the band.
fn tracks_a_2m_step<T: Float>() {
    let to = v3::<f64>(2.0, 0.0, 3.0);
    let target = ShapedSetpoint::new(v3(2.0, 0.0, 3.0), T::zero(), Shaping::default()).unwrap();
    let mut sim = loop_on::<T, _>(target);
    let mut metrics = Metrics::new(MetricsConfig::new(T::f(15.0), v3(0.0, 0.0, 1.0))).unwrap();
    let plant = *sim.plant();
    sim.run(15_000, |row| metrics.record(row, &plant, false)).unwrap();
    let s = metrics.summary();
    assert!(s.finite);
    let predicted = linear_step_prediction(to, 15_000);
    let overshoot = |k: usize, start: f64| {
        let peak = predicted.iter().map(|p| if k == 0 { p.0 } else { p.1 }).fold(f64::NEG_INFINITY, f64::max);
        100.0 * ((peak - start) / (to[k] - start) - 1.0)
    };
    let predicted_overshoot = [overshoot(0, 0.0), 0.0, overshoot(2, 1.0)];
    let band = predicted.iter().rposition(|&(x, z, _)| (x - to.x).hypot(z - to.z) > 0.05).unwrap() + 1;
    let predicted_tilt = predicted.iter().map(|p| p.2).fold(0.0, f64::max);
    let predicted_settling = band as f64 * 1e-3;
    assert!(
        (predicted_overshoot[0] - 0.06).abs() < 0.01 && predicted_overshoot[2].abs() < 0.01,
        "{predicted_overshoot:?}"
    );
    assert!((predicted_settling - 3.58).abs() < 0.01, "{predicted_settling}");
    assert!((predicted_tilt - 0.315).abs() < 0.001, "{predicted_tilt}");
    for (k, (&o, &p)) in s.overshoot_percent.iter().zip(&predicted_overshoot).enumerate() {
        assert!(o <= p + 1.0, "axis {k}: overshoot {o} %, predicted {p} %");
    }
    assert!(
        (s.settling_time_band / predicted_settling - 1.0).abs() < 0.2,
        "into 5 cm at {} s, predicted {predicted_settling} s",
        s.settling_time_band
    );
    assert!((sim.state().position - v3(2.0, 0.0, 3.0)).norm().to() < 0.005, "{:?}", sim.state().position);
    assert!((s.max_tilt / predicted_tilt - 1.0).abs() < 0.1, "tilt {} rad, predicted {predicted_tilt} rad", s.max_tilt);
    assert!(s.max_tilt < 45f64.to_radians());
}
for_both_floats!(tracks_a_2m_step);

/// The figure-8's steady-state error, predicted from the linear loops of
/// MODEL.md §7 (small angles, a = g·θ): with position P kp, velocity PI
/// C(s) = kv + ki/s and velocity and acceleration feed-forward, the achieved
/// acceleration is G(s) times the command, and the error to the reference is
///
/// ```text
/// E/R = s³ (1 − G) / (s³ + G (kv s² + (kv kp + ki) s + ki kp))
/// G(s) = ka kr / (s² + kr s + ka kr)       (attitude P ka, rate P kr)
/// ```
///
/// (with G = 1 the denominator is §7's s³ + 2.5s² + 3.3s + 0.8). The
/// figure-8 is x at ω with amplitude A, y at 2ω with amplitude A/2; its RMS
/// error after the start transient is √((|E(jω)|A)² + (|E(2jω)|A/2)²)/√2,
/// 5.6 cm. The rate loop's integral and derivative terms, its low-passes
/// and the nonlinear tilt are left out of the prediction: the run must land
/// within 20 % of it.
fn follows_the_figure8<T: Float>() {
    let (a, w) = (1.0, 1.0 / 2f64.sqrt());
    let f8 = Lissajous::figure8(T::f(a), T::f(w), T::f(1.0)).unwrap();
    let mut sim = loop_on::<T, _>(f8);
    let mut metrics = Metrics::new(MetricsConfig::new(T::f(30.0), v3(0.0, 0.0, 1.0))).unwrap();
    let plant = *sim.plant();
    sim.run(30_000, |row| metrics.record(row, &plant, false)).unwrap();
    let s = metrics.summary();
    assert!(s.finite);
    let g = PidGains::<f64>::default();
    let (kp, kv, ki) = (g.position_p[0], g.velocity_p[0], g.velocity_i[0]);
    let (ka, kr) = (g.attitude_p[0], g.rate_p[0]);
    let error = |omega: f64| {
        let s = nalgebra::Complex::new(0.0, omega);
        let att = ka * kr / (s * s + kr * s + ka * kr);
        let s3 = s * s * s;
        (s3 * (1.0 - att) / (s3 + att * (kv * s * s + (kv * kp + ki) * s + ki * kp))).norm()
    };
    let predicted = ((error(w) * a).powi(2) + (error(2.0 * w) * a / 2.0).powi(2)).sqrt() / 2f64.sqrt();
    assert!((predicted - 0.056).abs() < 1e-3, "{predicted}");
    let late = s.position_rms_late.to();
    assert!((late / predicted - 1.0).abs() < 0.2, "figure-8 RMS after 10 s {late} m, predicted {predicted} m");
}
for_both_floats!(follows_the_figure8);

#[allow(clippy::needless_pass_by_value)] // takes what the constructor returns
fn invalid<T>(r: Result<T, Error>) -> &'static str {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        Err(e) => panic!("wrong error {e:?}"),
        Ok(_) => panic!("accepted"),
    }
}

fn bad_gains_are_rejected_by_name<T: Float>() {
    let (nominal, _) = vehicle::<T>();
    let hold = || Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap();
    let build = |g: PidGains<T>| Pid::new(nominal, g, hold(), T::f(1e-3));
    let d = PidGains::<T>::default();
    assert!(d.validate().is_ok());
    let cases: [(PidGains<T>, &str); 9] = [
        (PidGains { rate_p: [-T::one(), d.rate_p[1], d.rate_p[2]], ..d }, "rate_p.roll"),
        (PidGains { velocity_i: [d.velocity_i[0], d.velocity_i[1], T::f(f64::NAN)], ..d }, "velocity_i.z"),
        (PidGains { position_p: [d.position_p[0], T::f(-1.0), d.position_p[2]], ..d }, "position_p.y"),
        (PidGains { tilt_max: T::f(2.0), ..d }, "tilt_max"),
        (PidGains { thrust_max: T::f(0.9), ..d }, "thrust_max"),
        (PidGains { thrust_min: T::f(1.0), ..d }, "thrust_min"),
        (PidGains { speed_limit_down: T::zero(), ..d }, "speed_limit_down"),
        (PidGains { rate_limit: [d.rate_limit[0], d.rate_limit[1], T::zero()], ..d }, "rate_limit.yaw"),
        (PidGains { rate_integral_limit: [T::f(f64::INFINITY), T::one(), T::one()], ..d }, "rate_integral_limit.roll"),
    ];
    for (gains, name) in cases {
        assert_eq!(invalid(build(gains)), name);
        assert_eq!(invalid(gains.validate()), name);
    }
    assert_eq!(invalid(Pid::new(nominal, d, hold(), T::zero())), "dt");
    let bad_mass = Params { mass: -T::one(), ..nominal };
    assert_eq!(invalid(Pid::new(bad_mass, d, hold(), T::f(1e-3))), "mass");
}
for_both_floats!(bad_gains_are_rejected_by_name);

fn refuses_a_non_finite_measurement<T: Float>() {
    let (nominal, _) = vehicle::<T>();
    let mut pid =
        Pid::new(nominal, PidGains::default(), Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap(), T::f(1e-3)).unwrap();
    let mut x = hover_start::<T>();
    x.velocity.x = T::f(f64::NAN);
    assert!(matches!(pid.command(T::zero(), &x, T::zero()), Err(Error::NonFiniteMeasurement { name: "x10" })));
    assert!(pid.estimate_names().is_empty());
}
for_both_floats!(refuses_a_non_finite_measurement);

fn integrators_stop_at_their_clamps<T: Float>() {
    // A held rate error with every input delivered: i_ω grows at I·e until the clamp.
    let (nominal, _) = vehicle::<T>();
    let hold = Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap();
    let mut pid = Pid::new(nominal, PidGains::default(), hold, T::f(1e-3)).unwrap();
    let mut x = hover_start::<T>();
    x.rates = v3(-2.0, 2.0, -2.0);
    for k in 0..3000 {
        let cmd = pid.command(T::f(f64::from(k) * 1e-3), &x, T::zero()).unwrap();
        pid.adapt(&cmd, &Pid::<T, Hold<T>>::input(&cmd), &Saturation::NONE).unwrap();
    }
    let i = pid.rate_integral().map(common::Float::to);
    // MODEL.md §7's clamps: 30, 30, 5 rad/s².
    assert!(close(i[0], 30.0) && close(i[1], -30.0) && close(i[2], 5.0), "{i:?}");
}
for_both_floats!(integrators_stop_at_their_clamps);

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-4 * b.abs().max(1.0)
}

fn z_integrator_integrates_conditionally<T: Float>() {
    // 1 m below the target at rest: e_vz = 1 m/s, a_z = 4 + i_z. Once
    // m(a_z + g) reaches 2·weight (i_z = 2g − 4 − g = 5.81 m/s²) F_z sits on
    // its bound and i_z stops growing.
    let (nominal, _) = vehicle::<T>();
    let hold = Hold::new(v3(0.0, 0.0, 1.0), T::zero()).unwrap();
    let mut pid = Pid::new(nominal, PidGains::default(), hold, T::f(1e-3)).unwrap();
    let x = State::zeros();
    for k in 0..10_000 {
        let cmd = pid.command(T::f(f64::from(k) * 1e-3), &x, T::zero()).unwrap();
        pid.adapt(&cmd, &Pid::<T, Hold<T>>::input(&cmd), &Saturation::NONE).unwrap();
    }
    let iz = pid.velocity_integral()[2].to();
    assert!((iz - (9.81 - 4.0)).abs() < 0.01, "i_z = {iz}");
    assert!(pid.diagnostics().thrust_capped);
}
for_both_floats!(z_integrator_integrates_conditionally);

#[test]
fn gains_and_summaries_round_trip_through_serde() {
    let g = PidGains::<f64> { tilt_max: 0.5, ..PidGains::default() };
    let json = serde_json::to_string(&g).unwrap();
    assert_eq!(serde_json::from_str::<PidGains<f64>>(&json).unwrap(), g);
    // Missing fields take the defaults; unknown ones are refused.
    let partial: PidGains<f64> = serde_json::from_str(r#"{"rate_p": [20.0, 20.0, 8.0]}"#).unwrap();
    assert_eq!(partial, PidGains { rate_p: [20.0, 20.0, 8.0], ..PidGains::default() });
    assert!(serde_json::from_str::<PidGains<f64>>(r#"{"rate_pp": 1.0}"#).is_err());
    let s = safb_core::MetricsSummary { position_rms: 0.07, estimate_excursion_index: Some(3), ..Default::default() };
    let back: safb_core::MetricsSummary = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
}

/// MODEL.md §7's back-calculation anti-windup in x and y (PX4's tracking
/// anti-windup, gain 2/kv): while the tilt limit cuts the horizontal
/// acceleration a_sp = kv e_v + I to a_prod, the integrator integrates
/// e_v − (2/kv)(a_sp − a_prod) instead of e_v. Held at a fixed state far
/// from its target (so e_v is fixed: the speed limit, 5 m/s, minus the
/// state's speed), with a_prod = g tan(tilt_max) (hover thrust, 45°), the
/// integrator then settles where that vanishes:
///
/// ```text
/// I* = g tan(tilt_max) − kv e_v / 2
/// ```
///
/// instead of growing by ki e_v per second. First from I = 0 at rest
/// (e_v = 5: I* = 3.56 m/s², where plain integration reaches 40 in 10 s);
/// then, wound up at e_v = 0.5 (I* = 9.19), the state put back at rest:
/// the error says grow, and the integrator must unwind to 3.56. Each tick is
/// also held to the recursion I ← I + dt·ki·(e_v − (2/kv)(a_sp − a_prod)).
fn back_calculation_stops_and_unwinds_the_horizontal_integrators<T: Float>() {
    let (nominal, _) = vehicle::<T>();
    let g = PidGains::<f64>::default();
    let (kp, kv, ki) = (g.position_p[0], g.velocity_p[0], g.velocity_i[0]);
    let a_prod = nominal.gravity.to() * g.tilt_max.tan();
    let dt = 1e-3;
    let tol = 1e3 * T::EPS;
    for axis in 0..2 {
        let unit = |s: f64| if axis == 0 { v3::<T>(s, 0.0, 1.0) } else { v3::<T>(0.0, s, 1.0) };
        let target = Hold::new(unit(20.0), T::zero()).unwrap();
        let mut pid = Pid::new(nominal, PidGains::default(), target, T::f(dt)).unwrap();
        let mut expected = 0.0;
        let mut t = 0.0;
        let mut hold_at = |speed: f64, seconds: f64, pid: &mut Pid<T, Hold<T>>, expected: &mut f64| {
            let mut x = hover_start::<T>();
            x.velocity = unit(speed) - v3(0.0, 0.0, 1.0);
            let e_v = (kp * 20.0).min(g.speed_limit_horizontal) - speed;
            let mut last = pid.velocity_integral()[axis].to();
            for _ in 0..(seconds / dt) as usize {
                let cmd = pid.command(T::f(t), &x, T::zero()).unwrap();
                let a_sp = kv * e_v + *expected;
                let cut = a_sp.abs() > a_prod;
                let e_int = if cut { e_v - 2.0 / kv * (a_sp - a_prod) } else { e_v };
                *expected += dt * ki * e_int;
                assert_eq!(cmd.tilt_limited, cut, "t {t}: tilt_limited");
                pid.adapt(&cmd, &cmd.input, &Saturation::NONE).unwrap();
                let got = pid.velocity_integral()[axis].to();
                assert!(
                    (got - *expected).abs() <= tol * (1.0 + expected.abs()),
                    "t {t}: I = {got}, expected {expected}"
                );
                assert!(pid.velocity_integral()[1 - axis].to().abs() <= tol);
                if cut && e_int < 0.0 {
                    assert!(got < last, "t {t}: saturated with a_sp beyond the cut, I must fall: {got} after {last}");
                }
                last = got;
                t += dt;
            }
            (last, a_prod - kv * e_v / 2.0, e_v)
        };
        let (end, equilibrium, e_v) = hold_at(0.0, 10.0, &mut pid, &mut expected);
        assert!((equilibrium - 3.56).abs() < 0.01, "{equilibrium}");
        assert!((end - equilibrium).abs() < 0.01 * equilibrium, "stopped at {end}, not {equilibrium}");
        assert!(end < 0.1 * ki * e_v * 10.0);
        // Wind up near the cut, then back to rest: the integrator must unwind.
        let (wound, equilibrium, _) = hold_at(4.5, 30.0, &mut pid, &mut expected);
        assert!((wound - equilibrium).abs() < 0.01 * equilibrium && (equilibrium - 9.185).abs() < 0.01, "{wound}");
        let (end, equilibrium, _) = hold_at(0.0, 10.0, &mut pid, &mut expected);
        assert!((end - equilibrium).abs() < 0.01 * equilibrium, "unwound to {end}, not {equilibrium}");
    }
}
for_both_floats!(back_calculation_stops_and_unwinds_the_horizontal_integrators);
