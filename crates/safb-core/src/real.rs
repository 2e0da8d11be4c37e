//! The scalar bound shared by every generic item of the crate.

use nalgebra::RealField;

/// A real scalar the whole crate is generic over: `f32` and `f64`.
///
/// One bound for one code path: the model, the controllers and the stepper
/// are written once and instantiated for either float. Sealed: implemented
/// for `f32` and `f64` only, each with the trigonometry it computes in.
pub trait Real: RealField + Copy + sealed::Sealed {
    /// (sin x, cos x), the one trigonometry of the model and the
    /// controllers. With `std`, the platform's `sin_cos` for both floats.
    /// Without `std`, `f64` takes `libm`'s, and `f32` the single-precision
    /// kernel [`sin_cos_f32`](crate::sin_cos_f32): `libm`'s `sinf`/`cosf`
    /// compute in `f64`, which a single-precision FPU such as the
    /// Cortex-M4F does in software (slow, and ~5 KiB of code).
    fn sin_and_cos(self) -> (Self, Self);
}

impl Real for f64 {
    #[inline(always)]
    fn sin_and_cos(self) -> (f64, f64) {
        <f64 as nalgebra::ComplexField>::sin_cos(self)
    }
}

impl Real for f32 {
    #[inline(always)]
    fn sin_and_cos(self) -> (f32, f32) {
        #[cfg(feature = "std")]
        return <f32 as nalgebra::ComplexField>::sin_cos(self);
        #[cfg(not(feature = "std"))]
        return crate::trig::sin_cos_f32(self);
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A literal in the caller's float type (exact for `f64`, rounded for `f32`).
#[inline(always)]
pub(crate) fn lit<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// A value as `f64`, for error reports (`NaN` if it has no `f64` image).
#[inline]
pub(crate) fn to_f64<T: Real>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}
