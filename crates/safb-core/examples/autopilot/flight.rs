//! The flight code of `examples/autopilot.rs`: no `std`, no heap, no panic.
//! The same file is built for `thumbv7em-none-eabihf` by
//! `crates/safb-nostd-check` (CI: `.ci/run`), so what the host example runs
//! is what a Cortex-M4F would.
//!
//! One tick of the autopilot's control task at 500 Hz:
//!
//! 1. read the sensors: position and velocity (inertial, z up), the
//!    attitude quaternion and the gyro's body rates → the 12-state
//!    (`state_of_body_measurement`); Ωr = 0, the vehicle has no rotor-speed
//!    sensing;
//! 2. ask the planner for this tick's set-point and hand it to the law's
//!    [`TrajectorySetpoint`];
//! 3. the tracking law's command → the wrench (T, τx, τy, τz) →
//!    safb-core's desaturating [`Mixer`] of the nominal airframe (the
//!    Crazyflie's X frame) → rotor speeds, the motor commands;
//! 4. adapt the estimates on the wrench those speeds deliver and the
//!    mixer's per-axis saturation.
//!
//! The planner flies a hover, then a waypoint (a step: the law tracks the
//! raw point, its response bounded by the tilt cone), then a path fed as
//! velocity and acceleration (a circle whose position the planner
//! integrates from the velocity it commands).

use safb_core::nalgebra::{Quaternion, Vector3, Vector4};
use safb_core::{
    state_of_body_measurement, Airframe, AttitudeKinematics, Controller, Error, Input, Mixer, Real, ReferencePoint,
    Tracking, TrackingGains, TrajectorySetpoint,
};

/// The control period [s] (500 Hz).
pub const DT: f32 = 2e-3;

/// What the sensors read this tick.
#[derive(Debug, Clone, Copy)]
pub struct Sensors {
    /// Position [m], inertial, z up.
    pub position: Vector3<f32>,
    /// Velocity [m/s], inertial.
    pub velocity: Vector3<f32>,
    /// Attitude, unit quaternion (w, x, y, z), body → inertial.
    pub attitude: Quaternion<f32>,
    /// The gyro's body rates ω [rad/s].
    pub body_rates: Vector3<f32>,
}

/// What a tick logs.
#[derive(Debug, Clone, Copy)]
pub struct LogLine {
    /// t [s].
    pub time: f32,
    /// The set-point's position [m].
    pub setpoint: Vector3<f32>,
    /// The measured position [m].
    pub position: Vector3<f32>,
    /// The mass estimate 1/φ̂10 [kg].
    pub mass_estimate: f32,
    /// d̂φ, d̂θ, d̂ψ.
    pub disturbance_estimates: [f32; 3],
    /// Whether the mixer saturated any axis.
    pub saturated: bool,
}

/// The planner: a hover at (0, 0, 1) for 2 s, a waypoint at (1, 0.5, 1.5)
/// until 6 s, then a circle of radius 0.5 m at 0.5 rad/s fed by velocity.
#[derive(Debug, Clone, Copy)]
pub struct Planner {
    /// Where the velocity-fed path is now [m] (integrated by the planner).
    path_position: Vector3<f32>,
}

impl Planner {
    /// A planner at the start.
    #[must_use]
    pub fn new() -> Self {
        Self { path_position: Vector3::new(1.0, 0.5, 1.5) }
    }

    /// The set-point at t [s]; advances the path by `dt` [s].
    pub fn setpoint(&mut self, t: f32, dt: f32) -> ReferencePoint<f32> {
        if t < 2.0 {
            return ReferencePoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
        }
        if t < 6.0 {
            return ReferencePoint::hold(Vector3::new(1.0, 0.5, 1.5), 0.0);
        }
        // A circle through the waypoint, fed as velocity and acceleration
        // (ω = 0.5 rad/s, r = 0.5 m), its position integrated here.
        let (omega, radius) = (0.5f32, 0.5f32);
        let (s, c) = (omega * (t - 6.0)).sin_and_cos(); // safb's own kernel: no std, no libm needed
        let velocity = Vector3::new(-radius * omega * s, radius * omega * c, 0.0);
        let acceleration = Vector3::new(-radius * omega * omega * c, -radius * omega * omega * s, 0.0);
        let point = ReferencePoint { velocity, acceleration, ..ReferencePoint::hold(self.path_position, 0.0) };
        self.path_position += velocity * dt;
        point
    }
}

