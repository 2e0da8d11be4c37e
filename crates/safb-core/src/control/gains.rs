//! Gains, set-points and the ten parameter estimates φ̂1…φ̂10.

use crate::error::{finite, non_negative, Error};
use crate::model::Quadrotor;
use crate::real::lit;
use crate::Real;

/// The gains of the paper's law (MODEL.md §4): rate gains c1…c8 and
/// adaptation gains γ1…γ10.
///
/// `c[0]` is c1, …, `c[7]` is c8; `gamma[0]` is γ1, …, `gamma[9]` is γ10.
/// The paper's law uses only the rate gains c2 (roll), c4 (pitch),
/// c6 (yaw), c8 (altitude); c1, c3, c5, c7 are kept (the paper derives them,
/// then drops them from its final law) for the tracking law of MODEL.md §6.
///
/// ```
/// let g = safb_core::Gains::<f64>::paper_roll();
/// assert_eq!(g.c[1], 2.0);     // c2
/// assert_eq!(g.gamma[9], 0.01); // γ10
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Gains<T> {
    /// c1…c8. Roll (c1, c2), pitch (c3, c4), yaw (c5, c6), altitude (c7, c8).
    pub c: [T; 8],
    /// γ1…γ10, one per estimate φ̂1…φ̂10 [units of φk² per unit of its driving signal].
    pub gamma: [T; 10],
}

impl<T: Real> Gains<T> {
    /// Figures 2–4 (roll): c2 = 2, c4 = c6 = c8 = 0.01, all γ = 0.01.
    pub fn paper_roll() -> Self {
        Self::paper_with(lit(2.0), lit(0.01), lit(0.01))
    }

    /// Figures 5–10 (pitch, yaw): c2 = c4 = c6 = 2, c8 = 0.01, all γ = 0.01.
    pub fn paper_pitch_yaw() -> Self {
        Self::paper_with(lit(2.0), lit(2.0), lit(2.0))
    }

    fn paper_with(c2: T, c4: T, c6: T) -> Self {
        let z = T::zero();
        Self { c: [z, c2, z, c4, z, c6, z, lit(0.01)], gamma: [lit(0.01); 10] }
    }

    /// Every gain finite and ≥ 0; the error names it (`"c2"`, `"gamma10"`).
    pub fn validate(&self) -> Result<(), Error> {
        const C: [&str; 8] = ["c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8"];
        const GAMMA: [&str; 10] =
            ["gamma1", "gamma2", "gamma3", "gamma4", "gamma5", "gamma6", "gamma7", "gamma8", "gamma9", "gamma10"];
        for (&c, name) in self.c.iter().zip(C) {
            non_negative(name, c)?;
        }
        for (&g, name) in self.gamma.iter().zip(GAMMA) {
            non_negative(name, g)?;
        }
        Ok(())
    }
}

impl<T: Real> Default for Gains<T> {
    /// [`Gains::paper_pitch_yaw`]: c = 2 on every attitude channel.
    fn default() -> Self {
        Self::paper_pitch_yaw()
    }
}

/// Constant set-points φ_d, θ_d, ψ_d \[rad\], z_d \[m\] (default: all zero).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Setpoint<T> {
    /// φ_d \[rad\].
    pub roll: T,
    /// θ_d \[rad\].
    pub pitch: T,
    /// ψ_d \[rad\].
    pub yaw: T,
    /// z_d \[m\].
    pub altitude: T,
}

impl<T: Real> Default for Setpoint<T> {
    fn default() -> Self {
        Self { roll: T::zero(), pitch: T::zero(), yaw: T::zero(), altitude: T::zero() }
    }
}

impl<T: Real> Setpoint<T> {
    /// Every set-point finite.
    pub fn validate(&self) -> Result<(), Error> {
        finite("setpoint.roll", self.roll)?;
        finite("setpoint.pitch", self.pitch)?;
        finite("setpoint.yaw", self.yaw)?;
        finite("setpoint.altitude", self.altitude)?;
        Ok(())
    }
}

/// The ten estimates φ̂1…φ̂10 of the plant's lumped parameters
/// (`phi[0]` is φ̂1). Their true values (MODEL.md §4):
///
/// ```text
/// roll      φ1 = b1   φ2 = a2    φ3 = a1
/// pitch     φ4 = b2   φ5 = −a4   φ6 = a3
/// yaw       φ7 = b3   φ8 = a5
/// altitude  φ9 = g    φ10 = 1/m
/// ```
///
/// ```
/// use safb_core::{Estimates, Quadrotor};
/// let truth = Estimates::true_values(&Quadrotor::<f64>::paper());
/// assert!((truth.phi[9] - 1.0 / 0.65).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
#[cfg_attr(feature = "serde", serde(transparent))]
pub struct Estimates<T> {
    /// φ̂1…φ̂10.
    pub phi: [T; 10],
}

impl<T> AsRef<[T]> for Estimates<T> {
    fn as_ref(&self) -> &[T] {
        &self.phi
    }
}

impl<T: Real> Estimates<T> {
    /// The names φ̂1…φ̂10 go by in CSV headers and Python: `phi1`…`phi10`.
    pub const NAMES: [&'static str; 10] =
        ["phi1", "phi2", "phi3", "phi4", "phi5", "phi6", "phi7", "phi8", "phi9", "phi10"];

    /// The true values for a plant.
    pub fn true_values(quad: &Quadrotor<T>) -> Self {
        let k = quad.coefficients();
        let p = quad.params();
        Self { phi: [k.b1, k.a2, k.a1, k.b2, -k.a4, k.a3, k.b3, k.a5, p.gravity, T::one() / p.mass] }
    }

    /// Every estimate finite, and the control-effectiveness ones
    /// (φ̂1, φ̂4, φ̂7, φ̂10) > 0. The error names the estimate (`"phi4"`).
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::positive;
        const EFFECTIVENESS: [bool; 10] = [true, false, false, true, false, false, true, false, false, true];
        for ((&phi, name), eff) in self.phi.iter().zip(Self::NAMES).zip(EFFECTIVENESS) {
            if eff {
                positive(name, phi)?;
            } else {
                finite(name, phi)?;
            }
        }
        Ok(())
    }
}
