//! Bad input is refused with an error that names it; degenerate numerics on
//! the control path give the documented error, never NaN, Inf or a panic.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use safb_core::{
    AdaptiveBackstepping, Channel, ClosedLoop, Error, Estimates, Gains, Params, Quadrotor, Scenario, Setpoint, State,
};

fn bad_values<T: Float>() -> [T; 5] {
    [T::zero(), T::f(-1.0), T::f(f64::NAN), T::f(f64::INFINITY), T::f(f64::NEG_INFINITY)]
}

#[allow(clippy::needless_pass_by_value)] // takes what the constructor returns
fn invalid_name<T>(r: Result<T, Error>) -> &'static str {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        Err(e) => panic!("wrong error {e:?}"),
        Ok(_) => panic!("accepted"),
    }
}

fn every_invalid_parameter_is_named<T: Float>() {
    type Setter<T> = fn(&mut Params<T>, T);
    let fields: [(&str, Setter<T>); 10] = [
        ("gravity", |p, v| p.gravity = v),
        ("mass", |p, v| p.mass = v),
        ("arm_length", |p, v| p.arm_length = v),
        ("inertia_x", |p, v| p.inertia_x = v),
        ("inertia_y", |p, v| p.inertia_y = v),
        ("inertia_z", |p, v| p.inertia_z = v),
        ("rotor_inertia", |p, v| p.rotor_inertia = v),
        ("thrust_factor", |p, v| p.thrust_factor = v),
        ("drag_factor", |p, v| p.drag_factor = v),
        ("max_rotor_speed", |p, v| p.max_rotor_speed = Some(v)),
    ];
    for (field, set) in fields {
        for bad in bad_values::<T>() {
            let mut p = Params::paper();
            set(&mut p, bad);
            // Jr may be 0 (a rotor inertia neglected, as rotorpy's airframes do): Jr ≥ 0.
            if field == "rotor_inertia" && bad == T::zero() {
                assert!(Quadrotor::new(p).is_ok());
                continue;
            }
            assert_eq!(invalid_name(Quadrotor::new(p)), field, "{field} = {bad}");
            let msg = Quadrotor::new(p).unwrap_err().to_string();
            let requirement = if field == "rotor_inertia" { ">= 0" } else { "> 0" };
            assert!(msg.contains(field) && msg.contains(requirement), "{msg}");
        }
    }
    // The divisors must also have a finite reciprocal: the smallest
    // subnormal of either float is > 0 but 1/x overflows.
    let tiny = if core::mem::size_of::<T>() == 4 { T::f(1e-45) } else { T::f(5e-324) };
    assert!(tiny > T::zero() && !(T::one() / tiny).is_finite());
    for (field, set) in fields
        .into_iter()
        .filter(|(f, _)| ["mass", "inertia_x", "inertia_y", "inertia_z", "thrust_factor", "drag_factor"].contains(f))
    {
        let mut p = Params::paper();
        set(&mut p, tiny);
        assert_eq!(invalid_name(Quadrotor::new(p)), field, "{field} = {tiny}");
        assert!(Quadrotor::new(p).unwrap_err().to_string().contains("finite reciprocal"));
    }
    assert!(Quadrotor::new(Params::<T>::paper()).is_ok());
    assert!(Quadrotor::new(Params::<T>::os4()).is_ok());
    assert!(Quadrotor::new(Params::<T> { max_rotor_speed: None, ..Params::paper() }).is_ok());
}
for_both_floats!(every_invalid_parameter_is_named);

