//! The discrete closed loop of MODEL.md §4.1 and its run driver.

use nalgebra::{Quaternion, Vector3, Vector4};

use crate::control::{AdaptiveBackstepping, Controller, Saturation};
use crate::disturbance::{Disturbance, DisturbanceProcess};
use crate::error::Error;
use crate::model::{AttitudeTrig, Quadrotor};
use crate::motor::MotorLag;
use crate::noise::{MeasurementNoise, NoiseLevels};
use crate::real::lit;
use crate::state::{Finite, Input, State};
use crate::{Estimates, Real};

/// What one tick k saw and did: the row of a recorded run.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned, E: serde::Serialize + serde::de::DeserializeOwned"
    )
)]
pub struct Tick<T: Real, E = Estimates<T>> {
    /// k, the tick index.
    pub k: usize,
    /// t_k = k·dt \[s\].
    pub time: T,
    /// x_k, the plant state at the tick.
    pub state: State<T>,
    /// Ωr_k, the residual rotor speed applied over the previous interval [rad/s].
    pub omega_r: T,
    /// Ū_k, the inputs the plant really gets over [t_k, t_k + dt) (after
    /// clipping). On the row of [`ClosedLoop::peek`], what would be applied.
    pub input: Input<T>,
    /// φ̂_k, the estimates U_k was computed with (before this tick's
    /// adaptation), in the order of the controller's
    /// [`estimate_names`](Controller::estimate_names).
    pub estimates: E,
    /// `true` when the rotors clipped the command: any channel of
    /// [`saturation`](Self::saturation).
    pub saturated: bool,
    /// Which channels' actuators saturated over the tick, as the law
    /// adapted with them: on the paper's plant from the rotors the clip
    /// touched ([`Saturation::of_rotors`]), on a rigid body per axis of
    /// the wrench the mixer's speeds deliver ([`Mix::saturation`](crate::Mix::saturation)).
    #[cfg_attr(feature = "serde", serde(default))]
    pub saturation: Saturation,
    /// cos φ_k · cos θ_k of x_k, the vertical share of the thrust axis
    /// (from the tick's own trigonometry, so that a consumer need not
    /// compute it again).
    pub cos_tilt: T,
    /// The unshaped reference position at t_k \[m\], for a controller that
    /// tracks one ([`Controller::reference_position`]).
    pub reference: Option<Vector3<T>>,
    /// x_k as the rigid body carries it, on a rigid-body plant
    /// ([`RigidBodyLoop`](crate::RigidBodyLoop)); `None` on the paper's.
    #[cfg_attr(feature = "serde", serde(default))]
    pub body: Option<BodyAttitude<T>>,
    /// η_d = (φ_d, θ_d, ψ_d) \[rad\], the attitude U_k's attitude channels
    /// tracked, for a controller that has one ([`Controller::attitude_setpoint`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub attitude_setpoint: Option<Vector3<T>>,
}

/// The attitude of a tick as the rigid body carries it (MODEL.md §9.1),
/// beside the 12-state's Euler angles and their rates.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct BodyAttitude<T: Real> {
    /// q = (w, x, y, z), the unit quaternion of R = Rz(ψ)·Ry(θ)·Rx(φ), body → inertial.
    pub attitude: Quaternion<T>,
    /// ω = (p, q, r), the body rates [rad/s], body axes: η̇ = W(η)·ω.
    pub body_rates: Vector3<T>,
}

/// A quadrotor, its controller and the plant state, stepped tick by tick
/// in the order of MODEL.md §4.1.
///
/// # Example
/// ```
/// use safb_core::Scenario;
/// let mut sim = Scenario::<f64>::paper(2).unwrap().closed_loop()?; // φ(0) = 0.1 rad
/// let mut last = 0.0;
/// sim.run(10_000, |tick| last = tick.state.attitude.x)?;           // 10 s at 1 kHz
/// assert!(last.abs() < 1e-3 * 0.1);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop<T: Real, C = AdaptiveBackstepping<T>> {
    plant: Quadrotor<T>,
    controller: C,
    state: State<T>,
    omega_r: T,
    k: usize,
    environment: Environment<T>,
}

/// What acts on the loop besides the rigid body: measurement noise, an
/// external wrench and motor lag (MODEL.md §8). All off by default, so the
/// paper's figures are untouched.
#[derive(Debug, Clone, PartialEq)]
struct Environment<T: Real> {
    noise: Option<MeasurementNoise<T>>,
    disturbance: Option<DisturbanceProcess<T>>,
    motors: Option<MotorLag<T>>,
    /// A change of the true vehicle in flight, and the parameters it starts from.
    schedule: Option<(crate::ParameterSchedule<T>, crate::Params<T>)>,
}

