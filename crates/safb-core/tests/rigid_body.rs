//! The rigid-body plant (MODEL.md §9.1) against what holds independently
//! of its code: conservation laws of the free rigid body, closed-form
//! spins and motor responses, hand-computed drag, the paper's plant (§2)
//! term for term, and a fine-step integration of its own derivative.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

mod common;
use common::Float;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};
use safb_core::{
    quaternion_of_euler, Airframe, AirframePreset, Environment, Error, Quadrotor, RigidBody, RigidBodyState, State,
    Wrench,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

fn v4<T: Float>(a: [f64; 4]) -> Vector4<T> {
    Vector4::new(T::f(a[0]), T::f(a[1]), T::f(a[2]), T::f(a[3]))
}

fn to64<T: Float>(x: &RigidBodyState<T>) -> RigidBodyState<f64> {
    RigidBodyState {
        position: x.position.map(Float::to),
        velocity: x.velocity.map(Float::to),
        attitude: Quaternion::from(x.attitude.coords.map(Float::to)),
        body_rates: x.body_rates.map(Float::to),
        rotor_speeds: x.rotor_speeds.map(Float::to),
    }
}

fn rotation(q: &Quaternion<f64>) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(*q).to_rotation_matrix().into_inner()
}

/// No gravity, no drag, no motor lag, the rotors held at Ωmin = Ωmax = 0
/// (no force, no torque) and an asymmetric inertia: a free rigid body.
fn free_body<T: Float>() -> Airframe<T> {
    Airframe {
        gravity: T::zero(),
        inertia: v3(0.011, 0.023, 0.031),
        rotor_inertia: T::zero(),
        min_rotor_speed: T::zero(),
        max_rotor_speed: T::zero(),
        motor_time_constant: T::zero(),
        rotor_drag: T::zero(),
        induced_drag: T::zero(),
        parasitic_drag: Vector3::zeros(),
        ..Airframe::quadx_1kg()
    }
}

fn energy(j: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    0.5 * w.dot(&j.component_mul(w))
}

/// A torque-free body: ½ωᵀJω and the inertial angular momentum R J ω are
/// conserved. RK4's error per step is of order (|ω| dt)⁵ ≈ 1e-14 here
/// (|ω| ≈ 1.4 rad/s), 1e4 steps: a drift below 1e-10 relative.
#[test]
fn free_body_conserves_energy_and_angular_momentum() {
    let plant = RigidBody::new(free_body::<f64>()).unwrap();
    let j = plant.airframe().inertia;
    let mut x = RigidBodyState {
        attitude: quaternion_of_euler(&Vector3::new(0.3, -0.2, 1.0)),
        body_rates: Vector3::new(0.4, -1.1, 0.7),
        ..RigidBodyState::default()
    };
    let (e0, l0) = (energy(&j, &x.body_rates), rotation(&x.attitude) * j.component_mul(&x.body_rates));
    let calm = Environment::default();
    let (mut worst_e, mut worst_l) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        x = plant.step(&x, &Vector4::zeros(), &calm, 1e-3);
        worst_e = worst_e.max((energy(&j, &x.body_rates) - e0).abs() / e0);
        let l = rotation(&x.attitude) * j.component_mul(&x.body_rates);
        worst_l = worst_l.max((l - l0).norm() / l0.norm());
    }
    assert!(worst_e < 1e-10, "energy drift {worst_e:e}");
    assert!(worst_l < 1e-10, "angular momentum drift {worst_l:e}");
    // It tumbled: the body rates are far from where they started.
    assert!((x.body_rates - Vector3::new(0.4, -1.1, 0.7)).norm() > 0.1);
}

