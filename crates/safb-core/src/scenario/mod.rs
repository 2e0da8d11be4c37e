//! A scenario (everything a closed-loop run needs) and the paper's nine.

mod airframe_spec;
#[cfg(feature = "files")]
mod file;
mod run;
mod spec;

pub use airframe_spec::{AirframePreset, AirframeSpec, PlantModel, RotorSpec};
#[cfg(feature = "files")]
pub use file::{FileError, MAX_SCENARIO_BYTES};
pub use run::MetricsSpec;
#[cfg(feature = "std")]
pub use run::RunOutcome;
pub use spec::{ControllerSpec, GainRule, Law, PlantSpec, ReferenceSpec};

use crate::disturbance::Disturbance;
use crate::noise::NoiseLevels;

use crate::control::{AdaptiveBackstepping, Estimates, Gains, Setpoint};
use crate::error::{positive, Error};
use crate::model::Quadrotor;
use crate::params::Params;
use crate::real::{lit, to_f64};
use crate::sim::ClosedLoop;
use crate::state::State;
use crate::Channel;
use crate::Real;

/// A closed-loop run, described: the nominal parameters, the paper law's
/// gains, initial state, set-points, initial estimates, duration and
/// period; which controller flies ([`ControllerSpec`]) on which reference
/// ([`ReferenceSpec`]); the true vehicle where it differs ([`PlantSpec`]),
/// an external [`Disturbance`] and measurement [`NoiseLevels`] (all off by
/// default). With the `serde` feature every field is optional in a file
/// (the defaults below) and unknown keys are refused.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Scenario<T: Real> {
    /// The nominal vehicle, what the controller believes, and the plant
    /// unless [`plant`](Self::plant) says otherwise (default:
    /// [`Params::paper`]; its `max_rotor_speed` is the rotor limit).
    pub params: Params<T>,
    /// The controller's gains (default: [`Gains::default`]).
    pub gains: Gains<T>,
    /// x_0 (default: level, at rest, at the origin).
    pub initial_state: State<T>,
    /// φ_d, θ_d, ψ_d, z_d (default: zero).
    pub setpoint: Setpoint<T>,
    /// φ̂_0; `None` (the default) for the true values of `params`.
    pub initial_estimates: Option<Estimates<T>>,
    /// T, the run's duration \[s\] (default 10).
    pub duration: T,
    /// dt, the control and integration period \[s\] (default 1e-3).
    pub dt: T,
    /// The law and its gains (default: the paper's law).
    pub controller: ControllerSpec<T>,
    /// What the tracking law follows (default: hold the initial position).
    pub reference: ReferenceSpec<T>,
    /// The true vehicle where it differs from `params` (default: the same),
    /// and which plant model flies (default: the paper's).
    pub plant: PlantSpec<T>,
    /// The nominal airframe of a `rigid_body` plant (default: the paper's
    /// vehicle of `params` on its plus frame).
    pub airframe: AirframeSpec<T>,
    /// External force and torque (default: none).
    pub disturbance: Disturbance<T>,
    /// Measurement noise (default: none).
    pub noise: NoiseLevels<T>,
    /// How runs are scored (default: [`MetricsSpec::default`]).
    pub metrics: MetricsSpec<T>,
}

impl<T: Real> Default for Scenario<T> {
    fn default() -> Self {
        Self {
            params: Params::paper(),
            gains: Gains::default(),
            initial_state: State::zeros(),
            setpoint: Setpoint::default(),
            initial_estimates: None,
            duration: lit(10.0),
            dt: lit(1e-3),
            controller: ControllerSpec::default(),
            reference: ReferenceSpec::default(),
            plant: PlantSpec::default(),
            airframe: AirframeSpec::default(),
            disturbance: Disturbance::default(),
            noise: NoiseLevels::default(),
            metrics: MetricsSpec::default(),
        }
    }
}

/// One of the paper's figures 2–10: which angle starts off zero, by how
/// much, and what the paper claims of the residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperFigure {
    /// The figure number, 2…10.
    pub figure: u8,
    /// The excited channel (roll, pitch or yaw).
    pub channel: Channel,
    /// The initial angle \[rad\].
    pub initial_angle: f64,
    /// The paper's claimed residual error [% of the initial angle].
    pub claimed_residual_percent: f64,
}

