//! The laws on a rigid body (MODEL.md §9.3–§9.5): the body-rate law
//! against §6.1 where W = I, its Lyapunov function along a tilted
//! flight, hover and the adaptation carrying a mass error on every
//! airframe, the parameter schedule, and scenario files.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use nalgebra::Vector3;
use safb_core::{
    study, Airframe, AirframePreset, AttitudeKinematics, Circle, Controller, GainRule, Hold, Law, Lissajous,
    ParameterSchedule, PlantModel, RigidBody, RigidBodyLoop, RigidBodyState, Scenario, State, Tracking, TrackingGains,
};

/// With φ = θ = 0 and φ̇ = θ̇ = 0, W(η) = I and Ẇ⁻¹ = 0 exactly: the
/// body-rate law's command is §6.1's, bit for bit (Ωr = 0, so that the
/// gyroscopic regressor, whose sign differs between the plants, is ±0).
#[test]
fn body_rate_law_at_w_identity_is_section_6_1_bit_for_bit() {
    let nominal = Airframe::<f64>::quadx_1kg().params();
    let gains = TrackingGains::for_airframe(&Airframe::quadx_1kg()).unwrap();
    for (psi, psi_dot, dx, dz, vz) in [
        (0.0, 0.0, 0.3, -0.2, 0.1),
        (0.7, -0.4, -1.0, 0.5, -0.3),
        (-2.5, 1.3, 2.0, 0.0, 0.0),
        (3.0, 0.2, 0.0, 0.1, 0.5),
    ] {
        let target = Hold::new(Vector3::new(dx, 0.4, 1.0 + dz), 0.2).unwrap();
        let mut small = Tracking::new(nominal, gains, target, 1e-3).unwrap();
        let mut body = small.clone().with_kinematics(AttitudeKinematics::BodyRates);
        let mut x = State::zeros();
        x.position = Vector3::new(0.0, 0.0, 1.0);
        x.attitude.z = psi;
        x.rates.z = psi_dot;
        x.velocity.z = vz;
        let a = small.command(0.0, &x, 0.0).unwrap().input;
        let b = body.command(0.0, &x, 0.0).unwrap().input;
        for (p, q) in [(a.thrust, b.thrust), (a.roll_force, b.roll_force), (a.pitch_force, b.pitch_force)] {
            assert_eq!(p.to_bits(), q.to_bits(), "ψ = {psi}: {a:?} vs {b:?}");
        }
        assert_eq!(a.yaw_moment.to_bits(), b.yaw_moment.to_bits(), "ψ = {psi}");
    }
}

/// V = ½|e1|² + ½ξᵀKIξ + ½|e2|² (with the altitude channel's own terms)
/// along a nominal rigid-body flight on a circle that tilts the vehicle
/// about 30°, exact estimates, no adaptation: V̇ = −e1ᵀC1e1 − e2ᵀC2e2 −
/// (sliding) ≤ 0 in continuous time, so under the 1 ms hold it may rise
/// only by what the hold and the command filters' discretisation add,
/// O(dt²) of V's own scale per tick. The test holds every tick after the
/// start-up to V_{k+1} ≤ V_k + 1e-9 (V itself is ~1e-4 there), and the
/// flight to a tilt of at least 25°.
#[test]
fn lyapunov_of_section_9_3_does_not_rise_at_thirty_degrees() {
    let airframe = Airframe::<f64>::paper();
    let mut gains = TrackingGains::for_airframe(&airframe).unwrap();
    gains.adaptation_rate = [0.0; 10];
    gains.disturbance_gamma = [0.0; 3];
    gains.leakage = 0.0;
    gains.tilt_max = 40f64.to_radians();
    // a = r ω² = g tan 30° on a 2 m circle.
    let omega = (9.81 * 30f64.to_radians().tan() / 2.0).sqrt();
    let circle = Circle::new(Vector3::new(0.0, 0.0, 1.0), 2.0, omega, 0.0).unwrap();
    let law =
        Tracking::new(airframe.params(), gains, circle, 1e-3).unwrap().with_kinematics(AttitudeKinematics::BodyRates);
    let start = Vector3::new(2.0, 0.0, 1.0);
    let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law, start).unwrap();
    let (mut last, mut worst, mut max_tilt, mut checked) = (f64::NAN, f64::NEG_INFINITY, 0.0f64, 0);
    for k in 0..20_000 {
        let row = sim.tick().unwrap();
        let d = sim.controller().diagnostics();
        let free = !d.tilt_limited && !d.thrust_capped && d.channels.iter().all(|c| !c.frozen) && !row.saturated;
        if k > 8_000 && free && last.is_finite() {
            worst = worst.max(d.lyapunov_tracking - last);
            checked += 1;
        }
        last = if free { d.lyapunov_tracking } else { f64::NAN };
        max_tilt = max_tilt.max(row.cos_tilt.acos());
    }
    assert!(checked > 10_000, "only {checked} free ticks");
    assert!(max_tilt.to_degrees() > 25.0, "tilt {}°", max_tilt.to_degrees());
    assert!(worst <= 1e-9, "V rose by {worst:e} in one tick");
}

