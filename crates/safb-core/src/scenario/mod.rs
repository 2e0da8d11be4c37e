//! A scenario (everything a closed-loop run needs) and the paper's nine.

#[cfg(feature = "files")]
mod file;
mod run;
mod spec;

#[cfg(feature = "files")]
pub use file::{FileError, MAX_SCENARIO_BYTES};
pub use run::MetricsSpec;
#[cfg(feature = "std")]
pub use run::RunOutcome;
pub use spec::{ControllerSpec, Law, PlantSpec, ReferenceSpec};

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
    /// The true vehicle where it differs from `params` (default: the same).
    pub plant: PlantSpec<T>,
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
        let plant = Quadrotor::new(self.plant.params(&self.params)?)?;
        self.environment(ClosedLoop::new(plant, self.tracking_law()?, self.initial_state)?)
    }

    /// The tracking law of the scenario: `[controller.tracking]` gains,
    /// `[reference]`, and `initial_estimates` (if given) as φ̂1…φ̂10, the
    /// d̂ at 0.
    #[cfg(feature = "std")]
    fn tracking_law(&self) -> Result<crate::Tracking<T, crate::AnyReference<T>>, Error> {
        let reference = self.reference.build(&self.initial_state.position)?;
        let mut c = crate::Tracking::new(self.params, self.controller.tracking, reference, self.dt)?;
        if let Some(e) = self.initial_estimates {
            let [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10] = e.values;
            let z = T::zero();
            c.set_estimates(&[p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, z, z, z])?;
        }
        Ok(c)
    }

    /// The scenario's disturbance, noise and motor lag on a closed loop.
    fn environment<C: crate::Controller<T>>(&self, sim: ClosedLoop<T, C>) -> Result<ClosedLoop<T, C>, Error> {
        sim.with_disturbance(self.disturbance)?.with_noise(self.noise)?.with_motor_lag(self.plant.motor_time_constant)
    }

    /// The closed loop of the law [`controller`](Self::controller) names,
    /// on the plant, reference, disturbance and noise of the scenario
    /// (`std`). With the tracking law, `initial_estimates` (if given) sets
    /// φ̂1…φ̂10 (d̂ start at 0).
    #[cfg(feature = "std")]
    pub fn simulation(&self) -> Result<ClosedLoop<T, crate::AnyController<T>>, Error> {
        use crate::AnyController;
        self.steps()?;
        let plant = Quadrotor::new(self.plant.params(&self.params)?)?;
        let controller: AnyController<T> = match self.controller.law {
            Law::Paper => {
                let nominal = Quadrotor::new(self.params)?;
                let estimates = self.initial_estimates.unwrap_or_else(|| Estimates::true_values(&nominal));
                AdaptiveBackstepping::paper(estimates, &self.gains, self.setpoint, self.dt)?.into()
            }
            Law::Tracking => self.tracking_law()?.into(),
            Law::Pid => {
                let reference = self.reference.build(&self.initial_state.position)?;
                crate::Pid::new(self.params, self.controller.pid, reference, self.dt)?.into()
            }
        };
        self.environment(ClosedLoop::new(plant, controller, self.initial_state)?)
    }
}
