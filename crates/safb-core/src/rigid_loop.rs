//! The closed loop on a real airframe (MODEL.md §9): the tick of §4.1 with
//! the rigid-body plant of §9.1 and the mixer of §9.2 in place of the
//! paper's plant and rotor map.

use nalgebra::{Vector3, Vector4};

use crate::airframe::Airframe;
use crate::control::Controller;
use crate::disturbance::{Disturbance, DisturbanceProcess};
use crate::error::{finite, positive, Error};
use crate::mixer::Mixer;
use crate::noise::{MeasurementNoise, NoiseLevels};
use crate::real::{clamped, lit};
use crate::rigid_body::{Environment, RigidBody, RigidBodyState};
use crate::sim::{BodyAttitude, Tick};
use crate::state::{Input, State};
use crate::Real;

/// A change of the true vehicle in flight (MODEL.md §8 S7, S8): from
/// `start` over `duration` seconds (0: a step) each factor moves linearly
/// from 1 to its final value and then stays there. The controller is not
/// told: it keeps its nominal values.
///
/// ```
/// use safb_core::ParameterSchedule;
/// let pickup = ParameterSchedule::<f64> { start: 10.0, mass: 1.3, inertia: 1.15, ..ParameterSchedule::none() };
/// assert_eq!(pickup.fraction(9.999), 0.0);
/// assert_eq!(pickup.fraction(10.0), 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct ParameterSchedule<T> {
    /// When the change starts \[s\].
    pub start: T,
    /// How long it takes \[s\]; 0 for a step at `start`.
    pub duration: T,
    /// The final mass over the nominal mass.
    pub mass: T,
    /// The final inertia (Ix, Iy, Iz alike) over the nominal.
    pub inertia: T,
    /// The final thrust coefficient k_f over the nominal.
    pub thrust_coefficient: T,
    /// The final reaction-torque coefficient k_m over the nominal.
    pub moment_coefficient: T,
}

impl<T: Real> ParameterSchedule<T> {
    /// No change: every factor 1.
    #[must_use]
    pub fn none() -> Self {
        let one = T::one();
        Self {
            start: T::zero(),
            duration: T::zero(),
            mass: one,
            inertia: one,
            thrust_coefficient: one,
            moment_coefficient: one,
        }
    }

    /// Every factor finite and > 0 (a mass or inertia ≤ 0 is no vehicle,
    /// k_f ≤ 0 no thrust), `start` finite, `duration` finite and ≥ 0.
    pub fn validate(&self) -> Result<(), Error> {
        finite("schedule.start", self.start)?;
        crate::error::non_negative("schedule.duration", self.duration)?;
        positive("schedule.mass", self.mass)?;
        positive("schedule.inertia", self.inertia)?;
        positive("schedule.thrust_coefficient", self.thrust_coefficient)?;
        positive("schedule.moment_coefficient", self.moment_coefficient)?;
        Ok(())
    }

    /// How far the change has gone at t, in [0, 1].
    pub fn fraction(&self, t: T) -> T {
        let (zero, one) = (T::zero(), T::one());
        if t < self.start {
            zero
        } else if self.duration > zero {
            clamped((t - self.start) / self.duration, zero, one)
        } else {
            one
        }
    }

    /// Whether every factor is 1.
    pub fn is_off(&self) -> bool {
        let one = T::one();
        self.mass == one && self.inertia == one && self.thrust_coefficient == one && self.moment_coefficient == one
    }

    /// The airframe at t: `base` with each factor applied by [`fraction`](Self::fraction).
    pub fn apply(&self, base: &Airframe<T>, t: T) -> Airframe<T> {
        let f = self.fraction(t);
        let one = T::one();
        let scale = |factor: T| one + (factor - one) * f;
        Airframe {
            mass: base.mass * scale(self.mass),
            inertia: base.inertia * scale(self.inertia),
            thrust_coefficient: base.thrust_coefficient * scale(self.thrust_coefficient),
            moment_coefficient: base.moment_coefficient * scale(self.moment_coefficient),
            ..*base
        }
    }
}