impl<T: Real, C: Controller<T>> ClosedLoop<T, C> {
    /// A closed loop from the initial state x_0 (finite), with Ωr = 0
    /// before the first tick. The plant is stepped at the controller's dt.
    pub fn new(plant: Quadrotor<T>, controller: C, initial: State<T>) -> Result<Self, Error> {
        initial.check_finite()?;
        let environment = Environment { noise: None, disturbance: None, motors: None, schedule: None };
        Ok(Self { plant, controller, state: initial, omega_r: T::zero(), k: 0, environment })
    }

    /// With white measurement noise: the controller sees x_k plus seeded
    /// Gaussian noise of `levels` (the recorded state is the true one).
    /// Levels all zero: no noise.
    pub fn with_noise(mut self, levels: NoiseLevels<T>) -> Result<Self, Error> {
        self.environment.noise = if levels.is_off() { None } else { Some(MeasurementNoise::new(levels)?) };
        Ok(self)
    }

    /// With an external force and torque ([`Disturbance`]), held over each
    /// tick. A disturbance that is all off: none (its fields still checked).
    pub fn with_disturbance(mut self, disturbance: Disturbance<T>) -> Result<Self, Error> {
        disturbance.validate()?;
        self.environment.disturbance =
            if disturbance.is_off() { None } else { Some(DisturbanceProcess::new(disturbance, self.controller.dt())?) };
        Ok(self)
    }

    /// With first-order motor lag of time constant τ \[s\] (0: none), the
    /// rotors starting at the plant's hover speed.
    pub fn with_motor_lag(mut self, time_constant: T) -> Result<Self, Error> {
        crate::error::non_negative("motor_time_constant", time_constant)?;
        self.environment.motors = if time_constant > T::zero() {
            let hover = self.plant.params().hover_rotor_speed();
            Some(MotorLag::new(time_constant, self.controller.dt(), nalgebra::Vector4::repeat(hover))?)
        } else {
            None
        };
        Ok(self)
    }

    /// With the true vehicle changing in flight (MODEL.md §8 S7, S8): m,
    /// the inertias, b and d of the plant scaled by `schedule`, Ωmax kept.
    /// A schedule with every factor 1: none.
    pub fn with_schedule(mut self, schedule: crate::ParameterSchedule<T>) -> Result<Self, Error> {
        schedule.validate()?;
        let base = *self.plant.params();
        Quadrotor::new(schedule.apply_params(&base, schedule.start + schedule.duration))?;
        self.environment.schedule = if schedule.is_off() { None } else { Some((schedule, base)) };
        Ok(self)
    }

    /// The scheduled plant at t, out of line: only a scheduled loop calls it.
    #[cold]
    #[inline(never)]
    fn reschedule(&mut self, t: T) -> Result<(), Error> {
        if let Some((schedule, base)) = &self.environment.schedule {
            let dt = self.controller.dt();
            if t >= schedule.start && schedule.fraction(t - dt) < T::one() {
                self.plant = Quadrotor::new(schedule.apply_params(base, t))?;
            }
        }
        Ok(())
    }

