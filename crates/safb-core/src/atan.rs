//! The arctangent of y/x (atan2) in f32, computed by safb itself over a
//! fixed-size array of lanes, as [`trig`](crate::trig) does the sine and
//! cosine; and the tracking law's two attitude set-points (MODEL.md §6.3),
//! which sit on its tick's critical path
//! ([`Real::direction_angles`]).
//!
//! Per lane, with `lo = min(|x|, |y|)`, `hi = max(|x|, |y|)`:
//!
//! 1. `r = lo/hi` when `lo ≤ tan(π/8)·hi`, else `r = (lo − hi)/(lo + hi)`
//!    and π/4 is added back (one division either way), so |r| ≤ tan(π/8);
//! 2. `atan r = r + r·z·P(z)`, z = r², with P of 4 terms fitted by least
//!    squares on Chebyshev nodes of [0, tan(π/8)] (relative error 2.1e-8),
//!    evaluated in pairs (a short dependency chain); below 2⁻¹²
//!    `atan r = r` to rounding and z is taken as 0, so no power of z is
//!    ever subnormal (a ~100-cycle assist on x86);
//! 3. the octant and quadrant by reflection: π/2 − a when |y| > |x|,
//!    π − a when x is negative (or −0), and the sign of y.
//!
//! The same bits on every platform (IEEE arithmetic, no libm, no fused
//! multiply-add). Accuracy, tested against the platform's f64 `atan2`:
//! within 2 ulp of the result. NaN in either argument gives NaN;
//! both arguments infinite give NaN too (libm gives an odd multiple of π/4).

use crate::real::lit;
use crate::Real;

/// tan(π/8) = √2 − 1, the reduction's switch.
const TAN_PI_8: f32 = 0.414_213_57;

/// Below this |r|, atan r = r to rounding (r²/3 < 2⁻²⁴): 2⁻¹².
const TINY: f32 = 1.0 / 4096.0;

/// atan2(y, x) of each lane in f32 \[rad, in [−π, π]\].
///
/// ```
/// let [a, b] = safb_core::atan::atan2_lanes_f32([1.0, 0.5], [-1.0, 2.0]);
/// assert!((a - 3.0 * core::f32::consts::FRAC_PI_4).abs() < 1e-6);
/// assert!((b - 0.5f32.atan2(2.0)).abs() < 1e-7);
/// ```
#[inline(always)]
#[must_use]
pub fn atan2_lanes_f32<const N: usize>(y: [f32; N], x: [f32; N]) -> [f32; N] {
    use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let mut out = y;
    for (o, (&y, &x)) in out.iter_mut().zip(y.iter().zip(x.iter())) {
        let (ax, ay) = (x.abs(), y.abs());
        let steep = ay > ax;
        let (lo, hi) = if steep { (ax, ay) } else { (ay, ax) };
        let far = lo > TAN_PI_8 * hi;
        let (num, den) = if far { (lo - hi, lo + hi) } else { (lo, hi) };
        // hi = 0: lo is 0 too, or NaN, and r is lo.
        let r = if hi == 0.0 { lo } else { num / den };
        let z = if r.abs() < TINY { 0.0 } else { r * r };
        let mut a = atan_reduced_f32(r, z);
        if far {
            a += FRAC_PI_4;
        }
        if steep {
            a = FRAC_PI_2 - a;
        }
        if x.is_sign_negative() {
            a = PI - a;
        }
        *o = a.copysign(y);
    }
    out
}

/// tan²(π/8), a little under: the short path of [`direction_angles`] takes
/// |r| ≤ tan(π/8) compared squared, and the margin keeps a rounded
/// comparison inside the polynomials' range.
const TAN_PI_8_SQUARED: f64 = 0.171_57;

/// atan r = r + r·z·P(z) in f32 for |r| ≤ tan(π/8), given z = r² (the
/// polynomial of [`atan2_lanes_f32`] and of the tilt's short path), with
/// r·z formed beside P so that the chain from z is four operations.
#[inline(always)]
pub(crate) fn atan_reduced_f32(r: f32, z: f32) -> f32 {
    let p01 = -0.333_329_73 + 0.199_784_9 * z;
    let p23 = -0.138_851_05 + 0.080_754_16 * z;
    r + (r * z) * (p01 + (z * z) * p23)
}