/// Every preset hovers on its own rule's gains: 5 s at (0, 0, 1) from the
/// hover state, still there to 1 mm, level to 0.01°.
#[test]
fn every_preset_hovers_on_its_rule() {
    for preset in AirframePreset::ALL {
        let mut s = Scenario::<f64> { duration: 5.0, ..Scenario::default() };
        s.controller.law = Law::Tracking;
        s.plant.model = PlantModel::RigidBody;
        s.airframe.preset = preset;
        s.initial_state.position.z = 1.0;
        let mut sim = s.rigid_tracking_loop().unwrap();
        sim.run(5_000, |_| ()).unwrap();
        let x = sim.state().to_state().unwrap();
        assert!((x.position - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-3, "{}: {:?}", preset.name(), x.position);
        assert!(x.attitude.norm() < 1e-2f64.to_radians(), "{}: {:?}", preset.name(), x.attitude);
    }
}

/// MODEL.md §9.5: with every integral gain at zero, S1 (the true vehicle
/// 30 % heavier) leaves |mean z error| over the last 10 s ≤ 0.5 cm on
/// every airframe: the estimates, not an integrator, carry the mismatch.
#[test]
fn adaptation_carries_the_mass_error_without_integrators() {
    for preset in AirframePreset::ALL {
        let mut s = study::scenario_on("S1", Law::Tracking, 600.0, Some(preset)).unwrap();
        let (mut g, _) = s.gains_resolved().unwrap();
        for c in [&mut g.roll, &mut g.pitch, &mut g.yaw, &mut g.altitude, &mut g.horizontal] {
            c.k_i = 0.0;
        }
        s.controller.tracking = g;
        s.controller.gain_rule = GainRule::Given;
        let outcome = s.run(|_| ()).unwrap();
        assert!(outcome.stopped.is_none(), "{}", preset.name());
        let z = outcome.metrics.last_window_mean[2];
        assert!(z.abs() <= 5e-3, "{}: mean z error {z}", preset.name());
    }
}

/// The schedule moves the true vehicle and only it: the plant's mass is
/// nominal before the step and 1.3 × after, the mixer (the controller's
/// belief) stays nominal; a schedule that ends at a mass ≤ 0 is refused.
#[test]
fn schedule_changes_the_plant_not_the_controller() {
    let airframe = Airframe::<f64>::crazyflie();
    let law = Tracking::new(
        airframe.params(),
        TrackingGains::for_airframe(&airframe).unwrap(),
        Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap(),
        1e-3,
    )
    .unwrap()
    .with_kinematics(AttitudeKinematics::BodyRates);
    let schedule = ParameterSchedule { start: 0.01, mass: 1.3, inertia: 1.15, ..ParameterSchedule::none() };
    let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law.clone(), Vector3::z())
        .unwrap()
        .with_schedule(schedule)
        .unwrap();
    let nominal_max = sim.mixer().max_thrust();
    sim.run(9, |_| ()).unwrap();
    assert_eq!(sim.plant().airframe().mass, 0.030);
    sim.run(2, |_| ()).unwrap();
    assert!((sim.plant().airframe().mass - 0.039).abs() < 1e-15);
    assert!((sim.plant().airframe().inertia.x - 1.15 * 1.43e-5).abs() < 1e-18);
    assert_eq!(sim.mixer().max_thrust(), nominal_max);
    let bad = ParameterSchedule { mass: -0.5, ..ParameterSchedule::none() };
    let e = RigidBodyLoop::hovering(&airframe, airframe, law, Vector3::z()).unwrap().with_schedule(bad).unwrap_err();
    assert!(e.to_string().contains("schedule.mass"), "{e}");
}

