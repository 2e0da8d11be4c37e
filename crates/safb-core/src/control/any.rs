//! Any of the crate's controllers, by value (`std`): what scenario files and
//! Python run.

use nalgebra::Vector3;

use super::{
    AdaptiveBackstepping, Command, Controller, Diagnostics, Pid, PidCommand, Saturation, Tracking, TrackingCommand,
};
use crate::error::Error;
use crate::reference::AnyReference;
use crate::state::{Input, State};
use crate::Real;

/// Any controller; implements [`Controller`] by delegation.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyController<T: Real> {
    /// The paper's law.
    Paper(AdaptiveBackstepping<T>),
    /// The tracking law on any reference.
    Tracking(Tracking<T, AnyReference<T>>),
    /// The PX4-style cascade on any reference.
    Pid(Pid<T, AnyReference<T>>),
}

/// The command of an [`AnyController`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnyCommand<T: Real> {
    /// The paper's law's.
    Paper(Command<T>),
    /// The tracking law's.
    Tracking(TrackingCommand<T>),
    /// The PID's.
    Pid(PidCommand<T>),
}

/// Up to 13 estimates, as many as the controller has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnyEstimates<T> {
    values: [T; 13],
    len: usize,
}

impl<T> AsRef<[T]> for AnyEstimates<T> {
    fn as_ref(&self) -> &[T] {
        self.values.get(..self.len).unwrap_or(&[])
    }
}

impl<T: Real> AnyEstimates<T> {
    fn from_slice(values: &[T]) -> Self {
        let mut out = [T::zero(); 13];
        let mut len = 0;
        for (o, &v) in out.iter_mut().zip(values) {
            *o = v;
            len += 1;
        }
        Self { values: out, len }
    }
}

impl<T: Real> From<AdaptiveBackstepping<T>> for AnyController<T> {
    fn from(c: AdaptiveBackstepping<T>) -> Self {
        AnyController::Paper(c)
    }
}

impl<T: Real> From<Tracking<T, AnyReference<T>>> for AnyController<T> {
    fn from(c: Tracking<T, AnyReference<T>>) -> Self {
        AnyController::Tracking(c)
    }
}

impl<T: Real> From<Pid<T, AnyReference<T>>> for AnyController<T> {
    fn from(c: Pid<T, AnyReference<T>>) -> Self {
        AnyController::Pid(c)
    }
}

impl<T: Real> AnyController<T> {
    /// `"paper"`, `"tracking"` or `"pid"`.
    pub fn law(&self) -> &'static str {
        match self {
            AnyController::Paper(_) => "paper",
            AnyController::Tracking(_) => "tracking",
            AnyController::Pid(_) => "pid",
        }
    }
}

impl<T: Real> Controller<T> for AnyController<T> {
    type Command = AnyCommand<T>;
    type Estimates = AnyEstimates<T>;