/// atan r = r − r·z·Q(z) in f64 for |r| ≤ 7/16, given z = r²: fdlibm's
/// polynomial for that range (under an ulp), evaluated by Estrin's scheme
/// for a short chain.
#[inline(always)]
pub(crate) fn atan_reduced_f64(r: f64, z: f64) -> f64 {
    let w = z * z;
    let w2 = w * w;
    let q01 = 3.333_333_333_333_293e-1 - 1.999_999_999_987_648_3e-1 * z;
    let q23 = 1.428_571_427_250_346_6e-1 - 1.111_111_040_546_235_6e-1 * z;
    let q45 = 9.090_887_133_436_507e-2 - 7.691_876_205_044_83e-2 * z;
    let q67 = 6.661_073_137_387_531e-2 - 5.833_570_133_790_573_5e-2 * z;
    let q89 = 4.976_877_994_615_932_4e-2 - 3.653_157_274_421_691_6e-2 * z;
    let q10 = 1.628_582_011_536_578_2e-2;
    let q = ((q01 + w * q23) + w2 * (q45 + w * q67)) + (w2 * w2) * (q89 + w * q10);
    r - (r * z) * q
}

/// [`direction_angles`] for any input in f32: √(forward² + vertical²)
/// scaled by the larger magnitude, so that it neither underflows nor
/// overflows, then [`atan2_lanes_f32`].
#[cold]
#[inline(never)]
pub(crate) fn tilt_general_f32(forward: f32, lateral: f32, vertical: f32) -> (f32, f32) {
    let (af, av) = (forward.abs(), vertical.abs());
    let m = if af > av { af } else { av };
    let norm = if forward.is_nan() || vertical.is_nan() {
        f32::NAN
    } else if m > 0.0 && m.is_finite() {
        let (f, v) = (forward / m, vertical / m);
        m * Real::fsqrt(f * f + v * v)
    } else {
        m // both 0, or one infinite
    };
    let [theta, phi] = atan2_lanes_f32([forward, lateral], [vertical, norm]);
    (theta, phi)
}

/// [`direction_angles`] for any input in f64: libm's `atan2` of forward,
/// vertical and of lateral, `hypot`(forward, vertical), as the f32 path
/// (neither underflows nor overflows).
#[cold]
#[inline(never)]
pub(crate) fn tilt_general_f64(forward: f64, lateral: f64, vertical: f64) -> (f64, f64) {
    use nalgebra::{ComplexField, RealField};
    let norm = ComplexField::hypot(forward, vertical);
    (RealField::atan2(forward, vertical), RealField::atan2(lateral, norm))
}

/// The pitch and roll that point the body's z axis along a thrust vector
/// (forward, lateral, vertical) in the yaw frame \[rad\] (MODEL.md §6.3):
///
/// ```text
/// θ = atan2(forward, vertical)      φ = atan2(lateral, √(forward² + vertical²))
/// ```
///
/// (φ = asin(lateral/|F|), the same angle), for [`Real::direction_angles`],
/// which passes its float's `floor`, the range of its normal floats, its
/// polynomial and its general path. Both angles within 22.5° of level with
/// vertical > 0 (a flying vehicle's case) take a short path that keeps the
/// tick's chain short: θ's ratio and φ's ratio divide side by side, and φ's r² is
/// lateral²/(forward² + vertical²), divided while the square root runs, so
/// that the polynomial does not wait for it. Any other input, NaN and ±∞
/// among them, goes to `general`.
///
/// `floor` is added to each r²: at 2⁻³⁰ (f32) or 2⁻⁶⁰ (f64) it moves
/// atan r by r·floor/3, under a hundredth of an ulp, and keeps every power
/// of r² normal for a tiny r (a subnormal costs a ~100-cycle assist on
/// x86), without a select on the chain.
#[inline(always)]
pub(crate) fn direction_angles<T: Real>(
    (forward, lateral, vertical): (T, T, T),
    (floor, normal): (T, (T, T)),
    atan_reduced: impl Fn(T, T) -> T,
    general: impl FnOnce(T, T, T) -> (T, T),
) -> (T, T) {
    let (ff, ll, vv) = (forward * forward, lateral * lateral, vertical * vertical);
    let s = ff + vv;
    let k = lit::<T>(TAN_PI_8_SQUARED);
    // s normal and finite: the ratios below neither overflow nor divide by
    // a vanished square. NaN fails every comparison. One branch for all five.
    #[allow(clippy::needless_bitwise_bool)]
    let short = (vertical > T::zero()) & (s >= normal.0) & (s <= normal.1) & (ff <= k * vv) & (ll <= k * s);
    if !short {
        return general(forward, lateral, vertical);
    }
    let r_theta = forward / vertical;
    let z_theta = r_theta * r_theta + floor;
    let z_phi = ll / s + floor;
    let r_phi = lateral / s.fsqrt();
    (atan_reduced(r_theta, z_theta), atan_reduced(r_phi, z_phi))
}

#[cfg(test)]
mod tests {
    use super::atan2_lanes_f32;
    use crate::Real;

    /// A grid over every octant and quadrant, the signed zeros, tiny and huge values.
    fn grid() -> std::vec::Vec<f64> {
        let mut v = std::vec![0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e-10, -3e-8];
        for k in -400..=400 {
            let t = f64::from(k) / 37.0;
            v.push(t);
            v.push(t.powi(3) * 1e-3);
        }
        v
    }

