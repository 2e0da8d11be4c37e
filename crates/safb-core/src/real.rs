//! The scalar bound shared by every generic item of the crate.

use nalgebra::RealField;

/// A real scalar the whole crate is generic over: `f32` and `f64`.
///
/// One bound for one code path: the model, the controllers and the stepper
/// are written once and instantiated for either float. Sealed: implemented
/// for `f32` and `f64` only, each with the trigonometry it computes in.
pub trait Real: RealField + Copy + sealed::Sealed {
    /// (sin x, cos x), the one trigonometry of the model and the
    /// controllers: safb's own kernel of the float,
    /// [`sin_cos_f64`](crate::trig::sin_cos_f64) or
    /// [`sin_cos_f32`](crate::trig::sin_cos_f32), on every platform and with
    /// or without `std`, so that a run gives the same bits everywhere. The
    /// f32 kernel computes in f32 only, as a single-precision FPU
    /// (Cortex-M4F) needs.
    #[inline(always)]
    fn sin_and_cos(self) -> (Self, Self) {
        let ([s], [c]) = Self::sin_and_cos_lanes([self]);
        (s, c)
    }

    /// [`sin_and_cos`](Self::sin_and_cos) of each of N angles, lane by lane
    /// (branch-free, for SIMD): the sines, then the cosines.
    fn sin_and_cos_lanes<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]);

    /// (sin δ, cos δ) of N small angles by short series, when every
    /// |δ| ≤ 2⁻⁵ rad ([`SMALL_ANGLE`](crate::trig::SMALL_ANGLE)), else
    /// `None`: what an RK4 stage needs to carry the sines and cosines of
    /// the attitude one step on by the angle-addition formulas.
    fn small_sin_and_cos_lanes<const N: usize>(delta: [Self; N]) -> Option<([Self; N], [Self; N])>;

    /// Whether x is 0 or a normal float (not subnormal, infinite or NaN).
    fn is_zero_or_normal(self) -> bool;

    /// The two angles of a direction (`forward`, `lateral`, `vertical` > 0):
    /// θ = atan2(forward, vertical), φ = asin(lateral/|F|), the pitch and
    /// roll that turn the z axis onto it; within 2 ulp of libm's f64.
    ///
    /// Computed by safb itself: when both angles are within 22.5° of
    /// level, as in flight, by a short path whose two divisions run side
    /// by side and whose polynomials do not wait for the square root;
    /// otherwise by safb's
    /// [`atan2_lanes_f32`](crate::atan::atan2_lanes_f32) in f32 and libm's
    /// `atan2` in f64.
    ///
    /// ```
    /// use safb_core::Real;
    /// let (theta, phi) = f64::direction_angles(0.5, -0.3, 6.0);
    /// assert!((theta - 0.5f64.atan2(6.0)).abs() < 1e-16);
    /// assert!((phi - (-0.3f64 / (0.25f64 + 0.09 + 36.0).sqrt()).asin()).abs() < 1e-16);
    /// let (theta, phi) = f32::direction_angles(0.5, -0.3, 6.0);
    /// assert!((theta - 0.5f32.atan2(6.0)).abs() < 1e-7);
    /// assert!((f64::from(phi) - (-0.3f64 / (0.25f64 + 0.09 + 36.0).sqrt()).asin()).abs() < 1e-8);
    /// ```
    #[must_use]
    fn direction_angles(forward: Self, lateral: Self, vertical: Self) -> (Self, Self);

    /// √x, correctly rounded: the square roots of the per-tick path (the
    /// rotor map's Ωr, the tracking law's thrust vector). The bits of
    /// `sqrt` for every non-NaN x; for `f32` with the `fpu-sqrt` feature on
    /// hard-float Arm (Cortex-M4F), the FPU's `vsqrt.f32` instead of libm's
    /// software `sqrtf`.
    #[inline(always)]
    #[must_use]
    fn fsqrt(self) -> Self {
        self.sqrt()
    }
}

