//! Gains, set-points and the ten parameter estimates φ̂1…φ̂10.

use crate::error::{finite, non_negative, Error};
use crate::model::Quadrotor;
use crate::params::Coefficients;
use crate::real::lit;
use crate::{Channel, Real};

/// One value per control channel: roll, pitch, yaw, altitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PerChannel<T> {
    /// The roll channel's.
    pub roll: T,
    /// The pitch channel's.
    pub pitch: T,
    /// The yaw channel's.
    pub yaw: T,
    /// The altitude channel's.
    pub altitude: T,
}

impl<T: Copy> PerChannel<T> {
    /// The same value on every channel.
    pub const fn splat(value: T) -> Self {
        Self { roll: value, pitch: value, yaw: value, altitude: value }
    }

    /// The channel's value.
    pub const fn get(&self, channel: Channel) -> T {
        match channel {
            Channel::Roll => self.roll,
            Channel::Pitch => self.pitch,
            Channel::Yaw => self.yaw,
            Channel::Altitude => self.altitude,
        }
    }
}

/// The gains of the paper's law (MODEL.md §4): the error gains c1, c3, c5,
/// c7, the rate gains c2, c4, c6, c8 and the adaptation gains γ1…γ10.
///
/// The paper's law uses only the rate gains; the error gains (the paper
/// derives them, then drops them from its final law) are kept so that a
/// scenario file's `c = [c1, …, c8]` reads back as written. Files and
/// Python spell the gains as the paper's vectors `c` and `gamma`
/// ([`Gains::from_vectors`], [`Gains::c_vector`]).
///
/// ```
/// let g = safb_core::Gains::<f64>::paper_roll();
/// assert_eq!(g.rate.roll, 2.0);         // c2
/// assert_eq!(g.c_vector()[1], 2.0);     // c2 in the paper's vector c1…c8
/// assert_eq!(g.adaptation[9], 0.01);    // γ10
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(from = "GainVectors<T>", into = "GainVectors<T>"))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct Gains<T> {
    /// c1 (roll), c3 (pitch), c5 (yaw), c7 (altitude): the gains on the
    /// angle or altitude error in the virtual control; unused by the paper's law.
    pub error: PerChannel<T>,
    /// c2 (roll), c4 (pitch), c6 (yaw), c8 (altitude): the rate gains.
    pub rate: PerChannel<T>,
    /// γ1…γ10: `adaptation[k]` adapts the estimate `values[k]` of
    /// [`Estimates`] \[units of φ² per unit of its driving signal\].
    pub adaptation: [T; 10],
}

/// The gains as files spell them: the paper's vectors c1…c8 and γ1…γ10.
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")]
struct GainVectors<T> {
    c: [T; 8],
    gamma: [T; 10],
}

#[cfg(feature = "serde")]
impl<T: Real> Default for GainVectors<T> {
    fn default() -> Self {
        Gains::default().into()
    }
}

#[cfg(feature = "serde")]
impl<T: Real> From<GainVectors<T>> for Gains<T> {
    fn from(v: GainVectors<T>) -> Self {
        Gains::from_vectors(v.c, v.gamma)
    }
}

#[cfg(feature = "serde")]
impl<T: Real> From<Gains<T>> for GainVectors<T> {
    fn from(g: Gains<T>) -> Self {
        GainVectors { c: g.c_vector(), gamma: g.adaptation }
    }
}

impl<T: Real> Gains<T> {
    /// Figures 2–4 (roll): c2 = 2, c4 = c6 = c8 = 0.01, all γ = 0.01.
    #[must_use]
    pub fn paper_roll() -> Self {
        Self::paper_with(lit(2.0), lit(0.01), lit(0.01))
    }

    /// Figures 5–10 (pitch, yaw): c2 = c4 = c6 = 2, c8 = 0.01, all γ = 0.01.
    #[must_use]
    pub fn paper_pitch_yaw() -> Self {
        Self::paper_with(lit(2.0), lit(2.0), lit(2.0))
    }

    fn paper_with(c2: T, c4: T, c6: T) -> Self {
        let z = T::zero();
        Self::from_vectors([z, c2, z, c4, z, c6, z, lit(0.01)], [lit(0.01); 10])
    }

    /// From the paper's vectors c = (c1, …, c8) and γ = (γ1, …, γ10).
    pub fn from_vectors(c: [T; 8], gamma: [T; 10]) -> Self {
        let [c1, c2, c3, c4, c5, c6, c7, c8] = c;
        Self {
            error: PerChannel { roll: c1, pitch: c3, yaw: c5, altitude: c7 },
            rate: PerChannel { roll: c2, pitch: c4, yaw: c6, altitude: c8 },
            adaptation: gamma,
        }
    }

