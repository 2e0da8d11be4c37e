//! The one error type of the crate.

use core::fmt;

use crate::Channel;

/// Everything that can go wrong in safb. Values are reported as `f64`
/// whatever the scalar type, so the error is `Copy` and not generic.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A parameter, gain or setting is outside its domain.
    InvalidParameter {
        /// The parameter's name, as spelled in the API (e.g. `"mass"`, `"gamma[3]"`).
        name: &'static str,
        /// The value that was refused.
        value: f64,
        /// What the value must be (e.g. `"finite and > 0"`).
        requirement: &'static str,
    },
    /// A measured quantity (a state component or Ωr) is NaN or infinite.
    NonFiniteMeasurement {
        /// The quantity, in the paper's notation (e.g. `"x4"`, `"omega_r"`).
        name: &'static str,
    },
    /// A control-effectiveness estimate (φ̂1, φ̂4, φ̂7 or φ̂10) is zero,
    /// non-finite or negative: dividing by it would give Inf, NaN or a
    /// command of the wrong sign.
    InvalidEffectiveness {
        /// The channel whose estimate is unusable.
        channel: Channel,
        /// The estimate.
        value: f64,
    },
    /// The thrust axis is tilted beyond the floor every law shares,
    /// cos φ · cos θ < [`MIN_COS_TILT`] (about 89.4°, or pointing down): the
    /// thrust can hardly act on the altitude, and the altitude laws divide
    /// by cos φ · cos θ.
    ThrustAxisDegenerate {
        /// The value of cos φ · cos θ.
        cos_phi_cos_theta: f64,
    },
    /// The plant's state left the floats over a step (an input or a
    /// disturbance too large for the integrator): nothing was applied.
    NonFiniteState,
    /// The law produced a non-finite command (overflow) on a channel.
    NonFiniteCommand {
        /// The channel whose command overflowed.
        channel: Channel,
    },
    /// An adaptation step would have left an estimate or an integral state
    /// non-finite (an overflow of the errors or the inputs): the controller
    /// was left exactly as it was.
    NonFiniteEstimate {
        /// The channel whose estimate or integral overflowed.
        channel: Channel,
    },
}

/// Which side of the validate-once, step-infallibly split an [`Error`] is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A constructor refused its configuration (a parameter, gain, limit,
    /// reference or scenario field, named): nothing was built.
    Configuration,
    /// A tick refused its inputs or could not go on (a non-finite
    /// measurement, an unusable estimate, a tilt past the floor, an
    /// overflow), naming the channel or the measurement: nothing was applied.
    Tick,
}

impl Error {
    /// Whether a constructor ([`ErrorKind::Configuration`]) or a tick
    /// ([`ErrorKind::Tick`]) refused.
    ///
    /// ```
    /// use safb_core::{Error, ErrorKind, Params, Quadrotor};
    /// let e = Quadrotor::new(Params { mass: -1.0, ..Params::<f64>::paper() }).unwrap_err();
    /// assert_eq!(e.kind(), ErrorKind::Configuration);
    /// assert_eq!(Error::NonFiniteState.kind(), ErrorKind::Tick);
    /// ```
    #[must_use]
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::InvalidParameter { .. } => ErrorKind::Configuration,
            Error::NonFiniteMeasurement { .. }
            | Error::InvalidEffectiveness { .. }
            | Error::ThrustAxisDegenerate { .. }
            | Error::NonFiniteState
            | Error::NonFiniteCommand { .. }
            | Error::NonFiniteEstimate { .. } => ErrorKind::Tick,
        }
    }
}

/// The floor of cos φ · cos θ below which every law refuses to command
/// ([`Error::ThrustAxisDegenerate`]): 0.01, a thrust axis tilted about
/// 89.4° from vertical. Above it the laws' commands stay finite (U1 at most
/// 100 × the level thrust before the rotors clip).
pub const MIN_COS_TILT: f64 = 0.01;

/// Whether cos φ · cos θ is at or above [`MIN_COS_TILT`] (false for NaN).
#[inline(always)]
pub(crate) fn tilt_ok<T: crate::Real>(cos_phi_cos_theta: T) -> bool {
    cos_phi_cos_theta >= crate::real::lit(MIN_COS_TILT)
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::InvalidParameter { name, value, requirement } => {
                write!(f, "invalid {name} = {}: must be {requirement}", Number(value))
            }
            Error::NonFiniteMeasurement { name } => {
                write!(f, "measured {name} is not finite (NaN or infinite)")
            }
            Error::InvalidEffectiveness { channel, value } => {
                let value = Number(value);
                write!(f, "the {channel} control-effectiveness estimate is {value}: it must be finite and > 0")
            }
            Error::ThrustAxisDegenerate { cos_phi_cos_theta } => write!(
                f,
                "thrust axis degenerate: cos(phi)*cos(theta) = {} < {MIN_COS_TILT}, the floor (a tilt beyond about 89.4 degrees): refused",
                Number(cos_phi_cos_theta)
            ),
            Error::NonFiniteState => {
                f.write_str("the plant's state is not finite after the step (an input or disturbance too large)")
            }
            Error::NonFiniteCommand { channel } => {
                write!(f, "the {channel} law produced a non-finite command")
            }
            Error::NonFiniteEstimate { channel } => write!(
                f,
                "the {channel} adaptation overflowed: its estimates would not be finite (the errors or the inputs too large); the controller is left as it was"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// A reported value: plain decimals (`-1`, `0.65`), scientific notation
/// where those would be long (`5e-324`, `1e300`).
struct Number(f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a != 0.0 && a.is_finite() && !(1e-4..1e16).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// `Ok(x)` when `x` is finite and > 0, else the named error.
pub(crate) fn positive<T: crate::Real>(name: &'static str, x: T) -> Result<T, Error> {
    if x.is_finite() && x > T::zero() {
        Ok(x)
    } else {
        Err(Error::InvalidParameter { name, value: crate::real::to_f64(x), requirement: "finite and > 0" })
    }
}

/// `Ok(x)` when `x` is finite and > 0 with a finite reciprocal (the model
/// divides by it once, at construction), else the named error.
pub(crate) fn invertible<T: crate::Real>(name: &'static str, x: T) -> Result<T, Error> {
    if x.is_finite() && x > T::zero() && (T::one() / x).is_finite() {
        Ok(x)
    } else {
        Err(Error::InvalidParameter {
            name,
            value: crate::real::to_f64(x),
            requirement: "finite and > 0, with a finite reciprocal",
        })
    }
}

/// `Ok(x)` when `x` is finite and ≥ 0, else the named error.
pub(crate) fn non_negative<T: crate::Real>(name: &'static str, x: T) -> Result<T, Error> {
    if x.is_finite() && x >= T::zero() {
        Ok(x)
    } else {
        Err(Error::InvalidParameter { name, value: crate::real::to_f64(x), requirement: "finite and >= 0" })
    }
}

/// `Ok(x)` when `x` is finite, else the named error.
pub(crate) fn finite<T: crate::Real>(name: &'static str, x: T) -> Result<T, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::InvalidParameter { name, value: crate::real::to_f64(x), requirement: "finite" })
    }
}
