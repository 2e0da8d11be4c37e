//! First-order motor lag: the rotors reach a commanded speed with a time
//! constant, not at once.

use nalgebra::Vector4;

use crate::error::{non_negative, positive, Error};
use crate::Real;

/// The four rotors' speeds Ω1…Ω4 lagging their commands, each by a
/// first-order system of time constant τ, discretised exactly with the
/// command held over the tick dt:
///
/// ```text
/// Ω̇ = (Ω_cmd − Ω) / τ
/// Ωₖ₊₁ = Ω_cmd + (Ωₖ − Ω_cmd) · e^(−dt/τ)
/// ```
///
/// The lag acts on the speed Ω, not on Ω²; the plant flies the interval
/// after a command with Ωₖ₊₁², the lag's state one dt after the command
/// was applied (a choice: the end of the interval, so a step command shows
/// its first effect in the same tick, scaled by 1 − e^(−dt/τ)). τ = 0 is no
/// lag: the command passes through bit for bit.
///
/// ```
/// use nalgebra::Vector4;
/// use safb_core::MotorLag;
/// let mut lag = MotorLag::<f64>::new(0.05, 0.001, Vector4::zeros())?;
/// let flown = lag.apply(&Vector4::repeat(400.0 * 400.0));
/// let expected = 400.0 * (1.0 - (-0.001f64 / 0.05).exp());
/// assert!((lag.speeds().x - expected).abs() < 1e-9);
/// assert!((flown.x - expected * expected).abs() < 1e-6);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLag<T: Real> {
    /// e^(−dt/τ); `None` for τ = 0 (no lag).
    decay: Option<T>,
    /// Ω1…Ω4 now [rad/s].
    speeds: Vector4<T>,
}

impl<T: Real> MotorLag<T> {
    /// A lag of time constant `time_constant` τ \[s\] (finite, ≥ 0; 0: no
    /// lag) at tick `dt` \[s\] (finite, > 0), the rotors turning at
    /// `initial_speeds` Ω1…Ω4 [rad/s] (each finite, ≥ 0). Errors name
    /// `"motor.time_constant"`, `"dt"`, `"motor.initial_speeds[0]"` … `[3]`.
    pub fn new(time_constant: T, dt: T, initial_speeds: Vector4<T>) -> Result<Self, Error> {
        non_negative("motor.time_constant", time_constant)?;
        positive("dt", dt)?;
        non_negative("motor.initial_speeds[0]", initial_speeds.x)?;
        non_negative("motor.initial_speeds[1]", initial_speeds.y)?;
        non_negative("motor.initial_speeds[2]", initial_speeds.z)?;
        non_negative("motor.initial_speeds[3]", initial_speeds.w)?;
        let decay = if time_constant == T::zero() { None } else { Some((-dt / time_constant).exp()) };
        Ok(Self { decay, speeds: initial_speeds })
    }

    /// Commanded squared speeds Ω1²…Ω4² in [rad²/s²] (already clipped to
    /// [0, Ωmax²]), the squared speeds the rotors really have over the next
    /// interval out: Ωₖ₊₁², with Ωₖ₊₁ as in the [type's docs](Self), which
    /// becomes the new state. A negative or non-finite command is taken
    /// as 0 (rotor stopped), as
    /// [`clip_speeds_squared`](crate::Quadrotor::clip_speeds_squared) does.
    /// With τ = 0 the command is returned unchanged, bit for bit.
    pub fn apply(&mut self, commanded_squared: &Vector4<T>) -> Vector4<T> {
        let commanded = commanded_squared.map(|w| if w.is_finite() && w > T::zero() { w.sqrt() } else { T::zero() });
        match self.decay {
            None => {
                self.speeds = commanded;
                *commanded_squared
            }
            Some(a) => {
                self.speeds = commanded.zip_map(&self.speeds, |cmd, now| cmd + (now - cmd) * a);
                self.speeds.map(|s| s * s)
            }
        }
    }

    /// Ω1…Ω4 now [rad/s]: after the last [`apply`](Self::apply) (the
    /// initial speeds before any).
    pub fn speeds(&self) -> Vector4<T> {
        self.speeds
    }

    /// e^(−dt/τ), the tick's decay factor (`None` for τ = 0).
    pub fn decay(&self) -> Option<T> {
        self.decay
    }
}
