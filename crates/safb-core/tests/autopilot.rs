//! What an autopilot drives the laws with (issue 26): a set-point each tick,
//! the command's outputs (wrench, attitude set-point, body rates and
//! accelerations), and refused ticks that change nothing.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic, clippy::float_cmp, clippy::cast_precision_loss)]

mod common;
use common::Float;
use nalgebra::{Matrix3, Vector3};
use safb_core::{
    AttitudeKinematics, Circle, ClosedLoop, Controller, Error, Gains, Hold, Input, Params, Pid, PidGains, Quadrotor,
    Reference, ReferencePoint, Saturation, Setpoint, State, Tracking, TrackingGains, TrajectorySetpoint,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

fn point<T: Float>(x: f64, y: f64, z: f64) -> ReferencePoint<T> {
    ReferencePoint {
        velocity: v3(0.3, -0.2, 0.1),
        acceleration: v3(0.1, 0.05, 0.0),
        yaw_rate: T::f(0.1),
        ..ReferencePoint::hold(v3(x, y, z), T::f(0.2))
    }
}

/// A measured state off hover, tilted and turning.
fn measured<T: Float>(k: usize) -> State<T> {
    let s = k as f64 * 1e-3;
    let mut x = State::zeros();
    x.position = v3(0.1 + s, -0.05, 0.9);
    x.velocity = v3(0.2, 0.1, -0.05);
    x.attitude = v3(0.05, -0.04, 0.1 + s);
    x.rates = v3(0.1, -0.2, 0.05);
    x
}

fn tracking<T: Float>(kinematics: AttitudeKinematics) -> Tracking<T, Hold<T>> {
    let hold = Hold::new(v3(0.0, 0.0, 1.0), T::f(0.0)).unwrap();
    let p = Params::paper().with_thrust_to_weight(T::f(2.0));
    Tracking::new(p, TrackingGains::default(), hold, T::f(1e-3)).unwrap().with_kinematics(kinematics)
}

/// Five good ticks on `law` (command_to, adapt), from tick `from`.
fn fly<T: Float, R: Reference<T>>(law: &mut Tracking<T, R>, from: usize, to: usize) {
    for k in from..to {
        let t = T::f(k as f64 * 1e-3);
        let cmd = law.command_to(t, &measured(k), T::f(10.0), &point(0.2, 0.1, 1.0)).unwrap();
        law.adapt(&cmd, &cmd.input, &Saturation::NONE).unwrap();
    }
}

/// A refused tick (a NaN measurement, a NaN set-point, a non-finite applied
/// input, an overflowing measurement) leaves the law bit for bit as a twin
/// that never saw it: estimates, diagnostics, and the next command.
fn refused_ticks_change_nothing<T: Float>() {
    for kinematics in [AttitudeKinematics::SmallRate, AttitudeKinematics::BodyRates] {
        let mut law = tracking::<T>(kinematics);
        fly(&mut law, 0, 5);
        let twin = law.clone();
        let t = T::f(5e-3);
        let mut nan_state = measured::<T>(5);
        nan_state.velocity.y = T::f(f64::NAN);
        assert!(matches!(law.command(t, &nan_state, T::f(0.0)), Err(Error::NonFiniteMeasurement { .. })));
        let bad = ReferencePoint { acceleration: v3(0.0, f64::NAN, 0.0), ..point(0.2, 0.1, 1.0) };
        assert!(matches!(
            law.command_to(t, &measured(5), T::f(0.0), &bad),
            Err(Error::InvalidParameter { name: "reference.acceleration", .. })
        ));
        // An overflow of the law's numerics, found after its channels ran.
        let mut huge = measured::<T>(5);
        huge.rates.x = T::max_value().unwrap();
        huge.rates.y = T::max_value().unwrap();
        assert!(law.command_to(t, &huge, T::f(0.0), &point(0.2, 0.1, 1.0)).is_err());
        let cmd = law.command_to(t, &measured(5), T::f(10.0), &point(0.2, 0.1, 1.0)).unwrap();
        let mut applied = cmd.input;
        applied.roll_force = T::f(f64::INFINITY);
        assert!(law.adapt(&cmd, &applied, &Saturation::NONE).is_err());
        law.adapt(&cmd, &cmd.input, &Saturation::NONE).unwrap();
        let mut twin = twin;
        let twin_cmd = twin.command_to(t, &measured(5), T::f(10.0), &point(0.2, 0.1, 1.0)).unwrap();
        twin.adapt(&twin_cmd, &twin_cmd.input, &Saturation::NONE).unwrap();
        assert_eq!(cmd, twin_cmd, "{kinematics:?}");
        assert_eq!(law.estimates(), twin.estimates());
        assert_eq!(law.diagnostics(), twin.diagnostics());
        fly(&mut law, 6, 8);
        fly(&mut twin, 6, 8);
        assert_eq!(law, twin);
    }
}
for_both_floats!(refused_ticks_change_nothing);

/// The paper's law as the special case (no bounds): an applied input that
/// overflows the estimates is refused and nothing changes.
#[test]
fn an_overflowing_adaptation_is_refused_and_undone() {
    let gains = Gains::<f64>::paper_roll();
    let estimates = safb_core::Estimates::true_values(&Quadrotor::new(Params::paper()).unwrap());
    let mut law = Tracking::paper_special_case(estimates, &gains, Setpoint::default(), 1e-3).unwrap();
    let mut x = measured::<f64>(0);
    x.rates = Vector3::new(1e20, 1e20, 1e20); // e2 = q̇, huge but finite
    let cmd = law.command(0.0, &x, 0.0).unwrap();
    let before = law.clone();
    let applied = Input { roll_force: f64::MAX, ..cmd.input };
    assert!(matches!(law.adapt(&cmd, &applied, &Saturation::NONE), Err(Error::NonFiniteEstimate { .. })));
    // Bit for bit (a NaN memo inside makes `==` false on equal values).
    assert_eq!(format!("{law:?}"), format!("{before:?}"));
    let mut paper = safb_core::AdaptiveBackstepping::paper(estimates, &gains, Setpoint::default(), 1e-3).unwrap();
    let before = paper;
    let cmd = paper.command(&x, 0.0).unwrap();
    assert!(matches!(
        paper.adapt(&cmd, &Input { roll_force: f64::MAX, ..cmd.input }),
        Err(Error::NonFiniteEstimate { .. })
    ));
    assert_eq!(paper, before);
}

/// Estimates whose sum overflows while each is finite: the sum's quick
/// test does not clear the step, the exact test does, and it is committed
/// as on a law with ordinary estimates (the channels are independent).
#[test]
fn finite_estimates_whose_sum_overflows_still_adapt() {
    let gains = Gains::<f64>::paper_roll();
    let nominal = safb_core::Estimates::true_values(&Quadrotor::new(Params::paper()).unwrap());
    let mut huge = nominal;
    huge.values[0] = 1e308; // roll's b̂
    huge.values[3] = 1e308; // pitch's b̂: b̂ sums to inf
    let mut law = safb_core::AdaptiveBackstepping::paper(huge, &gains, Setpoint::default(), 1e-3).unwrap();
    let mut twin = safb_core::AdaptiveBackstepping::paper(nominal, &gains, Setpoint::default(), 1e-3).unwrap();
    let x = measured::<f64>(3);
    let (cmd, twin_cmd) = (law.command(&x, 0.0).unwrap(), twin.command(&x, 0.0).unwrap());
    law.adapt(&cmd, &cmd.input).unwrap();
    twin.adapt(&twin_cmd, &twin_cmd.input).unwrap();
    let (got, want) = (law.estimates().values, twin.estimates().values);
    assert_eq!(got[6..], want[6..], "yaw and altitude step as with ordinary estimates");
    assert_ne!(got[6..], nominal.values[6..], "and the step was committed");
}

/// The PID's refusals change nothing either.
fn pid_refused_ticks_change_nothing<T: Float>() {
    let hold = Hold::new(v3(0.0, 0.0, 1.0), T::f(0.0)).unwrap();
    let mut pid = Pid::new(Params::paper(), PidGains::default(), hold, T::f(1e-3)).unwrap();
    for k in 0..5 {
        let cmd = pid.command_to(T::f(k as f64 * 1e-3), &measured(k), T::f(0.0), &point(0.2, 0.1, 1.0)).unwrap();
        pid.adapt(&cmd, &cmd.input, &Saturation::NONE).unwrap();
    }
    let twin = pid.clone();
    let t = T::f(5e-3);
    let bad = ReferencePoint { yaw: T::f(f64::NAN), ..point(0.2, 0.1, 1.0) };
    assert!(matches!(
        pid.command_to(t, &measured(5), T::f(0.0), &bad),
        Err(Error::InvalidParameter { name: "reference.yaw", .. })
    ));
    let mut nan_state = measured::<T>(5);
    nan_state.position.x = T::f(f64::NAN);
    assert!(pid.command(t, &nan_state, T::f(0.0)).is_err());
    let cmd = pid.command_to(t, &measured(5), T::f(0.0), &point(0.2, 0.1, 1.0)).unwrap();
    assert!(pid.adapt(&cmd, &Input { thrust: T::f(f64::NAN), ..cmd.input }, &Saturation::NONE).is_err());
    let mut twin = twin;
    let twin_cmd = twin.command_to(t, &measured(5), T::f(0.0), &point(0.2, 0.1, 1.0)).unwrap();
    assert_eq!(cmd, twin_cmd);
    assert_eq!(pid, twin);
}
for_both_floats!(pid_refused_ticks_change_nothing);

/// A TrajectorySetpoint set each tick and `command_to` with the same point
/// give the same bits; the tick is scored against the point.
fn trajectory_setpoint_is_command_to<T: Float>() {
    let p = Params::paper().with_thrust_to_weight(T::f(2.0));
    let r = TrajectorySetpoint::new(point(0.0, 0.0, 1.0)).unwrap();
    let mut by_reference = Tracking::new(p, TrackingGains::default(), r, T::f(1e-3)).unwrap();
    let mut by_point = tracking::<T>(AttitudeKinematics::SmallRate);
    for k in 0..50 {
        let t = T::f(k as f64 * 1e-3);
        let here = point(0.01 * k as f64, 0.0, 1.0);
        by_reference.reference_mut().set(here).unwrap();
        let a = by_reference.command(t, &measured(k), T::f(0.0)).unwrap();
        let b = by_point.command_to(t, &measured(k), T::f(0.0), &here).unwrap();
        assert_eq!(a, b);
        assert_eq!(by_point.reference_position(t), Some(here.position));
        by_reference.adapt(&a, &a.input, &Saturation::NONE).unwrap();
        by_point.adapt(&b, &b.input, &Saturation::NONE).unwrap();
    }
    assert_eq!(by_reference.estimates(), by_point.estimates());
}
for_both_floats!(trajectory_setpoint_is_command_to);

/// R of Z-Y-X Euler angles, written out (independent of the crate).
fn rotation(eta: &Vector3<f64>) -> Matrix3<f64> {
    let (sp, cp) = eta.x.sin_cos();
    let (st, ct) = eta.y.sin_cos();
    let (sy, cy) = eta.z.sin_cos();
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cp, -sp, 0.0, sp, cp);
    rz * ry * rx
}