impl Default for Planner {
    fn default() -> Self {
        Self::new()
    }
}

/// The flight controller: the tracking law on body rates, the nominal
/// airframe's mixer, the planner.
#[derive(Debug, Clone)]
pub struct Autopilot {
    law: Tracking<f32, TrajectorySetpoint<f32>>,
    mixer: Mixer<f32>,
    roll_lever: f32,
    planner: Planner,
    k: u32,
}

impl Autopilot {
    /// For the `nominal` airframe (what the flight controller believes),
    /// with the gains of its rule ([`TrackingGains::for_airframe`]).
    pub fn new(nominal: &Airframe<f32>) -> Result<Self, Error> {
        let gains = TrackingGains::for_airframe(nominal)?;
        let mut planner = Planner::new();
        let setpoint = TrajectorySetpoint::new(planner.setpoint(0.0, 0.0))?;
        let law = Tracking::new(nominal.params(), gains, setpoint, DT)?.with_kinematics(AttitudeKinematics::BodyRates);
        Ok(Self { law, mixer: Mixer::new(nominal)?, roll_lever: nominal.roll_lever(), planner, k: 0 })
    }

    /// One tick: the sensors in, the rotor speeds [rad/s] out, and the
    /// line to log. On error nothing is committed (the law refuses
    /// atomically) and the caller keeps its last motor command.
    pub fn tick(&mut self, sensors: &Sensors) -> Result<(Vector4<f32>, LogLine), Error> {
        #[allow(clippy::cast_precision_loss)] // k < 2²⁴ in any flight of this example
        let t = self.k as f32 * DT;
        let x =
            state_of_body_measurement(&sensors.position, &sensors.velocity, &sensors.attitude, &sensors.body_rates)?;
        let point = self.planner.setpoint(t, DT);
        self.law.reference_mut().set(point)?;
        let omega_r = 0.0; // no rotor-speed sensing: the gyroscopic terms drop
        let cmd = self.law.command(t, &x, omega_r)?;
        let mix = self.mixer.mix(&cmd.wrench());
        let delivered = Input::of_wrench(&mix.wrench, self.roll_lever);
        self.law.adapt(&cmd, &delivered, &mix.saturation)?;
        self.k += 1;
        let speeds = mix.speeds_squared.map(|s| s.max(0.0).fsqrt());
        let e = self.law.estimates();
        let [.., phi10, d_phi, d_theta, d_psi] = e;
        let line = LogLine {
            time: t,
            setpoint: point.position,
            position: sensors.position,
            mass_estimate: if phi10 > 0.0 { 1.0 / phi10 } else { 0.0 },
            disturbance_estimates: [d_phi, d_theta, d_psi],
            saturated: mix.saturation.any(),
        };
        Ok((speeds, line))
    }
}

/// Flies `ticks` ticks of the autopilot on safb-core's rigid-body plant
/// (the `plant` airframe, from hover at (0, 0, 1)), handing each tick's
/// log line to `log`; returns the final distance to the set-point [m].
pub fn fly(
    nominal: &Airframe<f32>,
    plant: Airframe<f32>,
    ticks: u32,
    mut log: impl FnMut(&LogLine),
) -> Result<f32, Error> {
    let body = safb_core::RigidBody::new(plant)?;
    let mut state = body.hover_state(Vector3::new(0.0, 0.0, 1.0));
    let mut autopilot = Autopilot::new(nominal)?;
    let calm = safb_core::Environment::default();
    let mut last = LogLine {
        time: 0.0,
        setpoint: state.position,
        position: state.position,
        mass_estimate: 0.0,
        disturbance_estimates: [0.0; 3],
        saturated: false,
    };
    for _ in 0..ticks {
        let sensors = Sensors {
            position: state.position,
            velocity: state.velocity,
            attitude: state.attitude,
            body_rates: state.body_rates,
        };
        let (speeds, line) = autopilot.tick(&sensors)?;
        log(&line);
        last = line;
        state = body.step(&state, &speeds, &calm, DT);
        if !state.is_finite() {
            return Err(Error::NonFiniteState);
        }
    }
    Ok((state.position - last.setpoint).norm())
}
