//! A seeded stream of standard-normal numbers (and the uniforms and seeds
//! drawn from it), the same bits everywhere; a run's seed derived from a
//! sweep's seed and its index; the distributions a sweep samples.

use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::real::lit;
use crate::Real;

/// 2⁻⁵³, the spacing of the uniform grid.
const TWO_POW_MINUS_53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// A reproducible stream of independent standard-normal numbers N(0, 1),
/// and of the raw words ([`next_u64`](Self::next_u64), the seeds of the
/// streams drawn from it) and uniforms ([`next_symmetric`](Self::next_symmetric))
/// of the same source: the core's one seeded generator.
///
/// The source is [`Xoshiro256PlusPlus`] seeded with
/// `SeedableRng::seed_from_u64(seed)` (rand_xoshiro 0.8, rand_core 0.10).
/// Each raw 64-bit word `x` is mapped to a uniform number in (0, 1] from its
/// 53 high bits, so `ln u` is always finite:
///
/// ```text
/// u = ((x >> 11) + 1) · 2⁻⁵³        u ∈ {2⁻⁵³, 2·2⁻⁵³, …, 1}, exact in f64
/// ```
///
/// Two uniforms (u₁ from the first word, u₂ from the second) give a pair of
/// normals by Box–Muller, the cosine one first, the sine one next:
///
/// ```text
/// r  = sqrt(−2 ln u₁)
/// n₁ = r · cos(2π u₂)      (returned first)
/// n₂ = r · sin(2π u₂)      (returned by the next call)
/// ```
///
/// The arithmetic is f64 with the pure-Rust `libm` crate's `log`, `sqrt`,
/// `sin` and `cos`, whatever the target and features, so a seed gives the
/// same bits on every platform, with or without `std`. [`sample`](Self::sample)
/// rounds that f64 to the caller's type: an `f32` run draws the `f64` run's
/// numbers rounded to nearest `f32`.
///
/// ```
/// let mut a = safb_core::NormalStream::new(7);
/// let mut b = safb_core::NormalStream::new(7);
/// let x: f64 = a.sample();
/// let y: f32 = b.sample();
/// assert_eq!(x as f32, y);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct NormalStream {
    rng: Xoshiro256PlusPlus,
    /// The sine half of the last Box–Muller pair, not yet returned.
    spare: Option<f64>,
}

impl NormalStream {
    /// The stream of `seed` (any `u64`; 0 is a good seed too).
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self { rng: Xoshiro256PlusPlus::seed_from_u64(seed), spare: None }
    }

    /// The next raw 64-bit word of the stream: the seed of a stream drawn
    /// from this one (an episode's noise or gust, the next episode). A
    /// normal already drawn but not yet returned stays pending.
    ///
    /// ```
    /// let mut a = safb_core::NormalStream::new(7);
    /// let mut b = safb_core::NormalStream::new(7);
    /// assert_eq!(a.next_u64(), b.next_u64());
    /// assert_ne!(a.next_u64(), safb_core::NormalStream::new(8).next_u64());
    /// ```
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// The next uniform in [−1, 1) (one raw word, its 53 high bits), a
    /// grid of spacing 2⁻⁵²:
    ///
    /// ```text
    /// s = ((x >> 11) · 2⁻⁵³) · 2 − 1
    /// ```
    ///
    /// ```
    /// let mut stream = safb_core::NormalStream::new(3);
    /// let s = stream.next_symmetric();
    /// assert!((-1.0..1.0).contains(&s));
    /// ```
    #[inline]
    pub fn next_symmetric(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) as f64 * TWO_POW_MINUS_53) * 2.0 - 1.0
    }

    /// The next uniform in [0, 1) (one raw word, its 53 high bits), a
    /// grid of spacing 2⁻⁵³:
    ///
    /// ```text
    /// u = (x >> 11) · 2⁻⁵³
    /// ```
    ///
    /// ```
    /// let mut stream = safb_core::NormalStream::new(3);
    /// assert!((0.0..1.0).contains(&stream.next_unit()));
    /// ```
    #[inline]
    pub fn next_unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * TWO_POW_MINUS_53
    }

    /// The next uniform in (0, 1] (one raw word, its 53 high bits).
    #[inline]
    fn uniform(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) + 1) as f64 * TWO_POW_MINUS_53
    }

    /// The next standard normal, in f64 (dimensionless).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        if let Some(n) = self.spare.take() {
            return n;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let angle = core::f64::consts::TAU * u2;
        self.spare = Some(r * libm::sin(angle));
        r * libm::cos(angle)
    }

    /// The next standard normal in the caller's type: [`next_f64`](Self::next_f64)
    /// rounded to `T` (exact for `f64`).
    #[inline]
    pub fn sample<T: Real>(&mut self) -> T {
        lit(self.next_f64())
    }

    /// The next three normals as a vector (x, y, z drawn in that order).
    #[inline]
    pub(crate) fn next_vector3<T: Real>(&mut self) -> nalgebra::Vector3<T> {
        let x = self.sample();
        let y = self.sample();
        let z = self.sample();
        nalgebra::Vector3::new(x, y, z)
    }
}