    /// The plant.
    pub fn plant(&self) -> &Quadrotor<T> {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, mutable (to change set-points between ticks).
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// The current plant state x_k.
    pub fn state(&self) -> &State<T> {
        &self.state
    }

    /// Ωr applied over the last interval [rad/s].
    pub fn omega_r(&self) -> T {
        self.omega_r
    }

    /// The index k of the next tick.
    pub fn tick_index(&self) -> usize {
        self.k
    }

    /// t_k = k·dt \[s\].
    pub fn time(&self) -> T {
        lit::<T>(self.k as f64) * self.controller.dt()
    }

    /// One tick: (1) read x_k, Ωr_k; (2) U_k from the current estimates;
    /// (3) rotor map, clip, Ū_k and the new Ωr; (4) φ̂_{k+1} from Ū_k;
    /// (5) RK4 over dt with Ū_k and the new Ωr held. Returns the tick's row.
    /// On error the plant has not moved (a state that would leave the floats
    /// is refused as [`Error::NonFiniteState`]).
    #[inline]
    pub fn tick(&mut self) -> Result<Tick<T, C::Estimates>, Error> {
        self.tick_with(|u| u)
    }

    /// [`tick`](Self::tick) with the law's command U_k replaced by
    /// `shape(U_k)` before step (3): what a residual policy adds to the law
    /// goes through the same rotor map and clip, and the law adapts on what
    /// the rotors really deliver. `tick()` is `tick_with(|u| u)`.
    ///
    /// Out of line, so that the tick is one function in every context:
    /// inlined into a caller's loop, its code layout (and with it its
    /// speed) would depend on that loop.
    #[inline(never)]
    pub fn tick_with(&mut self, shape: impl FnOnce(Input<T>) -> Input<T>) -> Result<Tick<T, C::Estimates>, Error> {
        self.tick_inlined(shape)
    }

    /// [`run`](Self::run)'s tick: the row goes straight to `record`, so a
    /// sink that ignores it (`run(n, |_| ())`) never has it built. Out of
    /// line, as [`tick_with`](Self::tick_with) is.
    #[inline(never)]
    fn tick_recorded(&mut self, record: &mut impl FnMut(&Tick<T, C::Estimates>)) -> Result<(), Error> {
        let row = self.tick_inlined(|u| u)?;
        record(&row);
        Ok(())
    }

    /// The body of [`tick_with`](Self::tick_with), for its callers to inline.
    #[inline(always)]
    fn tick_inlined(&mut self, shape: impl FnOnce(Input<T>) -> Input<T>) -> Result<Tick<T, C::Estimates>, Error> {
        let t = self.time();
        if self.environment.schedule.is_some() {
            self.reschedule(t)?;
        }
        // sin/cos of x_k serve the first RK4 stage.
        let trig = AttitudeTrig::of(&self.state.attitude);
        let cos_tilt = trig.cos_tilt();
        let cmd = match self.environment.noise.as_mut() {
            None => self.controller.command_finite(t, Finite::of_closed_loop(&self.state, self.omega_r), cos_tilt)?,
            Some(noise) => self.controller.command(t, &noise.measure(&self.state), self.omega_r)?,
        };
        let commanded = self.plant.rotor_speeds_squared(&shape(C::input(&cmd)));
        let (_, input, omega_r, saturation) = self.deliver(&commanded);
        let setpoint = self.controller.attitude_setpoint(&cmd);
        let row = self.row(t, input, saturation, cos_tilt, setpoint); // before the adaptation: φ̂_k
        self.controller.adapt(&cmd, &input, &saturation)?;
        self.advance(t, &trig, &input, omega_r)?;
        Ok(row)
    }

    /// One tick with the controller bypassed: `input` (U1…U4) goes through
    /// steps (3) and (5) of [`tick`](Self::tick) — rotor map, clip, motor
    /// lag, the disturbance and RK4 — and the law neither commands nor
    /// adapts (its estimates and filters stay as they are). Returns what
    /// the rotors delivered. On error the plant has not moved.
    #[inline]
    pub fn tick_open(&mut self, input: &Input<T>) -> Result<crate::Actuation<T>, Error> {
        let t = self.time();
        let trig = AttitudeTrig::of(&self.state.attitude);
        let commanded = self.plant.rotor_speeds_squared(input);
        let (speeds_squared, delivered, omega_r, saturation) = self.deliver(&commanded);
        self.advance(t, &trig, &delivered, omega_r)?;
        Ok(crate::Actuation { speeds_squared, input: delivered, omega_r, saturated: saturation.any() })
    }

    /// Step (3): clip the commanded squared speeds, pass them through the
    /// motors, and give the delivered squared speeds, Ū, the new Ωr and
    /// the saturation flags.
    #[inline(always)]
    fn deliver(&mut self, commanded: &Vector4<T>) -> (Vector4<T>, Input<T>, T, Saturation) {
        let (clipped, saturation) = self.clip(commanded);
        let delivered = match self.environment.motors.as_mut() {
            None => clipped,
            Some(motors) => motors.apply(&clipped),
        };
        let (input, omega_r) = self.plant.rotor_output(&delivered);
        (delivered, input, omega_r, saturation)
    }

    /// The rotor clip of commanded squared speeds and which channels it touched.
    #[inline(always)]
    fn clip(&self, commanded: &Vector4<T>) -> (Vector4<T>, Saturation) {
        let (clipped, saturated) = self.plant.clip_speeds_squared(commanded);
        let saturation = if saturated { Saturation::of_rotors(commanded, &clipped) } else { Saturation::NONE };
        (clipped, saturation)
    }

    /// Step (5): RK4 over dt with Ū and Ωr held (and the disturbance of
    /// t), refusing a non-finite result; then k advances.
    #[inline(always)]
    fn advance(&mut self, t: T, trig: &AttitudeTrig<T>, input: &Input<T>, omega_r: T) -> Result<(), Error> {
        let dt = self.controller.dt();
        let next = match self.environment.disturbance {
            None => self.plant.step_with_trig(&self.state, trig, input, omega_r, dt),
            Some(_) => return self.advance_disturbed(t, trig, input, omega_r),
        };
        self.accept(next, omega_r)
    }

    /// [`advance`](Self::advance) under a disturbance, out of line with the
    /// wrench's RK4 inlined in it, so that the plain tick inlines one RK4
    /// only; it writes the state in place, since returning it across the
    /// call would copy it through memory.
    #[inline(never)]
    fn advance_disturbed(&mut self, t: T, trig: &AttitudeTrig<T>, input: &Input<T>, omega_r: T) -> Result<(), Error> {
        let dt = self.controller.dt();
        let Some(disturbance) = self.environment.disturbance.as_mut() else {
            return self.accept(self.plant.step_with_trig(&self.state, trig, input, omega_r, dt), omega_r);
        };
        let w = disturbance.next(t);
        let next = self.plant.step_wrench_with(&self.state, trig, input, omega_r, &w.force, &w.torque, dt);
        self.accept(next, omega_r)
    }

    /// x_{k+1} = `next` unless it left the floats; then k advances.
    #[inline(always)]
    fn accept(&mut self, next: State<T>, omega_r: T) -> Result<(), Error> {
        if !next.is_finite() {
            return Err(Error::NonFiniteState);
        }
        self.state = next;
        self.omega_r = omega_r;
        self.k += 1;
        Ok(())
    }

    /// The row of tick k: x_k, Ωr_k, the current estimates, what the rotors
    /// deliver and the command's attitude set-point.
    #[inline(always)]
    fn row(
        &self,
        time: T,
        input: Input<T>,
        saturation: Saturation,
        cos_tilt: T,
        attitude_setpoint: Option<Vector3<T>>,
    ) -> Tick<T, C::Estimates> {
        Tick {
            k: self.k,
            time,
            state: self.state,
            omega_r: self.omega_r,
            input,
            estimates: self.controller.estimates(),
            saturated: saturation.any(),
            saturation,
            cos_tilt,
            reference: self.controller.reference_position(time),
            body: None,
            attitude_setpoint,
        }
    }

    /// Runs `steps` ticks and hands each row to `record`, then the final
    /// row ([`peek`](Self::peek) at x_N): `steps + 1` rows in all, no
    /// allocation. Stops at the first error.
    pub fn run(&mut self, steps: usize, mut record: impl FnMut(&Tick<T, C::Estimates>)) -> Result<(), Error>
    where
        C: Clone,
    {
        for _ in 0..steps {
            self.tick_recorded(&mut record)?;
        }
        record(&self.peek()?);
        Ok(())
    }

    /// The row the next tick would record, without applying anything:
    /// x_k, the estimates and the (clipped) inputs the law computes from
    /// them (on a copy of the controller, whose filters a command advances).
    pub fn peek(&self) -> Result<Tick<T, C::Estimates>, Error>
    where
        C: Clone,
    {
        let t = self.time();
        let mut controller = self.controller.clone();
        let cmd = controller.command(t, &self.state, self.omega_r)?;
        let (clipped, saturation) = self.clip(&self.plant.rotor_speeds_squared(&C::input(&cmd)));
        let (input, _) = self.plant.rotor_output(&clipped);
        let cos_tilt = AttitudeTrig::cos_tilt_of(&self.state.attitude);
        Ok(self.row(t, input, saturation, cos_tilt, controller.attitude_setpoint(&cmd)))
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

/// What a scenario runs, tick by tick: the closed loop on the paper's
/// plant ([`ClosedLoop`]) or on a rigid body ([`RigidBodyLoop`](crate::RigidBodyLoop)).
pub trait Simulation<T: Real> {
    /// The law that flies.
    type Controller: Controller<T>;

    /// One tick, its row.
    fn tick(&mut self) -> Result<Tick<T, <Self::Controller as Controller<T>>::Estimates>, Error>;

    /// The row the next tick would record, without applying anything.
    fn peek(&self) -> Result<Tick<T, <Self::Controller as Controller<T>>::Estimates>, Error>;

    /// The controller.
    fn controller(&self) -> &Self::Controller;

    /// The paper-model vehicle whose rotor map and Ωmax the metrics read
    /// a row's rotor speeds through (on a rigid body, its nominal
    /// airframe's [`Params`](crate::Params) on a plus frame: the rotor
    /// fraction is then that of the equivalent plus frame).
    fn rotor_map(&self) -> Quadrotor<T>;
}

impl<T: Real, C: Controller<T> + Clone> Simulation<T> for ClosedLoop<T, C> {
    type Controller = C;

    fn tick(&mut self) -> Result<Tick<T, C::Estimates>, Error> {
        ClosedLoop::tick(self)
    }

    fn peek(&self) -> Result<Tick<T, C::Estimates>, Error> {
        ClosedLoop::peek(self)
    }

    fn controller(&self) -> &C {
        ClosedLoop::controller(self)
    }

    fn rotor_map(&self) -> Quadrotor<T> {
        *self.plant()
    }
}