impl<T: Real> ParameterSchedule<T> {
    /// The paper plant's parameters at t: `base` with m, Ix, Iy, Iz, b and d
    /// scaled as [`apply`](Self::apply) scales the airframe's (Ωmax kept).
    pub fn apply_params(&self, base: &crate::Params<T>, t: T) -> crate::Params<T> {
        let f = self.fraction(t);
        let one = T::one();
        let scale = |factor: T| one + (factor - one) * f;
        let inertia = scale(self.inertia);
        crate::Params {
            mass: base.mass * scale(self.mass),
            inertia_x: base.inertia_x * inertia,
            inertia_y: base.inertia_y * inertia,
            inertia_z: base.inertia_z * inertia,
            thrust_factor: base.thrust_factor * scale(self.thrust_coefficient),
            drag_factor: base.drag_factor * scale(self.moment_coefficient),
            ..*base
        }
    }
}

impl<T: Real> Default for ParameterSchedule<T> {
    fn default() -> Self {
        Self::none()
    }
}

/// A controller flying a rigid-body airframe, tick by tick (MODEL.md §4.1
/// with §9's plant):
///
/// 1. the measurement: x_k in the paper's 12-state (Z-Y-X Euler angles,
///    Euler-angle rates η̇ = W(η)ω), and Ωr = Σ s_i Ω_i of the rotors now;
/// 2. U_k from the law; the wrench w = (U1, L·U2, L·U3, U4) with L the
///    nominal airframe's roll lever (the paper's U2 = τx/L);
/// 3. the mixer of the *nominal* airframe (what the flight controller
///    believes) solves, desaturates and clips, and the per-axis saturation
///    comes from the wrench its speeds deliver; Ū_k is that wrench, or,
///    behind a motor lag, the wrench of the rotors' mean speed over the
///    tick (their first-order response from the speeds measured now);
/// 4. the estimates adapt on Ū_k;
/// 5. the plant (the *true* airframe, scheduled) integrates over dt with
///    the commanded speeds held (through the motors' lag, if any).
///
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Airframe, AttitudeKinematics, Hold, RigidBodyLoop, Tracking, TrackingGains};
/// let airframe = Airframe::<f64>::crazyflie();
/// let gains = TrackingGains::for_airframe(&airframe)?;
/// let target = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0)?;
/// let law = Tracking::new(airframe.params(), gains, target, 2e-3)?.with_kinematics(AttitudeKinematics::BodyRates);
/// let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law, Vector3::new(0.0, 0.0, 1.0))?;
/// sim.run(1_000, |_| ())?; // 2 s
/// assert!((sim.state().position - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-3);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyLoop<T: Real, C> {
    plant: RigidBody<T>,
    /// The true airframe before its schedule.
    true_airframe: Airframe<T>,
    mixer: Mixer<T>,
    /// L \[m\], the roll lever of the nominal airframe.
    arm: T,
    controller: C,
    state: RigidBodyState<T>,
    k: usize,
    noise: Option<MeasurementNoise<T>>,
    disturbance: Option<DisturbanceProcess<T>>,
    wind: Vector3<T>,
    schedule: Option<ParameterSchedule<T>>,
    /// The nominal airframe's parameters as a paper-model vehicle (for the metrics).
    rotor_map: crate::Quadrotor<T>,
    /// λ = (τ/dt)(1 − e^(−dt/τ)) of the nominal motor lag τ (None: no lag):
    /// a first-order rotor's mean speed over a tick is Ω_cmd + λ(Ω_k − Ω_cmd).
    lag_weight: Option<T>,
}

impl<T: Real, C: Controller<T>> RigidBodyLoop<T, C> {
    /// A controller that believes `nominal` flying the `plant` airframe
    /// from `initial`. Both airframes are validated ([`Airframe::validate`]);
    /// the mixer is the nominal one's.
    pub fn new(
        nominal: &Airframe<T>,
        plant: Airframe<T>,
        controller: C,
        initial: RigidBodyState<T>,
    ) -> Result<Self, Error> {
        let mixer = Mixer::new(nominal)?;
        plant.validate()?;
        let arm = positive("roll_lever", nominal.roll_lever())?;
        let rotor_map = crate::Quadrotor::new(nominal.params())?;
        let tau = nominal.motor_time_constant;
        let dt = controller.dt();
        let lag_weight = (tau > T::zero() && dt > T::zero()).then(|| tau / dt * (T::one() - (-dt / tau).exp()));
        initial.check_finite()?;
        Ok(Self {
            plant: RigidBody::new(plant)?,
            true_airframe: plant,
            mixer,
            arm,
            controller,
            state: initial,
            k: 0,
            noise: None,
            disturbance: None,
            wind: Vector3::zeros(),
            schedule: None,
            rotor_map,
            lag_weight,
        })
    }

