//! Measurement noise: the state the controller sees, the true one plus
//! seeded Gaussian white noise.

use crate::error::{non_negative, Error};
use crate::gaussian::NormalStream;
use crate::state::State;
use crate::Real;

/// Standard deviations of the white Gaussian noise added to each measured
/// group of the state, and the seed of the noise.
///
/// Default: every level 0 (noise off), seed 0.
///
/// ```
/// let levels = safb_core::NoiseLevels::<f64> { angle: 0.01, ..Default::default() };
/// assert!(levels.validate().is_ok() && !levels.is_off());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct NoiseLevels<T> {
    /// σ on each Euler angle φ, θ, ψ \[rad\].
    pub angle: T,
    /// σ on each angular rate φ̇, θ̇, ψ̇ [rad/s].
    pub rate: T,
    /// σ on each position coordinate x, y, z \[m\].
    pub position: T,
    /// σ on each velocity component ẋ, ẏ, ż [m/s].
    pub velocity: T,
    /// Seed of the noise's [`NormalStream`](crate::NormalStream).
    pub seed: u64,
}

impl<T: Real> Default for NoiseLevels<T> {
    /// Every level 0 (no noise), seed 0.
    fn default() -> Self {
        let z = T::zero();
        Self { angle: z, rate: z, position: z, velocity: z, seed: 0 }
    }
}

impl<T: Real> NoiseLevels<T> {
    /// Every level finite and ≥ 0; the error names it (`"noise.angle"`,
    /// `"noise.rate"`, `"noise.position"`, `"noise.velocity"`).
    pub fn validate(&self) -> Result<(), Error> {
        non_negative("noise.angle", self.angle)?;
        non_negative("noise.rate", self.rate)?;
        non_negative("noise.position", self.position)?;
        non_negative("noise.velocity", self.velocity)?;
        Ok(())
    }

    /// `true` when every level is 0: measuring gives the state back exactly.
    pub fn is_off(&self) -> bool {
        let z = T::zero();
        self.angle == z && self.rate == z && self.position == z && self.velocity == z
    }
}

/// The stateful noise generator: [`NoiseLevels`] and its seeded stream.
///
/// Each [`measure`](Self::measure) adds, to every one of the 12 state
/// components, its group's σ times a fresh standard normal:
///
/// ```text
/// x̃ᵢ = xᵢ + σ_group(i) · nᵢ,   nᵢ ~ N(0, 1) independent, i = 1…12
/// ```
///
/// ```
/// use safb_core::{MeasurementNoise, NoiseLevels, State};
/// let mut noise = MeasurementNoise::new(NoiseLevels::<f64> { position: 0.02, seed: 1, ..Default::default() })?;
/// let truth = State::zeros();
/// let seen = noise.measure(&truth);
/// assert_eq!(seen.attitude, truth.attitude); // σ = 0 on the angles
/// assert_ne!(seen.position, truth.position);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementNoise<T> {
    levels: NoiseLevels<T>,
    stream: NormalStream,
}

impl<T: Real> MeasurementNoise<T> {
    /// A generator for validated `levels`, its stream seeded with `levels.seed`.
    pub fn new(levels: NoiseLevels<T>) -> Result<Self, Error> {
        levels.validate()?;
        Ok(Self { levels, stream: NormalStream::new(levels.seed) })
    }

    /// The levels it was built with.
    pub fn levels(&self) -> &NoiseLevels<T> {
        &self.levels
    }

    /// `x` measured: each component plus σ_group · n, n standard normal.
    ///
    /// Draws exactly 12 normals per call, in this fixed order, even for a
    /// group whose σ is 0 (so switching one group on does not shift the
    /// others' sequences):
    ///
    /// ```text
    /// attitude φ θ ψ, rates φ̇ θ̇ ψ̇, position x y z, velocity ẋ ẏ ż
    /// ```
    ///
    /// A group with σ = 0 is returned bit for bit (not even −0 becomes +0).
    pub fn measure(&mut self, x: &State<T>) -> State<T> {
        let l = self.levels;
        let attitude = self.noisy(&x.attitude, l.angle);
        let rates = self.noisy(&x.rates, l.rate);
        let position = self.noisy(&x.position, l.position);
        let velocity = self.noisy(&x.velocity, l.velocity);
        State { attitude, rates, position, velocity }
    }

    /// v + σ·(three normals), drawing them whatever σ.
    #[inline]
    fn noisy(&mut self, v: &nalgebra::Vector3<T>, sigma: T) -> nalgebra::Vector3<T> {
        let n = self.stream.next_vector3::<T>();
        if sigma == T::zero() {
            *v
        } else {
            v + n * sigma
        }
    }
}
