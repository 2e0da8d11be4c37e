//! The arctangent of y/x (atan2) in f32, computed by safb itself over a
//! fixed-size array of lanes, as [`trig`](crate::trig) does the sine and
//! cosine: the tracking law's two attitude set-points (MODEL.md §6.3) are
//! one call of two lanes, one division and one polynomial for both, instead
//! of `atan2f` then `asinf` on the tick's critical path
//! ([`Real::tilt_of_thrust`](crate::Real::tilt_of_thrust); f64 keeps libm's,
//! which measured faster there).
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
        let p01 = -0.333_329_73 + 0.199_784_9 * z;
        let p23 = -0.138_851_05 + 0.080_754_16 * z;
        let mut a = r + r * (z * (p01 + z * z * p23));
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

#[cfg(test)]
mod tests {
    use super::atan2_lanes_f32;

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

    #[test]
    fn nan_stays_nan() {
        let [a, b, c, d] = atan2_lanes_f32([f32::NAN, 0.0, 1.0, f32::NAN], [0.0, f32::NAN, f32::NAN, 1.0]);
        assert!(a.is_nan() && b.is_nan() && c.is_nan() && d.is_nan());
    }
}