    /// [`new`](Self::new) from the plant's hover at `position` (level, at
    /// rest, the rotors at the true vehicle's hover speed).
    pub fn hovering(
        nominal: &Airframe<T>,
        plant: Airframe<T>,
        controller: C,
        position: Vector3<T>,
    ) -> Result<Self, Error> {
        let initial = RigidBody::new(plant)?.hover_state(position);
        Self::new(nominal, plant, controller, initial)
    }

    /// With white measurement noise on the 12-state the law sees (the
    /// recorded state is the true one). Levels all zero: no noise.
    pub fn with_noise(mut self, levels: NoiseLevels<T>) -> Result<Self, Error> {
        self.noise = if levels.is_off() { None } else { Some(MeasurementNoise::new(levels)?) };
        Ok(self)
    }

    /// With an external force (inertial) and torque (body), held over each
    /// tick. A disturbance that is all off: none (its fields still checked).
    pub fn with_disturbance(mut self, disturbance: Disturbance<T>) -> Result<Self, Error> {
        disturbance.validate()?;
        self.disturbance =
            if disturbance.is_off() { None } else { Some(DisturbanceProcess::new(disturbance, self.controller.dt())?) };
        Ok(self)
    }

    /// With a steady wind \[m/s, inertial\]: the drag acts on the airspeed v − wind.
    pub fn with_wind(mut self, wind: Vector3<T>) -> Result<Self, Error> {
        for value in [wind.x, wind.y, wind.z] {
            finite("wind", value)?;
        }
        self.wind = wind;
        Ok(self)
    }

    /// With the true vehicle changing in flight.
    pub fn with_schedule(mut self, schedule: ParameterSchedule<T>) -> Result<Self, Error> {
        schedule.validate()?;
        // The end state must be a vehicle too (a valid airframe); every state
        // between scales k_f, k_m, m and J by factors between the two ends'.
        let end = schedule.apply(&self.true_airframe, schedule.start + schedule.duration);
        end.validate()?;
        RigidBody::new(end)?;
        self.schedule = if schedule.is_off() { None } else { Some(schedule) };
        Ok(self)
    }

    /// The plant as it is now.
    pub fn plant(&self) -> &RigidBody<T> {
        &self.plant
    }