/// With Jr ≠ 0 and the rotors spinning, the conserved quantity is the
/// total angular momentum R (Jω − Jr Ωr e3) (the rotors spin opposite to
/// s_i, MODEL.md §9.1): a conservation law that fixes the gyroscopic
/// term's sign. The rotors sit at the centre with k_m = 0, so they exert
/// no torque; their thrust only moves the centre of mass.
#[test]
fn gyroscopic_term_conserves_body_and_rotor_momentum() {
    let mut airframe =
        Airframe { rotor_inertia: 1e-4, moment_coefficient: 0.0, max_rotor_speed: 1000.0, ..free_body::<f64>() };
    for r in &mut airframe.rotors {
        r.position = Vector3::zeros();
    }
    let plant = RigidBody::new(airframe).unwrap();
    let (j, jr) = (airframe.inertia, airframe.rotor_inertia);
    let speeds = Vector4::new(300.0, 200.0, 300.0, 200.0);
    let start = RigidBodyState {
        attitude: quaternion_of_euler(&Vector3::new(-0.5, 0.4, 2.0)),
        body_rates: Vector3::new(0.9, 0.3, -0.6),
        rotor_speeds: speeds,
        ..RigidBodyState::default()
    };
    let mut x = start;
    let omega_r = plant.residual_speed(&x);
    assert_eq!(omega_r, 200.0);
    let momentum = |x: &RigidBodyState<f64>| {
        rotation(&x.attitude) * (j.component_mul(&x.body_rates) - Vector3::new(0.0, 0.0, jr * omega_r))
    };
    let (l0, e0) = (momentum(&x), energy(&j, &x.body_rates));
    let mut worst = 0.0f64;
    for _ in 0..5_000 {
        x = plant.step(&x, &speeds, &Environment::default(), 1e-3);
        worst = worst.max((momentum(&x) - l0).norm() / l0.norm());
    }
    assert!(worst < 1e-10, "total angular momentum drift {worst:e}");
    assert!((energy(&j, &x.body_rates) - e0).abs() < 1e-10 * e0);
    // The body's own momentum R J ω is not conserved: the rotors matter.
    let body = |x: &RigidBodyState<f64>| rotation(&x.attitude) * j.component_mul(&x.body_rates);
    assert!((body(&x) - body(&start)).norm() > 1e-3 * l0.norm());
}

/// A spin ω about a principal axis stays constant, and q(t) = q0 ⊗
/// (cos(|ω|t/2), sin(|ω|t/2)·ω/|ω|) (body rates multiply on the right).
fn principal_spin_matches_the_closed_form<T: Float>() {
    let plant = RigidBody::new(free_body::<T>()).unwrap();
    let q0 = quaternion_of_euler(&v3::<T>(0.2, -0.4, 0.9));
    let (dt, steps) = (1e-3, 2_000);
    for (axis, rate) in [(0usize, 3.0), (1, -2.0), (2, 5.0)] {
        let mut w = Vector3::zeros();
        w[axis] = rate;
        let mut x = RigidBodyState { attitude: q0, body_rates: w.map(T::f), ..RigidBodyState::default() };
        for _ in 0..steps {
            x = plant.step(&x, &Vector4::zeros(), &Environment::default(), T::f(dt));
        }
        let half = 0.5 * rate * dt * f64::from(steps);
        let mut spin = Vector3::zeros();
        spin[axis] = half.sin();
        let q0_64 = Quaternion::from(q0.coords.map(Float::to));
        let expected = q0_64 * Quaternion::from_parts(half.cos(), spin);
        let x64 = to64(&x);
        // RK4's phase error, (|ω| dt/2)⁵/120 a step (q̇ = ½ Ω(ω) q has the
        // eigenvalues ±i|ω|/2), over 2 000 steps; then rounding.
        let phase = f64::from(steps) * (0.5 * rate.abs() * dt).powi(5) / 120.0;
        let tol = 3.0 * phase + 50.0 * T::EPS;
        assert!(
            (x64.attitude.coords - expected.coords).norm() < tol,
            "axis {axis}: {:?} vs {expected:?}",
            x64.attitude
        );
        assert!((x64.body_rates - w).norm() < 10.0 * T::EPS * rate.abs());
    }
}
for_both_floats!(principal_spin_matches_the_closed_form);

