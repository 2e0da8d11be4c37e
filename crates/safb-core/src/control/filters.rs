//! The tracking law's filters (MODEL.md §6.3): the first-order low-pass on
//! the outer loop's feedback and the second-order command filters.

use crate::real::lit;
use crate::Real;

/// First-order low-pass of cut-off f_c, discretised exactly for a held input:
///
/// ```text
/// y_{k+1} = y_k + a (u_k − y_k)      a = 1 − exp(−2π f_c dt)
/// ```
///
/// f_c = 0 or ∞ disables it (a = 1: y = u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LowPass<T> {
    /// a ∈ (0, 1].
    pub a: T,
}

impl<T: Real> LowPass<T> {
    /// The coefficient for cut-off `cutoff_hz` \[Hz\] at period `dt` \[s\].
    pub fn new(cutoff_hz: T, dt: T) -> Self {
        if cutoff_hz > T::zero() && cutoff_hz.is_finite() {
            Self { a: T::one() - (-(T::two_pi() * cutoff_hz * dt)).exp() }
        } else {
            Self { a: T::one() }
        }
    }

    /// y after one step toward `u`.
    #[inline(always)]
    pub fn step(&self, y: T, u: T) -> T {
        y + self.a * (u - y)
    }
}

/// A second-order command filter (ωn, ζ): from a raw command q_raw, the
/// smooth reference q_c with its rate and acceleration, no differentiation:
///
/// ```text
/// q̈_c = ωn² (q_raw − q_c) − 2ζωn q̇_c
/// q̇_c ← q̇_c + dt q̈_c      q_c ← q_c + dt q̇_c       (semi-implicit Euler)
/// ```
///
/// A tick reads (q_c, q̇_c, q̈_c) before the step, so the three are the
/// state the channel law follows over [t_k, t_k + dt).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CommandFilter<T> {
    /// q_c.
    pub value: T,
    /// q̇_c.
    pub rate: T,
}

impl<T: Real> CommandFilter<T> {
    /// At rest at `value`.
    pub fn at_rest(value: T) -> Self {
        Self { value, rate: T::zero() }
    }

    /// q̈_c for the raw command, and the filter one step on.
    #[inline(always)]
    pub fn step(&self, raw: T, omega_n: T, zeta: T, dt: T) -> (T, Self) {
        let accel = omega_n * omega_n * (raw - self.value) - lit::<T>(2.0) * zeta * omega_n * self.rate;
        let rate = self.rate + dt * accel;
        (accel, Self { value: self.value + dt * rate, rate })
    }
}