    /// The nominal airframe's mixer.
    pub fn mixer(&self) -> &Mixer<T> {
        &self.mixer
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, mutable (to change set-points between ticks).
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// The plant state: position, velocity, quaternion, body rates, rotor speeds.
    pub fn state(&self) -> &RigidBodyState<T> {
        &self.state
    }

    /// t_k = k·dt \[s\].
    pub fn time(&self) -> T {
        lit::<T>(self.k as f64) * self.controller.dt()
    }

    /// One tick (see the type's doc); returns its row, the state in the
    /// paper's 12-state order and, in [`Tick::body`], as the rigid body
    /// carries it (quaternion, body rates). On error the plant has not moved.
    pub fn tick(&mut self) -> Result<Tick<T, C::Estimates>, Error> {
        let t = self.time();
        let dt = self.controller.dt();
        if let Some(schedule) = &self.schedule {
            if t >= schedule.start && schedule.fraction(t - dt) < T::one() {
                self.plant = RigidBody::new(schedule.apply(&self.true_airframe, t))?;
            }
        }
        let (measured, kinematics) = self.state.to_state_with_kinematics()?;
        let omega_r = self.plant.residual_speed(&self.state);
        let cos_tilt = kinematics.trig.cos_tilt();
        let cmd = match self.noise.as_mut() {
            None => self.controller.command_with_kinematics(t, &measured, omega_r, &kinematics)?,
            Some(noise) => self.controller.command(t, &noise.measure(&measured), omega_r)?,
        };
        let ((delivered, speeds), saturation) = self.deliver(&C::input(&cmd));
        let setpoint = self.controller.attitude_setpoint(&cmd);
        let row = self.row(t, measured, omega_r, delivered, saturation, cos_tilt, setpoint);
        self.controller.adapt(&cmd, &delivered, &saturation)?;
        let environment = match self.disturbance.as_mut() {
            Some(d) => Environment::new(self.wind, &d.next(t)),
            None => Environment { wind: self.wind, ..Environment::default() },
        };
        let next = self.plant.step(&self.state, &speeds, &environment, dt);
        if !next.is_finite() {
            return Err(Error::NonFiniteState);
        }
        self.state = next;
        self.k += 1;
        Ok(row)
    }

    /// Runs `steps` ticks and hands each row to `record`, then the final
    /// row ([`peek`](Self::peek) at x_N): `steps + 1` rows in all, no
    /// allocation. Stops at the first error.
    pub fn run(&mut self, steps: usize, mut record: impl FnMut(&Tick<T, C::Estimates>)) -> Result<(), Error>
    where
        C: Clone,
    {
        for _ in 0..steps {
            record(&self.tick()?);
        }
        record(&self.peek()?);
        Ok(())
    }

    /// The row the next tick would record, without applying anything (on
    /// a copy of the controller, whose filters a command advances).
    pub fn peek(&self) -> Result<Tick<T, C::Estimates>, Error>
    where
        C: Clone,
    {
        let t = self.time();
        let (measured, kinematics) = self.state.to_state_with_kinematics()?;
        let omega_r = self.plant.residual_speed(&self.state);
        let mut controller = self.controller.clone();
        let cmd = controller.command_with_kinematics(t, &measured, omega_r, &kinematics)?;
        let ((delivered, _), saturation) = self.deliver(&C::input(&cmd));
        let setpoint = controller.attitude_setpoint(&cmd);
        Ok(self.row(t, measured, omega_r, delivered, saturation, kinematics.trig.cos_tilt(), setpoint))
    }

    /// The row of tick k: x_k in the 12-state, Ωr_k, what the rotors
    /// deliver, the current estimates (before this tick's adaptation) and
    /// the command's attitude set-point.
    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        time: T,
        state: State<T>,
        omega_r: T,
        input: Input<T>,
        saturation: crate::Saturation,
        cos_tilt: T,
        attitude_setpoint: Option<Vector3<T>>,
    ) -> Tick<T, C::Estimates> {
        Tick {
            k: self.k,
            time,
            state,
            omega_r,
            input,
            estimates: self.controller.estimates(),
            saturated: saturation.any(),
            saturation,
            cos_tilt,
            reference: self.controller.reference_position(time),
            body: Some(BodyAttitude { attitude: self.state.attitude, body_rates: self.state.body_rates }),
            attitude_setpoint,
        }
    }

    /// Step (3): the law's U as a wrench through the nominal mixer; Ū (and
    /// the commanded rotor speeds) and the per-axis saturation.
    fn deliver(&self, u: &Input<T>) -> ((Input<T>, Vector4<T>), crate::Saturation) {
        let arm = self.arm;
        let mix = self.mixer.mix(&u.wrench(arm));
        let speeds = mix.speeds_squared.map(|s| s.max(T::zero()).sqrt());
        // Behind a motor lag the rotors deliver, over the interval, the mean
        // of their first-order response from the speeds they turn at now.
        let w = match self.lag_weight {
            None => mix.wrench,
            Some(weight) => {
                let mean = speeds + (self.state.rotor_speeds - speeds) * weight;
                self.mixer.wrench_of(&mean.component_mul(&mean))
            }
        };
        let delivered = Input::of_wrench(&w, arm);
        ((delivered, speeds), mix.saturation)
    }

    /// [`run`](Self::run), collected: `steps + 1` rows.
    #[cfg(feature = "std")]
    pub fn simulate(&mut self, steps: usize) -> Result<std::vec::Vec<Tick<T, C::Estimates>>, Error>
    where
        C: Clone,
    {
        let mut rows = std::vec::Vec::with_capacity(steps.saturating_add(1));
        self.run(steps, |row| rows.push(*row))?;
        Ok(rows)
    }
}

impl<T: Real, C: Controller<T> + Clone> crate::sim::Simulation<T> for RigidBodyLoop<T, C> {
    type Controller = C;

    fn tick(&mut self) -> Result<Tick<T, C::Estimates>, Error> {
        RigidBodyLoop::tick(self)
    }

    fn peek(&self) -> Result<Tick<T, C::Estimates>, Error> {
        RigidBodyLoop::peek(self)
    }

    fn controller(&self) -> &C {
        RigidBodyLoop::controller(self)
    }

    fn rotor_map(&self) -> crate::Quadrotor<T> {
        self.rotor_map
    }
}