/// The body-rate set-point is the body rate of the attitude set-point's
/// rotation (ω̂ = Rᵀ Ṙ, by central differences of R along the ticks), and
/// the body-acceleration set-point the derivative of the body rates; the
/// quaternion is R's, the wrench U with the roll lever. A circle flown on
/// the paper's plant: the set-points turn and tilt.
#[test]
fn body_rate_and_acceleration_setpoints_against_finite_differences() {
    let p = Params::<f64>::paper().with_thrust_to_weight(2.0);
    let circle = Circle::new(Vector3::new(0.0, 0.0, 1.0), 1.0, 2.0, 0.0).unwrap();
    let dt = 1e-3;
    let law = Tracking::new(p, TrackingGains::default(), circle, dt).unwrap();
    let mut x0 = State::zeros();
    x0.position = Vector3::new(1.0, 0.0, 1.0);
    let mut sim = ClosedLoop::new(Quadrotor::new(p).unwrap(), law, x0).unwrap();
    let mut cmds = Vec::new();
    for k in 0..3000u32 {
        let mut shadow = sim.controller().clone();
        let cmd = shadow.command(f64::from(k) * dt, sim.state(), 0.0).unwrap();
        cmds.push(cmd);
        sim.tick().unwrap();
    }
    let mut worst_rate: f64 = 0.0;
    let mut worst_accel: f64 = 0.0;
    let mut largest: (f64, f64) = (0.0, 0.0);
    for k in 1000..2999 {
        let (prev, here, next) = (&cmds[k - 1], &cmds[k], &cmds[k + 1]);
        let r = rotation(&here.attitude_setpoint());
        let r_dot = (rotation(&next.attitude_setpoint()) - rotation(&prev.attitude_setpoint())) / (2.0 * dt);
        let skew = r.transpose() * r_dot;
        let omega = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
        worst_rate = worst_rate.max((omega - here.body_rate_setpoint()).norm());
        let omega_dot = (next.body_rate_setpoint() - prev.body_rate_setpoint()) / (2.0 * dt);
        worst_accel = worst_accel.max((omega_dot - here.body_acceleration_setpoint()).norm());
        largest.0 = largest.0.max(here.body_rate_setpoint().norm());
        largest.1 = largest.1.max(here.body_acceleration_setpoint().norm());
        let q = here.attitude_setpoint_quaternion();
        assert!((q.to_rotation_matrix().matrix() - r).norm() < 1e-12);
        let w = here.wrench();
        assert_eq!(w.x, here.collective_thrust());
        assert_eq!(w.y, here.input.roll_force * p.arm_length);
        assert_eq!(w.z, here.input.pitch_force * p.arm_length);
        assert_eq!(w.w, here.input.yaw_moment);
    }
    assert!(largest.0 > 0.1 && largest.1 > 0.2, "the set-points barely move: {largest:?}");
    // The set-points come from the command filters (ωn = 25 rad/s, MODEL.md §6.4) stepped once a
    // tick: the reported derivatives and the central differences of the stepped sequence differ at
    // first order in ωn·dt = 2.5·10⁻² of the largest (the differences' own error, (ωn dt)²/6, is
    // far below).
    assert!(worst_rate < 1e-2 * largest.0, "body rates off by {worst_rate} (largest {})", largest.0);
    assert!(worst_accel < 2e-2 * largest.1, "body accelerations off by {worst_accel} (largest {})", largest.1);
}