fn invalid_gains_dt_setpoints_and_estimates<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    let truth = Estimates::true_values(&quad);
    let gains = Gains::<T>::paper_roll();
    let dt = T::f(1e-3);
    let build = |e: Estimates<T>, g: &Gains<T>, s: Setpoint<T>, dt: T| AdaptiveBackstepping::paper(e, g, s, dt);
    assert!(build(truth, &gains, Setpoint::default(), dt).is_ok());
    for bad in bad_values::<T>() {
        assert_eq!(invalid_name(build(truth, &gains, Setpoint::default(), bad)), "dt");
    }
    for i in 0..8 {
        let mut c = gains.c_vector();
        c[i] = T::f(-1.0);
        let g = Gains::from_vectors(c, gains.adaptation);
        assert_eq!(
            invalid_name(build(truth, &g, Setpoint::default(), dt)),
            ["c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8"][i]
        );
    }
    for i in 0..10 {
        let mut g = gains;
        g.adaptation[i] = T::f(f64::NAN);
        assert_eq!(invalid_name(build(truth, &g, Setpoint::default(), dt)), format!("gamma{}", i + 1));
    }
    let s = Setpoint { yaw: T::f(f64::INFINITY), ..Setpoint::default() };
    assert_eq!(invalid_name(build(truth, &gains, s, dt)), "setpoint.yaw");
    // Effectiveness estimates φ̂1, φ̂4, φ̂7, φ̂10 must be > 0; the others finite.
    for j in 0..10 {
        let effectiveness = matches!(j, 0 | 3 | 6 | 9);
        let candidates = if effectiveness { bad_values::<T>().to_vec() } else { bad_values::<T>()[2..].to_vec() };
        for bad in candidates {
            let mut e = truth;
            e.values[j] = bad;
            assert_eq!(invalid_name(build(e, &gains, Setpoint::default(), dt)), format!("phi{}", j + 1));
            let mut ctrl = build(truth, &gains, Setpoint::default(), dt).unwrap();
            assert!(ctrl.set_estimates(e).is_err());
            assert_eq!(ctrl.estimates(), truth, "a refused set_estimates changes nothing");
        }
    }
}
for_both_floats!(invalid_gains_dt_setpoints_and_estimates);

fn scenario_duration_and_dt<T: Float>() {
    let s = Scenario::<T>::paper(2).unwrap();
    assert_eq!(s.steps(), Ok(10_000));
    for bad in bad_values::<T>() {
        assert_eq!(invalid_name(Scenario { duration: bad, ..s.clone() }.steps()), "duration");
        assert_eq!(invalid_name(Scenario { dt: bad, ..s.clone() }.closed_loop()), "dt");
    }
    // dt longer than the run: refused (it would run one tick past the duration).
    assert_eq!(invalid_name(Scenario { duration: T::f(1e-5), ..s.clone() }.steps()), "dt");
    assert_eq!(invalid_name(Scenario { duration: T::f(1.0), dt: T::f(1.5), ..s.clone() }.steps()), "dt");
    // Rotors that cannot lift the vehicle (thrust-to-weight <= 1): refused up front.
    for ratio in [0.5, 1.0] {
        let params = Params::<T>::paper().with_thrust_to_weight(T::f(ratio));
        assert_eq!(invalid_name(Quadrotor::new(params)), "max_rotor_speed", "T/W = {ratio}");
    }
    assert!(Quadrotor::new(Params::<T>::paper().with_thrust_to_weight(T::f(1.01))).is_ok());
    assert!(Scenario::<T>::paper(1).is_none() && Scenario::<T>::paper(11).is_none());
}
for_both_floats!(scenario_duration_and_dt);

fn paper_controller<T: Float>() -> (Quadrotor<T>, AdaptiveBackstepping<T>) {
    let quad = Quadrotor::<T>::paper();
    let ctrl = AdaptiveBackstepping::paper(
        Estimates::true_values(&quad),
        &Gains::paper_pitch_yaw(),
        Setpoint::default(),
        T::f(1e-3),
    )
    .unwrap();
    (quad, ctrl)
}

fn non_finite_measurements_are_refused<T: Float>() {
    let (quad, mut ctrl) = paper_controller::<T>();
    let before = ctrl;
    for i in 0..12 {
        for bad in [T::f(f64::NAN), T::f(f64::INFINITY)] {
            let mut x = [T::f(0.01); 12];
            x[i] = bad;
            let x = State::from_paper_array(x);
            let expected = Error::NonFiniteMeasurement {
                name: ["x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8", "x9", "x10", "x11", "x12"][i],
            };
            assert_eq!(ctrl.command(&x, T::zero()), Err(expected));
            assert_eq!(ctrl.update(&x, T::zero()), Err(expected));
            assert!(ClosedLoop::new(quad, ctrl, x).is_err());
        }
    }
    let x = State::zeros();
    assert_eq!(ctrl.command(&x, T::f(f64::NAN)), Err(Error::NonFiniteMeasurement { name: "omega_r" }));
    assert_eq!(ctrl, before, "refused updates change nothing");
    // A non-finite applied input is refused by adapt, and changes nothing.
    let cmd = ctrl.command(&x, T::zero()).unwrap();
    let mut applied = cmd.input;
    applied.yaw_moment = T::f(f64::NAN);
    assert!(ctrl.adapt(&cmd, &applied).is_err());
    assert_eq!(ctrl, before);
}
for_both_floats!(non_finite_measurements_are_refused);