/// A rigid-body scenario from a file: the plant model, a preset with a
/// field laid over it, four rotors of the user's, a schedule; it
/// round-trips through TOML and flies.
#[test]
fn scenario_files_describe_an_airframe() {
    let text = r#"
duration = 2.0
[controller]
law = "tracking"
[plant]
model = "rigid_body"
[plant.schedule]
start = 1.0
mass = 1.2
[airframe]
preset = "quadx_1kg"
mass = 1.1
[[airframe.rotor]]
position = [0.2, 0.15, 0.0]
spin = 1.0
[[airframe.rotor]]
position = [0.2, -0.15, 0.0]
spin = -1.0
[[airframe.rotor]]
position = [-0.2, -0.15, 0.0]
spin = 1.0
[[airframe.rotor]]
position = [-0.2, 0.15, 0.0]
spin = -1.0
"#;
    let s = Scenario::<f64>::from_toml(text).unwrap();
    assert_eq!(s.plant.model, PlantModel::RigidBody);
    let a = s.nominal_airframe().unwrap();
    assert_eq!(a.mass, 1.1);
    assert_eq!(a.rotors[1].position, Vector3::new(0.2, -0.15, 0.0));
    assert_eq!(a.max_rotor_speed, 1000.0); // the preset's
    assert_eq!(s.plant.schedule.mass, 1.2);
    let back = Scenario::<f64>::from_toml(&s.to_toml().unwrap()).unwrap();
    assert_eq!(back, s);
    let outcome = s.run(|_| ()).unwrap();
    assert!(outcome.stopped.is_none());
    // Two rotors on one line (the roll lever is zero): refused, by name.
    let flat = text.replace("0.15, 0.0]", "0.0, 0.0]");
    let e = Scenario::<f64>::from_toml(&flat).unwrap_err();
    assert!(e.to_string().contains("rotor"), "{e}");
    let e = Scenario::<f64>::from_toml("[plant]\nmodel = \"rigid\"").unwrap_err();
    assert!(e.to_string().contains("rigid_body"), "{e}");
}

/// The paper plant's loops refuse a rigid-body scenario instead of
/// silently flying the other plant.
#[test]
fn paper_loops_refuse_a_rigid_body_scenario() {
    let mut s = Scenario::<f64>::default();
    s.plant.model = PlantModel::RigidBody;
    assert!(s.closed_loop().unwrap_err().to_string().contains("plant.model"));
    assert!(s.simulation().is_err());
    assert!(s.rigid_body_loop().is_ok());
}

/// The 12-state read out of the rigid body is Euler angles and their
/// rates: a state given that way comes back from the plant unchanged.
#[test]
fn twelve_state_round_trips_through_the_plant_state() {
    let mut x = State::<f64>::zeros();
    x.attitude = Vector3::new(0.3, -0.4, 2.0);
    x.rates = Vector3::new(0.5, -0.2, 0.9);
    x.position = Vector3::new(1.0, 2.0, 3.0);
    x.velocity = Vector3::new(-1.0, 0.5, 0.25);
    let plant = RigidBody::new(Airframe::<f64>::crazyflie()).unwrap();
    let r = RigidBodyState::from_state(&x, nalgebra::Vector4::repeat(plant.hover_speed())).unwrap();
    let back = r.to_state().unwrap();
    let d = back.to_paper_array().iter().zip(x.to_paper_array()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(d < 1e-14, "{back:?}");
}

/// The law given the read-out's W(η) commands the same bits as the law
/// building W(η) itself, along a tilting, windy figure-8, f32 and f64; each
/// row holds x_k in the 12-state and as the plant carries it.
#[test]
fn law_on_the_read_out_kinematics_is_the_law_bit_for_bit() {
    fn along<T: safb_core::Real>() {
        let lit = |x: f64| -> T { nalgebra::convert(x) };
        let airframe = Airframe::<T>::crazyflie();
        let figure8 = Lissajous::figure8(lit(1.0), lit(core::f64::consts::FRAC_1_SQRT_2), lit(1.0)).unwrap();
        let gains = TrackingGains::for_airframe(&airframe).unwrap();
        let law = Tracking::new(airframe.params(), gains, figure8, lit(1e-3))
            .unwrap()
            .with_kinematics(AttitudeKinematics::BodyRates);
        let start = Vector3::new(T::zero(), T::zero(), lit(1.0));
        let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law, start)
            .unwrap()
            .with_wind(Vector3::new(lit(1.0), T::zero(), T::zero()))
            .unwrap();
        for _ in 0..1500 {
            let (t, state) = (sim.time(), *sim.state());
            let omega_r = sim.plant().residual_speed(&state);
            let (x, kinematics) = state.to_state_with_kinematics().unwrap();
            let a = sim.controller().clone().command(t, &x, omega_r).unwrap().input;
            let b = sim.controller().clone().command_with_kinematics(t, &x, omega_r, &kinematics).unwrap().input;
            assert_eq!(a, b, "t = {t:?}");
            let row = sim.tick().unwrap();
            assert_eq!(row.cos_tilt, safb_core::AttitudeTrig::cos_tilt_of(&x.attitude));
            let body = safb_core::BodyAttitude { attitude: state.attitude, body_rates: state.body_rates };
            assert_eq!((row.state, row.body), (x, Some(body)));
        }
    }
    along::<f32>();
    along::<f64>();
}

