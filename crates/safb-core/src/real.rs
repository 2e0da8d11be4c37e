//! The scalar bound shared by every generic item of the crate.

use nalgebra::RealField;

/// A real scalar the whole crate is generic over: `f32` and `f64`.
///
/// One bound for one code path: the model, the controllers and the stepper
/// are written once and instantiated for either float.
pub trait Real: RealField + Copy {}

impl<T: RealField + Copy> Real for T {}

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