impl PaperFigure {
    /// Figures 2–10 in order (MODEL.md §5).
    pub const ALL: [PaperFigure; 9] = [
        PaperFigure { figure: 2, channel: Channel::Roll, initial_angle: 0.1, claimed_residual_percent: 0.4 },
        PaperFigure { figure: 3, channel: Channel::Roll, initial_angle: 0.2, claimed_residual_percent: 0.4 },
        PaperFigure { figure: 4, channel: Channel::Roll, initial_angle: 0.3, claimed_residual_percent: 0.4 },
        PaperFigure { figure: 5, channel: Channel::Pitch, initial_angle: 0.1, claimed_residual_percent: 0.1 },
        PaperFigure { figure: 6, channel: Channel::Pitch, initial_angle: 0.2, claimed_residual_percent: 0.1 },
        PaperFigure { figure: 7, channel: Channel::Pitch, initial_angle: 0.3, claimed_residual_percent: 0.1 },
        PaperFigure { figure: 8, channel: Channel::Yaw, initial_angle: 0.1, claimed_residual_percent: 0.1 },
        PaperFigure { figure: 9, channel: Channel::Yaw, initial_angle: 0.2, claimed_residual_percent: 0.1 },
        PaperFigure { figure: 10, channel: Channel::Yaw, initial_angle: 0.3, claimed_residual_percent: 0.1 },
    ];

    /// The figure's entry, for 2…10.
    #[must_use]
    pub fn get(figure: u8) -> Option<PaperFigure> {
        Self::ALL.iter().copied().find(|f| f.figure == figure)
    }

    /// The excited angle of a state (φ, θ or ψ).
    pub fn angle<T: Real>(&self, x: &State<T>) -> T {
        self.channel.value(x)
    }

    /// |angle| as a percentage of the initial angle.
    pub fn residual_percent<T: Real>(&self, x: &State<T>) -> f64 {
        100.0 * to_f64(self.angle(x)).abs() / self.initial_angle
    }

    /// The figure as a scenario: MODEL.md §5 (the paper's Table 1, all
    /// estimates true, γ = 0.01, 10 s at dt = 1 ms, set-points zero).
    #[must_use]
    pub fn scenario<T: Real>(&self) -> Scenario<T> {
        let mut initial_state = State::zeros();
        *self.channel.value_mut(&mut initial_state) = lit::<T>(self.initial_angle);
        let gains = match self.channel {
            Channel::Roll => Gains::paper_roll(),
            Channel::Pitch | Channel::Yaw | Channel::Altitude => Gains::paper_pitch_yaw(),
        };
        Scenario { gains, initial_state, ..Scenario::default() }
    }
}

impl<T: Real> Scenario<T> {
    /// The scenario of the paper's figure `figure` (2…10), else `None`.
    ///
    /// ```
    /// let s = safb_core::Scenario::<f64>::paper(6).unwrap();
    /// assert_eq!(s.initial_state.attitude.y, 0.2); // θ(0) = 0.2 rad
    /// assert_eq!(s.steps(), Ok(10_000));
    /// ```
    #[must_use]
    pub fn paper(figure: u8) -> Option<Self> {
        PaperFigure::get(figure).map(|f| f.scenario())
    }