/// Each preset's hover state, flown at the hover speeds, stays put: the
/// thrust 4 k_f Ω² balances m g to rounding (an acceleration of a few ulp
/// of g), the torques cancel, nothing moves the air.
fn hover_is_an_equilibrium<T: Float>() {
    for preset in AirframePreset::ALL {
        let plant = RigidBody::new(preset.airframe::<T>()).unwrap();
        let start = plant.hover_state(v3(1.0, -2.0, 3.0));
        let command = Vector4::repeat(plant.hover_speed());
        let mut x = start;
        for _ in 0..1_000 {
            x = plant.step(&x, &command, &Environment::default(), T::f(1e-3));
        }
        let x = to64(&x);
        // |a| ≤ 8 ulp of g over t = 1 s: |Δp| ≤ ½ a t², |v| ≤ a t.
        let a = 8.0 * T::EPS * 9.81;
        assert!((x.position - to64(&start).position).norm() <= 0.5 * a + 1e-300, "{}: {:?}", preset.name(), x.position);
        assert!(x.velocity.norm() <= a, "{}: {:?}", preset.name(), x.velocity);
        assert!(x.body_rates.norm() <= 1e3 * T::EPS, "{}: {:?}", preset.name(), x.body_rates);
        assert!((x.attitude.coords - Quaternion::identity().coords).norm() <= 1e3 * T::EPS);
        assert!((x.rotor_speeds - to64(&start).rotor_speeds).norm() <= 10.0 * T::EPS * x.rotor_speeds.norm());
    }
}
for_both_floats!(hover_is_an_equilibrium);

/// MODEL.md §9.1's check: with drag off on the plus frame, reading the
/// Euler-angle rates as body rates (η̇ = ω, the paper's small-rate model),
/// the paper's plant (§2) and this one give the same accelerations —
/// translational exactly, angular except the gyroscopic term, whose sign
/// §2 flips: ω̇ − (φ̈, θ̈, ψ̈)_§2 = −2·(−a2 θ̇ Ωr, a4 φ̇ Ωr, 0).
#[test]
fn matches_the_paper_plant_but_for_the_gyroscopic_sign() {
    let paper = Quadrotor::<f64>::paper();
    let plant = RigidBody::new(Airframe::<f64>::paper()).unwrap();
    let c = paper.coefficients();
    let speeds = Vector4::new(230.0, 214.0, 241.0, 226.0);
    for (eta, w) in [
        (Vector3::new(0.05, -0.03, 0.4), Vector3::new(0.2, -0.15, 0.3)),
        (Vector3::new(-0.6, 0.5, -2.0), Vector3::new(-1.5, 2.0, 0.7)),
    ] {
        let (input, omega_r) = paper.rotor_output(&speeds.component_mul(&speeds));
        assert!((omega_r - (214.0 + 226.0 - 230.0 - 241.0)).abs() < 1e-12);
        let small_rate = State {
            attitude: eta,
            rates: w,
            position: Vector3::new(1.0, 2.0, 3.0),
            velocity: Vector3::new(0.5, -0.2, 0.1),
        };
        let expected = paper.derivative(&small_rate, &input, omega_r);
        let x = RigidBodyState {
            position: small_rate.position,
            velocity: small_rate.velocity,
            attitude: quaternion_of_euler(&eta),
            body_rates: w,
            rotor_speeds: speeds,
        };
        assert_eq!(plant.residual_speed(&x), omega_r);
        let got = plant.derivative(&x, &speeds, &Environment::default());
        assert_eq!(got.position, small_rate.velocity);
        assert!(
            (got.velocity - expected.velocity).norm() < 1e-14 * 10.0,
            "{:?} vs {:?}",
            got.velocity,
            expected.velocity
        );
        let gyroscopic_2 = Vector3::new(-c.a2 * w.y * omega_r, c.a4 * w.x * omega_r, 0.0);
        let difference = got.body_rates - expected.rates;
        assert!(gyroscopic_2.norm() > 1e-3);
        assert!((difference + 2.0 * gyroscopic_2).norm() < 1e-12, "{difference:?} vs {:?}", -2.0 * gyroscopic_2);
    }
}