impl Real for f64 {
    #[inline(always)]
    fn direction_angles(forward: f64, lateral: f64, vertical: f64) -> (f64, f64) {
        use crate::atan::{atan_reduced_f64, direction_angles, tilt_general_f64};
        let bounds = (8.673_617_379_884_035e-19, (f64::MIN_POSITIVE, f64::MAX)); // 2⁻⁶⁰
        direction_angles((forward, lateral, vertical), bounds, atan_reduced_f64, tilt_general_f64)
    }

    #[inline(always)]
    fn sin_and_cos_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
        crate::trig::sin_cos_lanes_f64(x)
    }

    #[inline(always)]
    fn small_sin_and_cos_lanes<const N: usize>(delta: [f64; N]) -> Option<([f64; N], [f64; N])> {
        crate::trig::small_sin_cos_lanes_f64(delta)
    }

    fn is_zero_or_normal(self) -> bool {
        self == 0.0 || self.is_normal()
    }
}

impl Real for f32 {
    #[inline(always)]
    fn sin_and_cos_lanes<const N: usize>(x: [f32; N]) -> ([f32; N], [f32; N]) {
        crate::trig::sin_cos_lanes_f32(x)
    }

    #[inline(always)]
    fn small_sin_and_cos_lanes<const N: usize>(delta: [f32; N]) -> Option<([f32; N], [f32; N])> {
        crate::trig::small_sin_cos_lanes_f32(delta)
    }

    fn is_zero_or_normal(self) -> bool {
        self == 0.0 || self.is_normal()
    }

    #[inline(always)]
    fn direction_angles(forward: f32, lateral: f32, vertical: f32) -> (f32, f32) {
        use crate::atan::{atan_reduced_f32, direction_angles, tilt_general_f32};
        let bounds = (9.313_226e-10, (f32::MIN_POSITIVE, f32::MAX)); // 2⁻³⁰
        direction_angles((forward, lateral, vertical), bounds, atan_reduced_f32, tilt_general_f32)
    }

    #[cfg(all(feature = "fpu-sqrt", target_arch = "arm", target_abi = "eabihf"))]
    #[inline(always)]
    fn fsqrt(self) -> f32 {
        safb_fpu_sqrt::sqrt_f32(self)
    }
}

pub(crate) mod sealed {
    /// Implemented for `f32` and `f64` only.
    pub trait Sealed {}

    impl Sealed for f32 {}

    impl Sealed for f64 {}
}

/// A literal in the caller's float type (exact for `f64`, rounded for `f32`).
#[inline(always)]
pub(crate) fn lit<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Whether every value is finite, branch-free and in float arithmetic,
/// the same answer as `is_finite` on each without integer tests value by
/// value. On x86, v − v == 0 for each (0 for a finite v, NaN for ±∞ or
/// NaN), comparisons LLVM packs four or two to a register; elsewhere (a
/// scalar FPU, where each comparison's flags cost a transfer to the core)
/// the sum of the v·0 (±0 for a finite v, NaN otherwise), compared once.
#[inline(always)]
#[allow(clippy::eq_op)] // v − v is the test
pub(crate) fn all_finite<T: Real, const N: usize>(values: [T; N]) -> bool {
    if cfg!(any(target_arch = "x86", target_arch = "x86_64")) {
        values.iter().fold(true, |ok, &v| ok & (v - v == T::zero()))
    } else {
        values.iter().fold(T::zero(), |sum, &v| sum + v * T::zero()) == T::zero()
    }
}

/// A value as `f64`, for error reports (`NaN` if it has no `f64` image).
#[inline]
pub(crate) fn to_f64<T: Real>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// max(x, floor) as one comparison (a NaN `x` stays NaN). Without std,
/// `f32::max` is a call to libm's `fmaxf` on targets without a float
/// max instruction (Cortex-M4F among them).
#[inline(always)]
pub(crate) fn at_least<T: Real>(x: T, floor: T) -> T {
    if x < floor {
        floor
    } else {
        x
    }
}

/// x clamped to [lower, upper]: raised to `lower`, then cut to `upper`, one
/// comparison each (x86's `maxsd` and `minsd`; a NaN `x` stays NaN; see [`at_least`]).
#[inline(always)]
pub(crate) fn clamped<T: Real>(x: T, lower: T, upper: T) -> T {
    let raised = if lower > x { lower } else { x };
    if upper < raised {
        upper
    } else {
        raised
    }
}