    #[test]
    fn f32_within_two_ulp_of_libm() {
        for &y in &grid() {
            for &x in &grid() {
                #[allow(clippy::cast_possible_truncation)]
                let (y, x) = (y as f32, x as f32);
                if !(y.is_finite() && x.is_finite()) {
                    continue;
                }
                let [a] = atan2_lanes_f32([y], [x]);
                let b = f64::from(y).atan2(f64::from(x));
                assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "sign at ({y}, {x})");
                let ulp = f64::from(f32::EPSILON) * b.abs().max(f64::from(f32::MIN_POSITIVE));
                let e = (f64::from(a) - b).abs() / ulp;
                assert!(e <= 2.0, "atan2({y}, {x}) = {a}, f64 libm {b}: {e} ulp");
            }
        }
    }

    /// The short path and the general one against f64 libm, f32 and f64,
    /// over level and steep thrusts, both signs, tiny and huge magnitudes.
    #[test]
    fn tilt_within_two_ulp_of_libm() {
        fn ulps(a: f64, b: f64, eps: f64) -> f64 {
            (a - b).abs() / (eps * b.abs().max(1e-300))
        }
        let mut short = 0;
        for k in -60..=60 {
            for j in -60..=60 {
                for scale in [1e-30, 1e-3, 1.0, 6.4, 1e3, 1e30] {
                    let (f, l, v) = (scale * f64::from(k) / 40.0, scale * f64::from(j) / 40.0, scale);
                    let (et, ep) = (f.atan2(v), l.atan2(f.hypot(v)));
                    let (theta, phi) = f64::direction_angles(f, l, v);
                    assert!(ulps(theta, et, f64::EPSILON) <= 2.0, "f64 θ({f}, {l}, {v}) = {theta}, libm {et}");
                    assert!(ulps(phi, ep, f64::EPSILON) <= 2.0, "f64 φ({f}, {l}, {v}) = {phi}, libm {ep}");
                    #[allow(clippy::cast_possible_truncation)] // the f32 nearest
                    let (f, l, v) = (f as f32, l as f32, v as f32);
                    let (et, ep) =
                        (f64::from(f).atan2(f64::from(v)), f64::from(l).atan2(f64::from(f).hypot(f64::from(v))));
                    let (theta, phi) = f32::direction_angles(f, l, v);
                    let eps = f64::from(f32::EPSILON);
                    assert!(ulps(f64::from(theta), et, eps) <= 2.0, "f32 θ({f}, {l}, {v}) = {theta}, libm {et}");
                    assert!(ulps(f64::from(phi), ep, eps) <= 2.0, "f32 φ({f}, {l}, {v}) = {phi}, libm {ep}");
                    short += usize::from(et.abs() < 0.39 && ep.abs() < 0.39);
                }
            }
        }
        assert!(short > 1000, "the short path was hardly exercised");
        for v in [-1.0f32, 0.0, -0.0] {
            let (theta, phi) = f32::direction_angles(0.3, 0.2, v);
            assert!((f64::from(theta) - 0.3f64.atan2(f64::from(v))).abs() < 1e-6, "θ at vertical {v}");
            assert!((f64::from(phi) - 0.2f64.atan2(0.3f64.hypot(f64::from(v)))).abs() < 1e-6, "φ at vertical {v}");
            let (theta, phi) = f64::direction_angles(0.3, 0.2, f64::from(v));
            assert!((theta - 0.3f64.atan2(f64::from(v))).abs() < 1e-15, "θ at vertical {v}");
            assert!((phi - 0.2f64.atan2(0.3f64.hypot(f64::from(v)))).abs() < 1e-15, "φ at vertical {v}");
        }
        for (f, l, v) in [(f64::NAN, 0.0, 1.0), (0.0, 0.0, f64::NAN)] {
            assert!(f64::direction_angles(f, l, v).0.is_nan());
            #[allow(clippy::cast_possible_truncation)] // NaN stays NaN
            let t = f32::direction_angles(f as f32, l as f32, v as f32);
            assert!(t.0.is_nan());
        }
        assert_eq!(f64::direction_angles(0.0, 0.0, 0.0), (0.0, 0.0));
        assert_eq!(f32::direction_angles(0.0, 0.0, 0.0), (0.0, 0.0));
        assert!(f64::direction_angles(0.0, f64::NAN, 1.0).1.is_nan());
        assert!(f32::direction_angles(0.0, f32::NAN, 1.0).1.is_nan());
    }

    #[test]
    fn nan_stays_nan() {
        let [a, b, c, d] = atan2_lanes_f32([f32::NAN, 0.0, 1.0, f32::NAN], [0.0, f32::NAN, f32::NAN, 1.0]);
        assert!(a.is_nan() && b.is_nan() && c.is_nan() && d.is_nan());
    }
}