/// The Euler-angle rates read out are those of the attitude's motion: a
/// central difference of η(q) along q̇ = ½ q ⊗ (0, ω) gives W(η)·ω.
#[test]
fn euler_rates_read_out_follow_the_quaternion() {
    let plant = RigidBody::new(Airframe::<f64>::quadx_1kg()).unwrap();
    for (eta, w) in [
        (Vector3::new(0.3, -0.5, 1.0), Vector3::new(0.7, -0.4, 1.1)),
        (Vector3::new(-1.2, 0.9, -2.8), Vector3::new(-0.3, 1.5, 0.2)),
    ] {
        let x = RigidBodyState { attitude: quaternion_of_euler(&eta), body_rates: w, ..RigidBodyState::default() };
        let q_dot = plant.derivative(&x, &Vector4::zeros(), &Environment::default()).attitude;
        let h = 1e-6;
        let at = |s: f64| RigidBodyState { attitude: x.attitude + q_dot * s, ..x }.euler_angles();
        let numeric = (at(h) - at(-h)) / (2.0 * h);
        let state = x.to_state().unwrap();
        assert!((state.attitude - eta).norm() < 1e-12);
        assert!((state.rates - numeric).norm() < 1e-7, "{:?} vs {numeric:?}", state.rates);
    }
}

/// From rest, a step command Ω_c: Ω(t) = Ω_c (1 − e^(−t/τ)). RK4 on the
/// lag alone errs by Ω_c (t/τ) e^(−t/τ) (dt/τ)⁴/120 ≤ Ω_c e⁻¹ (dt/τ)⁴/120
/// (1.7e-7 rad/s for the Crazyflie's 72 ms at 1 ms, Ω_c 1 500 rad/s).
/// A command above Ωmax is clipped first; τ_m = 0 takes the command at once.
fn motor_lag_follows_the_exponential<T: Float>() {
    let cf = Airframe::<T>::crazyflie();
    let plant = RigidBody::new(cf).unwrap();
    let tau = cf.motor_time_constant.to();
    let dt = 1e-3;
    for (command, target) in [(1500.0, 1500.0), (1e4, 2500.0)] {
        let mut x = RigidBodyState::<T>::default();
        let mut worst = 0.0f64;
        for k in 1..=500 {
            x = plant.step(&x, &Vector4::repeat(T::f(command)), &Environment::default(), T::f(dt));
            let t = f64::from(k) * dt;
            let expected = target * (1.0 - (-t / tau).exp());
            for s in x.rotor_speeds.iter() {
                worst = worst.max((s.to() - expected).abs());
            }
        }
        let bound = 1.2 * target * (-1.0f64).exp() * (dt / tau).powi(4) / 120.0 + 20.0 * T::EPS * target;
        assert!(worst <= bound, "command {command}: {worst:e} > {bound:e}");
    }
    let paper = RigidBody::new(Airframe::<T>::paper()).unwrap();
    let command = v4::<T>([100.0, 200.0, 300.0, 1e4]);
    let x = paper.step(&RigidBodyState::default(), &command, &Environment::default(), T::f(dt));
    assert_eq!(x.rotor_speeds, Vector4::new(command.x, command.y, command.z, paper.airframe().max_rotor_speed));
}
for_both_floats!(motor_lag_follows_the_exponential);

