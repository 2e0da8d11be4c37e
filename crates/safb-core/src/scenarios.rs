//! A scenario (everything a closed-loop run needs) and the paper's nine.

use crate::control::{AdaptiveBackstepping, Estimates, Gains, Setpoint};
use crate::error::{positive, Channel, Error};
use crate::model::Quadrotor;
use crate::params::Params;
use crate::real::{lit, to_f64};
use crate::sim::ClosedLoop;
use crate::state::State;
use crate::Real;

/// A closed-loop run, described: parameters, gains, initial state,
/// set-points, initial estimates, duration and period. With the `serde`
/// feature every field is optional in a file (the defaults below) and
/// unknown keys are refused.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Scenario<T: Real> {
    /// The plant (default: [`Params::paper`]; its `max_rotor_speed` is the rotor limit).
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
    pub fn get(figure: u8) -> Option<PaperFigure> {
        Self::ALL.iter().copied().find(|f| f.figure == figure)
    }

    /// The excited angle of a state (φ, θ or ψ).
    pub fn angle<T: Real>(&self, x: &State<T>) -> T {
        match self.channel {
            Channel::Roll => x.attitude.x,
            Channel::Pitch => x.attitude.y,
            Channel::Yaw | Channel::Altitude => x.attitude.z,
        }
    }

    /// |angle| as a percentage of the initial angle.
    pub fn residual_percent<T: Real>(&self, x: &State<T>) -> f64 {
        100.0 * to_f64(self.angle(x)).abs() / self.initial_angle
    }

    /// The figure as a scenario: MODEL.md §5 (the paper's Table 1, all
    /// estimates true, γ = 0.01, 10 s at dt = 1 ms, set-points zero).
    pub fn scenario<T: Real>(&self) -> Scenario<T> {
        let mut initial_state = State::zeros();
        let a = lit::<T>(self.initial_angle);
        let gains = match self.channel {
            Channel::Roll => {
                initial_state.attitude.x = a;
                Gains::paper_roll()
            }
            Channel::Pitch => {
                initial_state.attitude.y = a;
                Gains::paper_pitch_yaw()
            }
            Channel::Yaw | Channel::Altitude => {
                initial_state.attitude.z = a;
                Gains::paper_pitch_yaw()
            }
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
    pub fn paper(figure: u8) -> Option<Self> {
        PaperFigure::get(figure).map(|f| f.scenario())
    }

    /// N = round(T/dt), the number of ticks; T and dt finite and > 0, and
    /// 1 ≤ N ≤ 2³².
    pub fn steps(&self) -> Result<usize, Error> {
        let duration = positive("duration", self.duration)?;
        let dt = positive("dt", self.dt)?;
        let n = to_f64((duration / dt).round());
        if !(1.0..=4_294_967_296.0).contains(&n) {
            return Err(Error::InvalidParameter {
                name: "duration",
                value: to_f64(duration),
                requirement: "between dt and 2^32 * dt",
            });
        }
        Ok(n as usize)
    }

    /// Validates everything and builds the closed loop at tick 0.
    pub fn closed_loop(&self) -> Result<ClosedLoop<T>, Error> {
        self.steps()?;
        let plant = Quadrotor::new(self.params)?;
        let estimates = self.initial_estimates.unwrap_or_else(|| Estimates::true_values(&plant));
        let controller = AdaptiveBackstepping::paper(estimates, &self.gains, self.setpoint, self.dt)?;
        ClosedLoop::new(plant, controller, self.initial_state)
    }
}