    /// N = round(T/dt), the number of ticks; T and dt finite and > 0, and
    /// 1 ≤ N ≤ 2³².
    pub fn steps(&self) -> Result<usize, Error> {
        let duration = positive("duration", self.duration)?;
        let dt = positive("dt", self.dt)?;
        if dt > duration {
            return Err(Error::InvalidParameter {
                name: "dt",
                value: to_f64(dt),
                requirement: "at most the duration (a run is a whole number of ticks)",
            });
        }
        let n = to_f64((duration / dt).round());
        if !(1.0..=4_294_967_296.0).contains(&n) {
            return Err(Error::InvalidParameter {
                name: "duration",
                value: to_f64(duration),
                requirement: "between dt and 2^32 * dt",
            });
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // n is whole, in [1, 2^32]
        Ok(n as usize)
    }

    /// Validates everything and builds the closed loop at tick 0.
    pub fn closed_loop(&self) -> Result<ClosedLoop<T>, Error> {
        self.steps()?;
        self.paper_plant()?;
        let nominal = Quadrotor::new(self.params)?;
        let plant = Quadrotor::new(self.plant.params(&self.params)?)?;
        let estimates = self.initial_estimates.unwrap_or_else(|| Estimates::true_values(&nominal));
        let controller = AdaptiveBackstepping::paper(estimates, &self.gains, self.setpoint, self.dt)?;
        self.environment(ClosedLoop::new(plant, controller, self.initial_state)?)
    }

    /// The closed loop of [`simulation`](Self::simulation) for the tracking
    /// law whatever [`controller`](Self::controller) names, statically
    /// dispatched: no [`AnyController`](crate::AnyController) match a tick
    /// (`std`).
    #[cfg(feature = "std")]
    pub fn tracking_loop(&self) -> Result<ClosedLoop<T, crate::Tracking<T, crate::AnyReference<T>>>, Error> {
        self.steps()?;
        self.paper_plant()?;
        let plant = Quadrotor::new(self.plant.params(&self.params)?)?;
        self.environment(ClosedLoop::new(plant, self.tracking_law()?, self.initial_state)?)
    }

    /// The tracking law of the scenario: `[controller.tracking]` gains,
    /// `[reference]`, and `initial_estimates` (if given) as φ̂1…φ̂10, the
    /// d̂ at 0.
    #[cfg(feature = "std")]
    fn tracking_law(&self) -> Result<crate::Tracking<T, crate::AnyReference<T>>, Error> {
        let reference = self.reference.build(&self.initial_state.position)?;
        let (tracking, _) = self.gains_resolved()?;
        let mut c =
            crate::Tracking::new(self.law_params()?, tracking, reference, self.dt)?.with_kinematics(self.kinematics());
        if let Some(e) = self.initial_estimates {
            let [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10] = e.values;
            let z = T::zero();
            c.set_estimates(&[p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, z, z, z])?;
        }
        Ok(c)
    }

    /// The scenario's disturbance, noise and motor lag on a closed loop.
    fn environment<C: crate::Controller<T>>(&self, sim: ClosedLoop<T, C>) -> Result<ClosedLoop<T, C>, Error> {
        sim.with_disturbance(self.disturbance)?
            .with_noise(self.noise)?
            .with_motor_lag(self.plant.motor_time_constant)?
            .with_schedule(self.plant.schedule)
    }

    /// The closed loop of the law [`controller`](Self::controller) names,
    /// on the plant, reference, disturbance and noise of the scenario
    /// (`std`). With the tracking law, `initial_estimates` (if given) sets
    /// φ̂1…φ̂10 (d̂ start at 0).
    #[cfg(feature = "std")]
    pub fn simulation(&self) -> Result<ClosedLoop<T, crate::AnyController<T>>, Error> {
        use crate::AnyController;
        self.steps()?;
        self.paper_plant()?;
        let plant = Quadrotor::new(self.plant.params(&self.params)?)?;
        let controller: AnyController<T> = match self.controller.law {
            Law::Paper => {
                let nominal = Quadrotor::new(self.params)?;
                let estimates = self.initial_estimates.unwrap_or_else(|| Estimates::true_values(&nominal));
                AdaptiveBackstepping::paper(estimates, &self.gains, self.setpoint, self.dt)?.into()
            }
            Law::Tracking => self.tracking_law()?.into(),
            Law::Pid => self.pid_law()?.into(),
        };
        self.environment(ClosedLoop::new(plant, controller, self.initial_state)?)
    }

    /// The PID of the scenario: its gains (MODEL.md §7, or §9.4's rule on
    /// a rigid body) and `[reference]`.
    #[cfg(feature = "std")]
    fn pid_law(&self) -> Result<crate::Pid<T, crate::AnyReference<T>>, Error> {
        let reference = self.reference.build(&self.initial_state.position)?;
        let (_, pid) = self.gains_resolved()?;
        Ok(crate::Pid::new(self.law_params()?, pid, reference, self.dt)?.with_kinematics(self.kinematics()))
    }

    /// Builds the closed loop of the scenario's plant and law once, to
    /// validate everything it holds, then what that loop may not read:
    /// the reference (the paper law ignores it), the nominal parameters
    /// (the tracking law and the PID read the airframe's on a rigid body),
    /// the true ones `plant.params` gives, and the scoring (`std`).
    #[cfg(feature = "std")]
    pub fn validate(&self) -> Result<(), Error> {
        match self.plant.model {
            PlantModel::Paper => self.simulation().map(drop),
            PlantModel::RigidBody => self.rigid_body_loop().map(drop),
        }?;
        self.reference.build(&self.initial_state.position)?;
        self.params.validate()?;
        self.plant.params(&self.params)?;
        self.metrics_config().map(drop)
    }

    /// The paper plant's loops refuse a `rigid_body` scenario (it runs
    /// through [`rigid_body_loop`](Self::rigid_body_loop)).
    fn paper_plant(&self) -> Result<(), Error> {
        match self.plant.model {
            PlantModel::Paper => Ok(()),
            PlantModel::RigidBody => Err(Error::InvalidParameter {
                name: "plant.model",
                value: f64::NAN,
                requirement:
                    "\"paper\" for the paper plant's closed loop (a rigid_body scenario runs through rigid_body_loop)",
            }),
        }
    }

    /// The laws' kinematics: small-rate on the paper's plant, body rates on a rigid body.
    #[cfg(feature = "std")]
    fn kinematics(&self) -> crate::AttitudeKinematics {
        match self.plant.model {
            PlantModel::Paper => crate::AttitudeKinematics::SmallRate,
            PlantModel::RigidBody => crate::AttitudeKinematics::BodyRates,
        }
    }

    /// The nominal airframe, what the controller believes: `[airframe]`
    /// (the paper preset is the vehicle of `params` on its plus frame).
    pub fn nominal_airframe(&self) -> Result<crate::Airframe<T>, Error> {
        self.airframe.airframe(&self.params)
    }

    /// The true airframe: `[plant]` laid over the nominal one.
    pub fn true_airframe(&self) -> Result<crate::Airframe<T>, Error> {
        self.plant.airframe(&self.nominal_airframe()?)
    }

    /// The parameters the laws believe: `params` on the paper's plant, the
    /// nominal airframe's ([`Airframe::params`](crate::Airframe::params)) on a rigid body.
    pub fn law_params(&self) -> Result<Params<T>, Error> {
        match self.plant.model {
            PlantModel::Paper => Ok(self.params),
            PlantModel::RigidBody => Ok(self.nominal_airframe()?.params()),
        }
    }

    /// The tracking law's and the PID's gains, by `[controller] gain_rule`.
    pub fn gains_resolved(&self) -> Result<(crate::TrackingGains<T>, crate::PidGains<T>), Error> {
        let needs_airframe =
            self.controller.gain_rule == GainRule::Airframe || self.plant.model == PlantModel::RigidBody;
        if needs_airframe {
            self.controller.resolved(self.plant.model, &self.nominal_airframe()?)
        } else {
            Ok((self.controller.tracking, self.controller.pid))
        }
    }

    /// The closed loop on the rigid body of MODEL.md §9.1, the law that
    /// [`controller`](Self::controller) names on the nominal airframe, the
    /// true airframe (scheduled), the disturbance and noise of the
    /// scenario (`std`). The initial state's Euler-angle rates become body
    /// rates exactly; the rotors start at the true vehicle's hover speed.
    #[cfg(feature = "std")]
    pub fn rigid_body_loop(&self) -> Result<crate::RigidBodyLoop<T, crate::AnyController<T>>, Error> {
        use crate::AnyController;
        self.steps()?;
        let controller: AnyController<T> = match self.controller.law {
            Law::Paper => {
                let nominal = Quadrotor::new(self.law_params()?)?;
                let estimates = self.initial_estimates.unwrap_or_else(|| Estimates::true_values(&nominal));
                AdaptiveBackstepping::paper(estimates, &self.gains, self.setpoint, self.dt)?.into()
            }
            Law::Tracking => self.tracking_law()?.into(),
            Law::Pid => self.pid_law()?.into(),
        };
        self.rigid_loop_of(controller)
    }

    /// [`rigid_body_loop`](Self::rigid_body_loop) for the tracking law,
    /// statically dispatched (`std`).
    #[cfg(feature = "std")]
    pub fn rigid_tracking_loop(
        &self,
    ) -> Result<crate::RigidBodyLoop<T, crate::Tracking<T, crate::AnyReference<T>>>, Error> {
        self.steps()?;
        self.rigid_loop_of(self.tracking_law()?)
    }

    #[cfg(feature = "std")]
    fn rigid_loop_of<C: crate::Controller<T>>(&self, controller: C) -> Result<crate::RigidBodyLoop<T, C>, Error> {
        let nominal = self.nominal_airframe()?;
        let truth = self.true_airframe()?;
        let plant = crate::RigidBody::new(truth)?;
        let hover = nalgebra::Vector4::repeat(plant.hover_speed());
        let initial = crate::RigidBodyState::from_state(&self.initial_state, hover)?;
        crate::RigidBodyLoop::new(&nominal, truth, controller, initial)?
            .with_disturbance(self.disturbance)?
            .with_noise(self.noise)?
            .with_schedule(self.plant.schedule)
    }
}