/// SplitMix64's increment, 2⁶⁴ / φ.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser: a bijection of `u64` whose every output bit
/// depends on every input bit.
const fn splitmix64_mix(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `run` (0-based) of a sweep seeded with `seed`: a
/// counter-based hash of the two alone, so a run's draws do not depend on
/// which runs come before it, how they are chunked or where they run.
/// With `mix` SplitMix64's finaliser and γ = 0x9E3779B97F4A7C15 (wrapping):
///
/// ```text
/// key  = mix(seed + γ)
/// seed(run) = mix(key + (run + 1) γ)
/// ```
///
/// A run draws from `NormalStream::new(run_seed(seed, run))`.
///
/// ```
/// use safb_core::run_seed;
/// assert_eq!(run_seed(7, 3), run_seed(7, 3));
/// assert_ne!(run_seed(7, 3), run_seed(7, 4));
/// assert_ne!(run_seed(7, 3), run_seed(8, 3));
/// ```
#[must_use]
pub const fn run_seed(seed: u64, run: u64) -> u64 {
    let key = splitmix64_mix(seed.wrapping_add(GOLDEN_GAMMA));
    splitmix64_mix(key.wrapping_add(run.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// A distribution a sweep samples a value from (dimensionless, in the
/// unit of the value it sets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Uniform in [low, high): `low + (high − low) · u`, u from
    /// [`NormalStream::next_unit`] (one word).
    Uniform {
        /// The lower bound.
        low: f64,
        /// The upper bound.
        high: f64,
    },
    /// Normal: `mean + std · n`, n from [`NormalStream::next_f64`], then
    /// clipped to `low` and `high` where given.
    Normal {
        /// The mean.
        mean: f64,
        /// The standard deviation.
        std: f64,
        /// The lower clip, if any.
        low: Option<f64>,
        /// The upper clip, if any.
        high: Option<f64>,
    },
}

impl Distribution {
    /// The next value of this distribution from `stream`.
    ///
    /// ```
    /// use safb_core::{Distribution, NormalStream};
    /// let d = Distribution::Uniform { low: 0.5, high: 0.9 };
    /// let v = d.sample(&mut NormalStream::new(1));
    /// assert!((0.5..0.9).contains(&v));
    /// ```
    #[must_use]
    pub fn sample(&self, stream: &mut NormalStream) -> f64 {
        match *self {
            Self::Uniform { low, high } => low + (high - low) * stream.next_unit(),
            Self::Normal { mean, std, low, high } => {
                let mut v = mean + std * stream.next_f64();
                if let Some(lo) = low {
                    v = v.max(lo);
                }
                if let Some(hi) = high {
                    v = v.min(hi);
                }
                v
            }
        }
    }
}