    fn estimate_names(&self) -> &'static [&'static str] {
        match self {
            AnyController::Paper(c) => c.estimate_names(),
            AnyController::Tracking(c) => c.estimate_names(),
            AnyController::Pid(c) => c.estimate_names(),
        }
    }

    fn dt(&self) -> T {
        match self {
            AnyController::Paper(c) => Controller::dt(c),
            AnyController::Tracking(c) => c.dt(),
            AnyController::Pid(c) => c.dt(),
        }
    }

    fn command(&mut self, t: T, x: &State<T>, omega_r: T) -> Result<AnyCommand<T>, Error> {
        Ok(match self {
            AnyController::Paper(c) => AnyCommand::Paper(Controller::command(c, t, x, omega_r)?),
            AnyController::Tracking(c) => AnyCommand::Tracking(c.command(t, x, omega_r)?),
            AnyController::Pid(c) => AnyCommand::Pid(c.command(t, x, omega_r)?),
        })
    }

    fn command_with_cos_tilt(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        cos_phi_cos_theta: T,
    ) -> Result<AnyCommand<T>, Error> {
        match self {
            AnyController::Paper(c) => {
                Ok(AnyCommand::Paper(c.command_with_cos_tilt(t, x, omega_r, cos_phi_cos_theta)?))
            }
            other => other.command(t, x, omega_r),
        }
    }

    fn command_with_kinematics(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        kinematics: &crate::EulerKinematics<T>,
    ) -> Result<AnyCommand<T>, Error> {
        Ok(match self {
            AnyController::Paper(c) => AnyCommand::Paper(c.command_with_kinematics(t, x, omega_r, kinematics)?),
            AnyController::Tracking(c) => AnyCommand::Tracking(c.command_with_kinematics(t, x, omega_r, kinematics)?),
            AnyController::Pid(c) => AnyCommand::Pid(c.command_with_kinematics(t, x, omega_r, kinematics)?),
        })
    }

    fn command_finite(&mut self, t: T, x: crate::Finite<'_, T>, cos_phi_cos_theta: T) -> Result<AnyCommand<T>, Error> {
        match self {
            AnyController::Paper(c) => Ok(AnyCommand::Paper(c.command_finite(t, x, cos_phi_cos_theta)?)),
            other => other.command(t, x.state(), x.omega_r()),
        }
    }

    fn input(cmd: &AnyCommand<T>) -> Input<T> {
        match cmd {
            AnyCommand::Paper(c) => c.input,
            AnyCommand::Tracking(c) => c.input,
            AnyCommand::Pid(c) => c.input,
        }
    }

    fn attitude_setpoint(&self, cmd: &AnyCommand<T>) -> Option<Vector3<T>> {
        match (self, cmd) {
            (AnyController::Paper(c), AnyCommand::Paper(cmd)) => c.attitude_setpoint(cmd),
            (AnyController::Tracking(c), AnyCommand::Tracking(cmd)) => c.attitude_setpoint(cmd),
            (AnyController::Pid(c), AnyCommand::Pid(cmd)) => c.attitude_setpoint(cmd),
            _ => None,
        }
    }

    fn adapt(&mut self, cmd: &AnyCommand<T>, applied: &Input<T>, saturation: &Saturation) -> Result<(), Error> {
        match (self, cmd) {
            (AnyController::Paper(c), AnyCommand::Paper(cmd)) => Controller::adapt(c, cmd, applied, saturation),
            (AnyController::Tracking(c), AnyCommand::Tracking(cmd)) => c.adapt(cmd, applied, saturation),
            (AnyController::Pid(c), AnyCommand::Pid(cmd)) => c.adapt(cmd, applied, saturation),
            _ => Err(Error::InvalidParameter {
                name: "command",
                value: f64::NAN,
                requirement: "computed by the same controller",
            }),
        }
    }

    fn estimates(&self) -> AnyEstimates<T> {
        match self {
            AnyController::Paper(c) => AnyEstimates::from_slice(&c.estimates().values),
            AnyController::Tracking(c) => AnyEstimates::from_slice(&c.estimates()),
            AnyController::Pid(_) => AnyEstimates::from_slice(&[]),
        }
    }

    fn diagnostics(&self) -> Diagnostics<T> {
        match self {
            AnyController::Paper(c) => c.diagnostics(),
            AnyController::Tracking(c) => c.diagnostics(),
            AnyController::Pid(c) => c.diagnostics(),
        }
    }

    fn on_bound(&self) -> bool {
        match self {
            AnyController::Paper(c) => c.on_bound(),
            AnyController::Tracking(c) => c.on_bound(),
            AnyController::Pid(c) => c.on_bound(),
        }
    }

    fn reference_position(&self, t: T) -> Option<Vector3<T>> {
        match self {
            AnyController::Paper(c) => c.reference_position(t),
            AnyController::Tracking(c) => c.reference_position(t),
            AnyController::Pid(c) => c.reference_position(t),
        }
    }
}