/// The PID on body rates likewise: the read-out's W(η) gives the command
/// it builds for itself, bit for bit, along a circle.
#[test]
fn pid_on_the_read_out_kinematics_is_the_pid_bit_for_bit() {
    let airframe = Airframe::<f64>::quadx_1kg();
    let circle = Circle::new(Vector3::new(0.0, 0.0, 1.0), 1.0, 1.5, 0.0).unwrap();
    let law =
        safb_core::Pid::new(airframe.params(), safb_core::PidGains::for_airframe(&airframe).unwrap(), circle, 1e-3)
            .unwrap()
            .with_kinematics(AttitudeKinematics::BodyRates);
    let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law, Vector3::new(1.0, 0.0, 1.0)).unwrap();
    let mut tilted = 0.0f64;
    for _ in 0..3000 {
        let (t, state) = (sim.time(), *sim.state());
        let omega_r = sim.plant().residual_speed(&state);
        let (x, kinematics) = state.to_state_with_kinematics().unwrap();
        let a = sim.controller().clone().command(t, &x, omega_r).unwrap().input;
        let b = sim.controller().clone().command_with_kinematics(t, &x, omega_r, &kinematics).unwrap().input;
        assert_eq!(a, b, "t = {t}");
        tilted = tilted.max(x.attitude.x.abs());
        sim.tick().unwrap();
    }
    assert!(tilted > 0.05, "{tilted}");
}

/// A row's per-axis saturation is the nominal mixer's for the tick's
/// command: a fast yaw spin saturates yaw on the Crazyflie while the
/// thrust, roll and pitch are delivered (PX4's order cuts the yaw first).
#[test]
fn a_row_carries_the_mixers_per_axis_saturation() {
    let airframe = Airframe::<f64>::crazyflie();
    let gains = TrackingGains::for_airframe(&airframe).unwrap();
    let target = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap();
    let law =
        Tracking::new(airframe.params(), gains, target, 2e-3).unwrap().with_kinematics(AttitudeKinematics::BodyRates);
    let mut spinning = RigidBody::new(airframe).unwrap().hover_state(Vector3::new(0.0, 0.0, 1.0));
    spinning.body_rates.z = 100.0;
    let mut sim = RigidBodyLoop::new(&airframe, airframe, law, spinning).unwrap();
    let mut yaw_only = 0;
    for k in 0..50 {
        let (x, kinematics) = sim.state().to_state_with_kinematics().unwrap();
        let omega_r = sim.plant().residual_speed(sim.state());
        let mut law = sim.controller().clone();
        let cmd = law.command_with_kinematics(sim.time(), &x, omega_r, &kinematics).unwrap();
        let expected = sim.mixer().mix(&cmd.wrench()).saturation;
        let row = sim.tick().unwrap();
        assert_eq!(row.saturation, expected, "tick {k}");
        assert_eq!(row.saturated, expected.any(), "tick {k}");
        yaw_only += usize::from(expected.yaw && !expected.thrust && !expected.roll && !expected.pitch);
    }
    assert!(yaw_only > 10, "{yaw_only} ticks saturated yaw alone");
}