fn a_tilt_past_ninety_degrees_is_refused<T: Float>() {
    let (_, ctrl) = paper_controller::<T>();
    for (phi, theta) in [(1.6, 0.0), (0.0, -1.6), (3.0, 0.2), (core::f64::consts::FRAC_PI_2, 0.0)] {
        let mut x = State::zeros();
        x.attitude.x = T::f(phi);
        x.attitude.y = T::f(theta);
        match ctrl.command(&x, T::zero()) {
            Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta }) => assert!(cos_phi_cos_theta <= 1e-7),
            // cos(π/2) rounds to a tiny positive number: the thrust is then huge but finite.
            Ok(cmd) => assert!(cmd.input.is_finite() && phi == core::f64::consts::FRAC_PI_2),
            Err(e) => panic!("{e}"),
        }
    }
}
for_both_floats!(a_tilt_past_ninety_degrees_is_refused);

/// An adaptation gain so large that φ̂1 crosses zero in one tick: the next
/// command is refused (InvalidEffectiveness), and the closed loop stops
/// there with its state unchanged, never producing NaN.
fn an_effectiveness_estimate_driven_through_zero_is_refused<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    let mut gains = Gains::<T>::paper_roll();
    gains.adaptation[0] = T::f(1e7);
    let ctrl =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &gains, Setpoint::default(), T::f(1e-3)).unwrap();
    let mut x = State::zeros();
    x.attitude.x = T::f(0.1);
    x.rates.x = T::f(1.0); // φ̇ > 0 with U2 < 0: φ̂1' = γ1 φ̇ U2 < 0
    let mut sim = ClosedLoop::new(quad, ctrl, x).unwrap();
    sim.tick().unwrap();
    assert!(sim.controller().estimates().values[0] < T::zero());
    let frozen = sim.clone();
    match sim.tick() {
        Err(Error::InvalidEffectiveness { channel: Channel::Roll, value }) => assert!(value < 0.0),
        other => panic!("{other:?}"),
    }
    assert_eq!(sim, frozen, "a refused tick changes nothing");
    assert!(sim.state().check_finite().is_ok());
}
for_both_floats!(an_effectiveness_estimate_driven_through_zero_is_refused);

#[test]
fn an_overflowing_command_is_refused() {
    let (_, mut ctrl) = paper_controller::<f64>();
    let mut e = ctrl.estimates();
    e.values[2] = 1e308; // φ̂3, times θ̇ ψ̇ = 100
    ctrl.set_estimates(e).unwrap();
    let mut x = State::zeros();
    x.rates = [0.0, 10.0, 10.0].into();
    assert_eq!(ctrl.command(&x, 0.0), Err(Error::NonFiniteCommand { channel: Channel::Roll }));
}

#[test]
fn errors_display_what_is_wrong() {
    let e = Error::InvalidParameter { name: "mass", value: -1.0, requirement: "finite and > 0" };
    assert_eq!(e.to_string(), "invalid mass = -1: must be finite and > 0");
    // Values far from 1 in scientific notation, not hundreds of digits.
    let e = Error::InvalidParameter { name: "mass", value: 5e-324, requirement: "finite and > 0" };
    assert_eq!(e.to_string(), "invalid mass = 5e-324: must be finite and > 0");
    let e = Error::ThrustAxisDegenerate { cos_phi_cos_theta: -1e300 };
    assert!(e.to_string().contains("= -1e300 < 0.01"), "{e}");
    let e = Error::InvalidEffectiveness { channel: Channel::Roll, value: f64::NAN };
    assert!(e.to_string().contains("estimate is NaN"), "{e}");
    let e = Error::InvalidEffectiveness { channel: Channel::Pitch, value: 0.0 };
    assert!(e.to_string().contains("pitch"));
    let _: &dyn core::error::Error = &e;
}

/// Parameters each valid whose model constants or true estimates leave the
/// normal floats are refused, naming the constant or the estimate.
fn derived_constants_must_be_normal<T: Float>() {
    let huge = T::f(if T::EPS > 1e-10 { 1e38 } else { 1e308 });
    let arm = Params { arm_length: huge, ..Params::paper() };
    assert_eq!(invalid_name(Quadrotor::new(arm)), "b1");
    let heavy = Params { mass: huge, ..Params::paper() };
    assert_eq!(invalid_name(Quadrotor::new(heavy)), "phi10");
    assert!(Quadrotor::new(Params::<T>::paper()).is_ok());
}
for_both_floats!(derived_constants_must_be_normal);