    /// The paper's vector c = (c1, …, c8).
    pub fn c_vector(&self) -> [T; 8] {
        let (e, r) = (&self.error, &self.rate);
        [e.roll, r.roll, e.pitch, r.pitch, e.yaw, r.yaw, e.altitude, r.altitude]
    }

    /// Every gain finite and ≥ 0; the error names it (`"c2"`, `"gamma10"`).
    pub fn validate(&self) -> Result<(), Error> {
        const C: [&str; 8] = ["c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8"];
        const GAMMA: [&str; 10] =
            ["gamma1", "gamma2", "gamma3", "gamma4", "gamma5", "gamma6", "gamma7", "gamma8", "gamma9", "gamma10"];
        for (c, name) in self.c_vector().into_iter().zip(C) {
            non_negative(name, c)?;
        }
        for (&g, name) in self.adaptation.iter().zip(GAMMA) {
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
/// (`values[0]` is φ̂1). Their true values (MODEL.md §4):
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
/// assert!((truth.values[9] - 1.0 / 0.65).abs() < 1e-12); // φ10 = 1/m
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
#[cfg_attr(feature = "serde", serde(transparent))]
pub struct Estimates<T> {
    /// φ̂1…φ̂10.
    pub values: [T; 10],
}

impl<T> AsRef<[T]> for Estimates<T> {
    fn as_ref(&self) -> &[T] {
        &self.values
    }
}

/// A quantity kept per lumped parameter φ1…φ10 (the estimates, their
/// adaptation gains, their bounds) split by channel into each channel law's
/// control coefficient b and regressor parameters θ: the one place the order
/// φ1…φ10 ↔ channel is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ByChannel<T> {
    /// (φ1, \[φ2, φ3\]).
    pub roll: (T, [T; 2]),
    /// (φ4, \[φ5, φ6\]).
    pub pitch: (T, [T; 2]),
    /// (φ7, \[φ8\]).
    pub yaw: (T, [T; 1]),
    /// (φ10, \[φ9\]): the altitude law's coefficient is 1/m, its parameter g.
    pub altitude: (T, [T; 1]),
}

impl<T: Copy> ByChannel<T> {
    /// φ1…φ10 split by channel.
    pub fn split(phi: [T; 10]) -> Self {
        let [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10] = phi;
        Self { roll: (p1, [p2, p3]), pitch: (p4, [p5, p6]), yaw: (p7, [p8]), altitude: (p10, [p9]) }
    }

    /// Back to φ1…φ10 ([`split`](Self::split)'s inverse).
    pub fn join(self) -> [T; 10] {
        let ((p1, [p2, p3]), (p4, [p5, p6]), (p7, [p8]), (p10, [p9])) =
            (self.roll, self.pitch, self.yaw, self.altitude);
        [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10]
    }
}

impl<T: Real> Estimates<T> {
    /// The names φ̂1…φ̂10 go by in CSV headers and Python: `phi1`…`phi10`.
    pub const NAMES: [&'static str; 10] = Coefficients::<T>::LUMPED_NAMES;

    /// The true values for a plant.
    pub fn true_values(quad: &Quadrotor<T>) -> Self {
        Self { values: quad.coefficients().lumped(quad.params()) }
    }

    /// Every estimate finite, and the control-effectiveness ones
    /// (φ̂1, φ̂4, φ̂7, φ̂10, each channel's b̂) > 0. The error names the
    /// estimate (`"phi4"`).
    pub fn validate(&self) -> Result<(), Error> {
        use crate::error::positive;
        let effectiveness = ByChannel {
            roll: (true, [false; 2]),
            pitch: (true, [false; 2]),
            yaw: (true, [false]),
            altitude: (true, [false]),
        }
        .join();
        for ((&phi, name), eff) in self.values.iter().zip(Self::NAMES).zip(effectiveness) {
            if eff {
                positive(name, phi)?;
            } else {
                finite(name, phi)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_channel_join_inverts_split() {
        let phi: [usize; 10] = core::array::from_fn(|k| k + 1);
        let c = ByChannel::split(phi);
        assert_eq!((c.roll.0, c.pitch.0, c.yaw.0, c.altitude.0), (1, 4, 7, 10)); // the b's
        assert_eq!(c.altitude.1, [9]);
        assert_eq!(c.join(), phi);
    }

    #[test]
    fn gain_vectors_round_trip() {
        let c = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let g = Gains::<f64>::from_vectors(c, [0.5; 10]);
        assert_eq!((g.error.pitch, g.rate.pitch, g.rate.altitude), (3.0, 4.0, 8.0));
        assert_eq!(g.c_vector(), c);
    }
}