/// The outer loop alone adapts the altitude channel and the x, y integrals,
/// and leaves the attitude channels' estimates as they were.
#[test]
fn outer_loop_adaptation_leaves_the_attitude_channels() {
    let mut law = tracking::<f64>(AttitudeKinematics::BodyRates);
    let before = law.estimates();
    for k in 0..200 {
        let cmd = law.command_to(k as f64 * 1e-3, &measured(k), 0.0, &point(0.5, 0.1, 1.3)).unwrap();
        law.adapt_outer_loop(&cmd, cmd.collective_thrust(), &Saturation::NONE).unwrap();
    }
    let after = law.estimates();
    assert_eq!(after[..8], before[..8]);
    assert_eq!(after[10..], before[10..]);
    assert_ne!(after[9], before[9], "the altitude channel adapts");
    let d = law.diagnostics();
    assert_ne!(d.integral[4], 0.0);
    assert_eq!(d.integral[0], 0.0);
    let cmd = law.command(0.2, &measured(200), 0.0).unwrap();
    assert!(law.adapt_outer_loop(&cmd, f64::NAN, &Saturation::NONE).is_err());
}

/// A set-point 100 m away, handed over raw (issue 26: "never flipped"). The
/// law on body rates flies the Crazyflie's rigid body to it: every tick the
/// vehicle stays upright (cos φ cos θ > 0) and keeps its altitude (the cone
/// keeps the vertical thrust at mg while the horizontal force saturates),
/// and after 30 s it holds the point. The law has no speed limit (MODEL.md
/// §6.3 has none): braking from the speed a 100 m dash builds, the tilt
/// command swings from one side of the cone to the other, and the attitude
/// loop behind the 72 ms motors overshoots it; §9.4's filter on slow motors
/// keeps that within 10° of the cone. A shaped set-point
/// (`ShapedSetpoint`) is the bounded way to fly such a jump. Fails if the
/// cone is not applied to a large horizontal force (the vehicle sinks), the
/// raw point is ignored, or the command filter outruns the motors.
#[test]
fn a_100_m_jump_is_flown_there_upright() {
    use safb_core::{Airframe, RigidBodyLoop};
    let airframe = Airframe::<f64>::crazyflie();
    let gains = TrackingGains::for_airframe(&airframe).unwrap();
    let cone = gains.tilt_max.to_degrees();
    let start = ReferencePoint::hold(v3::<f64>(0.0, 0.0, 1.0), 0.0);
    let law = Tracking::new(airframe.params(), gains, TrajectorySetpoint::new(start).unwrap(), 1e-3)
        .unwrap()
        .with_kinematics(AttitudeKinematics::BodyRates);
    let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law, v3::<f64>(0.0, 0.0, 1.0)).unwrap();
    sim.controller_mut().reference_mut().set(ReferencePoint::hold(v3::<f64>(100.0, 0.0, 1.0), 0.0)).unwrap();
    let mut lowest = f64::INFINITY;
    let mut least_cos_tilt = f64::INFINITY;
    sim.run(30_000, |row| {
        assert!(row.cos_tilt > 0.0, "turned over at t = {}", row.time);
        lowest = lowest.min(row.state.position.z);
        least_cos_tilt = least_cos_tilt.min(row.cos_tilt);
    })
    .unwrap();
    let p = sim.state().position;
    assert!(lowest > 0.5, "sank to z = {lowest}");
    let tilt = least_cos_tilt.acos().to_degrees();
    assert!(tilt < cone + 10.0, "tilted to {tilt}° against the cone's {cone}°");
    assert!((p - v3::<f64>(100.0, 0.0, 1.0)).norm() < 0.1, "at {p:?} after 30 s");
}