/// Rotor drag by hand: level, not rotating, body airspeed v_b: each rotor
/// feels H_i = −Ω_i K v_b, so m v̇ = Σ k_f Ω_i² e3 − (ΣΩ_i) K v_b − m g e3.
/// Yawed 90° in a wind the airspeed is Rᵀ(v − wind); flying with the wind
/// there is no drag at all. The frame's parasitic drag, D = −|v_b| C_D v_b.
#[test]
fn rotor_and_frame_drag_by_hand() {
    let cf = Airframe::<f64>::crazyflie();
    let plant = RigidBody::new(cf).unwrap();
    let speeds = Vector4::new(1800.0, 1900.0, 2000.0, 2100.0);
    let (sum, sum_sq) = (speeds.sum(), speeds.norm_squared());
    let (m, g, kd, kz) = (cf.mass, cf.gravity, cf.rotor_drag, cf.induced_drag);
    let expected = |air: Vector3<f64>| {
        Vector3::new(
            -kd * sum * air.x / m,
            -kd * sum * air.y / m,
            (cf.thrust_coefficient * sum_sq - kz * sum * air.z) / m - g,
        )
    };
    let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-12 * b.norm();
    // Level, calm air: v_b = v.
    let v = Vector3::new(1.5, -0.8, 0.3);
    let x = RigidBodyState { velocity: v, rotor_speeds: speeds, ..RigidBodyState::default() };
    let d = plant.derivative(&x, &speeds, &Environment::default());
    assert!(close(d.velocity, expected(v)), "{:?} vs {:?}", d.velocity, expected(v));
    assert!(d.rotor_speeds.norm() == 0.0);
    // Yawed by 90°, in a wind: the airspeed v − wind = (1, 0, 0) is −y in the body.
    let wind = Vector3::new(0.5, 0.2, -0.1);
    let yawed = RigidBodyState {
        velocity: wind + Vector3::new(1.0, 0.0, 0.0),
        attitude: quaternion_of_euler(&Vector3::new(0.0, 0.0, core::f64::consts::FRAC_PI_2)),
        ..x
    };
    let environment = Environment::new(wind, &Wrench::default());
    let d = plant.derivative(&yawed, &speeds, &environment);
    let h_body = -sum * Vector3::new(0.0, -kd, 0.0); // −ΣΩ_i K v_b, v_b = (0, −1, 0)
    let along_x = Vector3::new(-h_body.y, h_body.x, h_body.z) / m; // R_z(90°) maps body y to inertial −x
    assert!(close(d.velocity, along_x + Vector3::new(0.0, 0.0, cf.thrust_coefficient * sum_sq / m - g)));
    assert!(close(d.velocity, expected(Vector3::new(1.0, 0.0, 0.0))));
    // With the wind: no airspeed, no drag.
    let drifting = RigidBodyState { velocity: wind, ..yawed };
    let d = plant.derivative(&drifting, &speeds, &environment);
    assert!(close(d.velocity, expected(Vector3::zeros())));
    // The frame's drag (quadx_1kg: C_D = 0.01, no rotor drag).
    let quad = Airframe::<f64>::quadx_1kg();
    let plant = RigidBody::new(quad).unwrap();
    let hover = plant.hover_state(Vector3::zeros());
    let v = Vector3::new(3.0, -4.0, 0.0);
    let d = plant.derivative(&RigidBodyState { velocity: v, ..hover }, &hover.rotor_speeds, &Environment::default());
    assert!(close(d.velocity, -0.01 * 5.0 * v / quad.mass + Vector3::new(0.0, 0.0, d.velocity.z)));
    assert!(d.velocity.z.abs() < 1e-14);
}

/// Lift, flapping and the drag's moment by hand, equal rotor speeds Ω on
/// the Crazyflie's X frame (arm a, every |r_i| = a, Σ r_i = 0):
/// - level at body airspeed (u, 0, 0): each rotor's thrust gains k_h u²,
///   and flapping, −k_flap Ω (v_i × e3) = k_flap Ω u e2 each, pitches the
///   body: ω̇_y = 4 k_flap Ω u / Iy;
/// - yawing at r in still air: each hub moves at ω × r_i, its H-force
///   −Ω k_d (ω × r_i) is tangential, and the yaw moment is −4 k_d Ω r a².
#[test]
fn lift_flapping_and_yaw_damping_by_hand() {
    let cf = Airframe::<f64> { translational_lift: 1e-9, flapping: 2e-9, ..Airframe::crazyflie() };
    let plant = RigidBody::new(cf).unwrap();
    let omega = 1900.0;
    let speeds = Vector4::repeat(omega);
    let (m, j, kf, kd) = (cf.mass, cf.inertia, cf.thrust_coefficient, cf.rotor_drag);
    let u = 2.0;
    let x = RigidBodyState { velocity: Vector3::new(u, 0.0, 0.0), rotor_speeds: speeds, ..RigidBodyState::default() };
    let d = plant.derivative(&x, &speeds, &Environment::default());
    let vertical = (4.0 * kf * omega * omega + 4.0 * cf.translational_lift * u * u) / m - cf.gravity;
    let expected = Vector3::new(-4.0 * omega * kd * u / m, 0.0, vertical);
    assert!((d.velocity - expected).norm() < 1e-12 * expected.norm(), "{:?} vs {expected:?}", d.velocity);
    let pitch = 4.0 * cf.flapping * omega * u / j.y;
    assert!((d.body_rates - Vector3::new(0.0, pitch, 0.0)).norm() < 1e-12 * pitch, "{:?} vs {pitch}", d.body_rates);
    let r = 1.5;
    let a = cf.rotors[0].position.norm();
    let x = RigidBodyState { body_rates: Vector3::new(0.0, 0.0, r), rotor_speeds: speeds, ..RigidBodyState::default() };
    let d = plant.derivative(&x, &speeds, &Environment::default());
    let yaw = -4.0 * kd * omega * r * a * a / j.z;
    assert!((d.body_rates - Vector3::new(0.0, 0.0, yaw)).norm() < 1e-12 * yaw.abs(), "{:?} vs {yaw}", d.body_rates);
    let lift = 4.0 * cf.translational_lift * r * r * a * a;
    let vertical = (4.0 * kf * omega * omega + lift) / m - cf.gravity;
    assert!((d.velocity - Vector3::new(0.0, 0.0, vertical)).norm() < 1e-12 * vertical.abs());
}

/// The external wrench: a force in the inertial frame adds f/m, a torque
/// about the body axes adds J⁻¹τ, whatever the attitude (here rolled and
/// yawed, at hover thrust, at rest, in calm air).
#[test]
fn external_wrench_by_hand() {
    let quad = Airframe::<f64>::crazyflie();
    let plant = RigidBody::new(quad).unwrap();
    let eta = Vector3::new(0.4, 0.0, 1.2);
    let x = RigidBodyState { attitude: quaternion_of_euler(&eta), ..plant.hover_state(Vector3::zeros()) };
    let calm = plant.derivative(&x, &x.rotor_speeds, &Environment::default());
    let wrench = Wrench { force: Vector3::new(0.03, -0.02, 0.05), torque: Vector3::new(2e-6, -1e-6, 5e-7) };
    let pushed = plant.derivative(&x, &x.rotor_speeds, &Environment::from(wrench));
    let dv = pushed.velocity - calm.velocity;
    assert!((dv - wrench.force / quad.mass).norm() < 1e-14, "{dv:?}");
    let dw = pushed.body_rates - calm.body_rates;
    assert!((dw - wrench.torque.component_div(&quad.inertia)).norm() < 1e-13, "{dw:?}");
    // At rest the calm vehicle, tilted, accelerates along its thrust axis only.
    let axis = rotation(&x.attitude).column(2).into_owned();
    let thrust = calm.velocity + Vector3::new(0.0, 0.0, quad.gravity);
    assert!((thrust - axis * quad.gravity).norm() < 1e-14);
}

/// Every term on: rotor and frame drag, lift, flapping, Jr, motor lag,
/// wind and a wrench, and a command that varies each tick (held over it).
fn busy_airframe() -> Airframe<f64> {
    Airframe {
        rotor_inertia: 2e-5,
        rotor_drag: 3.6e-5,
        induced_drag: 2e-5,
        translational_lift: 1e-6,
        flapping: 1e-6,
        ..Airframe::quadx_1kg()
    }
}

fn busy_command(t: f64) -> Vector4<f64> {
    let phases = [0.0, 1.3, 2.1, 4.0];
    Vector4::from(phases.map(|p| 700.0 + 60.0 * (2.0 * core::f64::consts::PI * 1.1 * t + p).sin()))
}

fn busy_environment() -> Environment<f64> {
    Environment {
        wind: Vector3::new(1.0, -0.5, 0.2),
        force: Vector3::new(0.1, 0.0, -0.05),
        torque: Vector3::new(0.0, 1e-3, -2e-4),
    }
}

fn busy_start() -> RigidBodyState<f64> {
    RigidBodyState {
        velocity: Vector3::new(0.5, 0.3, -0.2),
        attitude: quaternion_of_euler(&Vector3::new(0.1, -0.2, 0.5)),
        body_rates: Vector3::new(0.3, -0.2, 0.4),
        rotor_speeds: Vector4::repeat(700.0),
        ..RigidBodyState::default()
    }
}

/// The plant's steps over 2 s, `steps` per 1 ms tick, the command sampled
/// at each tick and held over it.
fn busy_flight(plant: &RigidBody<f64>, steps: u32) -> RigidBodyState<f64> {
    let dt = 1e-3 / f64::from(steps);
    let mut x = busy_start();
    for k in 0..2_000 {
        let u = busy_command(f64::from(k) * 1e-3);
        for _ in 0..steps {
            x = plant.step(&x, &u, &busy_environment(), dt);
        }
    }
    x
}

/// The same flight by the test's own RK4 on the plant's derivative, `sub`
/// steps per 1 ms tick, the quaternion never renormalised.
fn reference_flight(plant: &RigidBody<f64>, sub: u32) -> RigidBodyState<f64> {
    let h = 1e-3 / f64::from(sub);
    let mut x = busy_start();
    for k in 0..2_000 {
        let (u, e) = (busy_command(f64::from(k) * 1e-3), busy_environment());
        let f = |x: RigidBodyState<f64>| plant.derivative(&x, &u, &e);
        for _ in 0..sub {
            let k1 = f(x);
            let k2 = f(x + k1 * (0.5 * h));
            let k3 = f(x + k2 * (0.5 * h));
            let k4 = f(x + k3 * h);
            x = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
    }
    x
}

/// Differences scaled per field: m, m/s, 1, rad/s, and Ω relative to 700 rad/s.
fn distance(a: &RigidBodyState<f64>, b: &RigidBodyState<f64>) -> [f64; 5] {
    [
        (a.position - b.position).norm(),
        (a.velocity - b.velocity).norm(),
        (a.attitude.coords - b.attitude.coords).norm(),
        (a.body_rates - b.body_rates).norm(),
        (a.rotor_speeds - b.rotor_speeds).norm() / 700.0,
    ]
}

/// RK4 at 1 ms against the plant's own derivative integrated by the test's
/// RK4 at 0.2 ms. The fastest rate here is 1/τ_m = 20 s⁻¹; RK4's global
/// error is about t λ⁵ dt⁴/120 ≈ 2·20⁵·1e-12/120 ≈ 5e-11 per unit of the
/// state's scale, and the reference's is 5⁴ = 625 times smaller: agreement
/// within 1e-9 on every field (20 times the estimate), and the error of
/// the 0.5 ms step about 16 times smaller (4th order).
#[test]
fn rk4_agrees_with_a_fine_integration() {
    let plant = RigidBody::new(busy_airframe()).unwrap();
    let reference = reference_flight(&plant, 5);
    let coarse = busy_flight(&plant, 1);
    let e1 = distance(&coarse, &reference);
    assert!(e1.iter().all(|&e| e < 1e-9), "{e1:?}");
    // Halving dt (the command still held per 1 ms: two steps per tick).
    let x = busy_flight(&plant, 2);
    let e2 = distance(&x, &reference);
    let (n1, n2) = (e1.iter().sum::<f64>(), e2.iter().sum::<f64>());
    assert!((10.0..24.0).contains(&(n1 / n2)), "order: {n1:e} / {n2:e} = {}", n1 / n2);
    // The flight went somewhere: it is not a hover test.
    assert!((reference.position - busy_start().position).norm() > 0.1);
    assert!((reference.body_rates - busy_start().body_rates).norm() > 0.1);
}

/// |q| = 1 within 1e-12 over 10⁵ steps of a fast tumble (≈ 30 rad/s), where
/// RK4 alone shrinks |q| by (|ω| dt/2)⁶/144 ≈ 1e-13 a step.
#[test]
fn quaternion_stays_unit() {
    let plant = RigidBody::new(free_body::<f64>()).unwrap();
    let mut x = RigidBodyState {
        attitude: quaternion_of_euler(&Vector3::new(0.3, 0.2, -0.1)),
        body_rates: Vector3::new(12.0, -25.0, 10.0),
        ..RigidBodyState::default()
    };
    let mut worst = 0.0f64;
    for _ in 0..100_000 {
        x = plant.step(&x, &Vector4::zeros(), &Environment::default(), 1e-3);
        worst = worst.max((x.attitude.norm() - 1.0).abs());
    }
    assert!(worst < 1e-12, "{worst:e}");
}

/// f32 flies the same busy 1 s flight as f64 on the Crazyflie, to f32 accuracy.
#[test]
fn f32_stays_close_to_f64() {
    fn fly<T: Float>() -> RigidBodyState<f64> {
        let cf = Airframe::<T> {
            rotor_inertia: T::f(1e-8),
            translational_lift: T::f(1e-10),
            flapping: T::f(1e-10),
            parasitic_drag: v3(1e-4, 1e-4, 2e-4),
            ..Airframe::crazyflie()
        };
        let plant = RigidBody::new(cf).unwrap();
        let mut x = RigidBodyState {
            velocity: v3(0.5, -0.3, 0.1),
            attitude: quaternion_of_euler(&v3(0.1, -0.2, 0.5)),
            body_rates: v3(0.3, -0.2, 0.4),
            rotor_speeds: Vector4::repeat(plant.hover_speed()),
            ..RigidBodyState::default()
        };
        let environment = Environment { wind: v3(1.0, -0.5, 0.2), ..Environment::default() };
        for k in 0..1_000 {
            let t = f64::from(k) * 1e-3;
            let u = [0.0, 1.3, 2.1, 4.0].map(|p| 1800.0 + 40.0 * (2.0 * core::f64::consts::PI * 1.1 * t + p).sin());
            x = plant.step_checked(&x, &v4(u), &environment, T::f(1e-3)).unwrap();
        }
        to64(&x)
    }
    let (a, b) = (fly::<f32>(), fly::<f64>());
    let d = distance(&a, &b);
    assert!((b.position - Vector3::zeros()).norm() > 0.3 && b.body_rates.norm() > 0.5);
    assert!(d[0] < 5e-5 && d[1] < 2e-4 && d[2] < 5e-5 && d[3] < 3e-4, "{d:?}");
    assert!((a.rotor_speeds - b.rotor_speeds).norm() < 1e-3);
}

#[test]
fn refusals() {
    let plant = RigidBody::new(Airframe::<f64>::crazyflie()).unwrap();
    let x = plant.hover_state(Vector3::zeros());
    let (u, calm) = (x.rotor_speeds, Environment::default());
    let refused = |x: &RigidBodyState<f64>, u: &Vector4<f64>, e: &Environment<f64>, dt: f64| {
        plant.step_checked(x, u, e, dt).unwrap_err()
    };
    let mut bad = x;
    bad.position.y = f64::NAN;
    assert_eq!(refused(&bad, &u, &calm, 1e-3), Error::NonFiniteMeasurement { name: "position" });
    let mut bad = x;
    bad.body_rates.z = f64::INFINITY;
    assert_eq!(refused(&bad, &u, &calm, 1e-3), Error::NonFiniteMeasurement { name: "body_rates" });
    let mut bad = x;
    bad.attitude.k = f64::NAN;
    assert_eq!(refused(&bad, &u, &calm, 1e-3), Error::NonFiniteMeasurement { name: "attitude" });
    let nan_command = Vector4::new(1.0, f64::NAN, 1.0, 1.0);
    assert_eq!(refused(&x, &nan_command, &calm, 1e-3), Error::NonFiniteMeasurement { name: "commanded_speeds" });
    let windy = Environment { wind: Vector3::new(f64::NAN, 0.0, 0.0), ..calm };
    assert_eq!(refused(&x, &u, &windy, 1e-3), Error::NonFiniteMeasurement { name: "wind" });
    assert!(matches!(refused(&x, &u, &calm, 0.0), Error::InvalidParameter { name: "dt", .. }));
    let hammer = Environment { torque: Vector3::new(1e300, 0.0, 0.0), ..calm };
    assert_eq!(refused(&x, &u, &hammer, 1e-3), Error::NonFiniteState);
    // The infallible step idles a rotor given NaN instead of flying NaN.
    let next = plant.step(&x, &nan_command, &calm, 1e-3);
    assert!(next.is_finite());
    // The 12-state at θ = 90° has no Euler-angle rates: refused, both ways.
    let vertical = Vector3::new(0.0, core::f64::consts::FRAC_PI_2, 0.0);
    let pitched = RigidBodyState { attitude: quaternion_of_euler(&vertical), ..x };
    assert!(matches!(pitched.to_state(), Err(Error::ThrustAxisDegenerate { .. })));
    let s = State { attitude: vertical, ..State::zeros() };
    assert!(matches!(RigidBodyState::from_state(&s, u), Err(Error::ThrustAxisDegenerate { .. })));
    assert_eq!(bad.to_state().unwrap_err(), Error::NonFiniteState);
    let s = State { rates: Vector3::new(0.0, f64::NAN, 0.0), ..State::zeros() };
    assert_eq!(RigidBodyState::from_state(&s, u).unwrap_err(), Error::NonFiniteMeasurement { name: "x4" });
}
