//! The arctangent of y/x (atan2) in f32, computed by safb itself over a
//! fixed-size array of lanes, as [`trig`](crate::trig) does the sine and
//! cosine; and on it the tracking law's two attitude set-points (MODEL.md
//! §6.3), [`tilt_of_thrust_f32`], which sit on the tick's critical path
//! ([`Real::tilt_of_thrust`](crate::Real::tilt_of_thrust); f64 keeps
//! libm's `atan2` and `asin`, which measured faster there than safb's own).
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

/// tan²(π/8), a little under: the fast path of [`tilt_of_thrust_f32`]
/// takes |r| ≤ tan(π/8) compared squared, and the margin keeps a rounded
/// comparison inside the polynomial's range.
const TAN_PI_8_SQUARED: f32 = 0.171_57;

/// atan r = r + r·z·P(z) for |r| ≤ tan(π/8), given z = r² (0 below
/// [`TINY`]): the polynomial of [`atan2_lanes_f32`], with r·z formed
/// beside P so that the chain from z is four operations.
#[inline(always)]
fn atan_reduced(r: f32, z: f32) -> f32 {
    let p01 = -0.333_329_73 + 0.199_784_9 * z;
    let p23 = -0.138_851_05 + 0.080_754_16 * z;
    r + (r * z) * (p01 + (z * z) * p23)
}

/// [`tilt_of_thrust_f32`] for any input: √(forward² + vertical²) scaled
/// by the larger magnitude, so that it neither underflows nor overflows.
#[cold]
#[inline(never)]
fn tilt_general(forward: f32, lateral: f32, vertical: f32) -> (f32, f32) {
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

/// The pitch and roll that point the body's z axis along a thrust vector
/// (forward, lateral, vertical) in the yaw frame, in f32 \[rad\]:
///
/// ```text
/// θ = atan2(forward, vertical)      φ = atan2(lateral, √(forward² + vertical²))
/// ```
///
/// (φ = asin(lateral/|F|), the same angle). Within 2 ulp of libm's f64.
/// Both angles within 22.5° of level with vertical > 0 (a flying
/// vehicle's case) take a short path: θ's ratio and φ's ratio divide side
/// by side, and φ's r² is lateral²/(forward² + vertical²), computed while
/// the square root runs, so the polynomial does not wait for it. Any other
/// input, NaN and ±∞ among them, goes through [`atan2_lanes_f32`].
///
/// ```
/// let (theta, phi) = safb_core::atan::tilt_of_thrust_f32(0.5, -0.3, 6.0);
/// assert!((theta - 0.5f32.atan2(6.0)).abs() < 1e-7);
/// assert!((phi - (-0.3f32).atan2((0.25f32 + 36.0).sqrt())).abs() < 1e-7);
/// ```
#[inline(always)]
#[must_use]
pub fn tilt_of_thrust_f32(forward: f32, lateral: f32, vertical: f32) -> (f32, f32) {
    let (ff, ll, vv) = (forward * forward, lateral * lateral, vertical * vertical);
    let s = ff + vv;
    // s normal and finite: the ratios below neither overflow nor divide by
    // a vanished square. NaN fails every comparison. One branch for all five.
    #[allow(clippy::needless_bitwise_bool)]
    let short = (vertical > 0.0)
        & (f32::MIN_POSITIVE..=f32::MAX).contains(&s)
        & (ff <= TAN_PI_8_SQUARED * vv)
        & (ll <= TAN_PI_8_SQUARED * s);
    if !short {
        return tilt_general(forward, lateral, vertical);
    }
    let tiny_squared = TINY * TINY;
    let r_theta = forward / vertical;
    let z_theta = if ff < tiny_squared * vv { 0.0 } else { r_theta * r_theta };
    let z_phi = if ll < tiny_squared * s { 0.0 } else { ll / s };
    let r_phi = lateral / Real::fsqrt(s);
    (atan_reduced(r_theta, z_theta), atan_reduced(r_phi, z_phi))
}

#[cfg(test)]
mod tests {
    use super::{atan2_lanes_f32, tilt_of_thrust_f32};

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

    /// The short path and the general one against f64 libm, over level
    /// and steep thrusts, both signs, tiny and huge magnitudes.
    #[test]
    fn tilt_within_two_ulp_of_libm() {
        let ulps = |a: f32, b: f64| (f64::from(a) - b).abs() / (f64::from(f32::EPSILON) * b.abs().max(1e-38));
        let mut short = 0;
        for k in -60..=60 {
            for j in -60..=60 {
                for scale in [1e-30f32, 1e-3, 1.0, 6.4, 1e3, 1e30] {
                    let vertical = scale;
                    let (forward, lateral) = (scale * k as f32 / 40.0, scale * j as f32 / 40.0);
                    let (theta, phi) = tilt_of_thrust_f32(forward, lateral, vertical);
                    let (f, l, v) = (f64::from(forward), f64::from(lateral), f64::from(vertical));
                    let (et, ep) = (f.atan2(v), l.atan2(f.hypot(v)));
                    assert!(ulps(theta, et) <= 2.0, "θ({forward}, {lateral}, {vertical}) = {theta}, libm {et}");
                    assert!(ulps(phi, ep) <= 2.0, "φ({forward}, {lateral}, {vertical}) = {phi}, libm {ep}");
                    short += usize::from(et.abs() < 0.39 && ep.abs() < 0.39);
                }
            }
        }
        assert!(short > 1000, "the short path was hardly exercised");
        for v in [-1.0f32, 0.0, -0.0] {
            let (theta, phi) = tilt_of_thrust_f32(0.3, 0.2, v);
            assert!((f64::from(theta) - 0.3f64.atan2(f64::from(v))).abs() < 1e-6, "θ at vertical {v}");
            assert!((f64::from(phi) - 0.2f64.atan2(0.3f64.hypot(f64::from(v)))).abs() < 1e-6, "φ at vertical {v}");
        }
        let (a, b) = tilt_of_thrust_f32(f32::NAN, 0.0, 1.0);
        assert!(a.is_nan() && b.is_nan());
        let (a, b) = tilt_of_thrust_f32(0.0, f32::NAN, 1.0);
        assert!(!a.is_nan() || b.is_nan());
        assert!(tilt_of_thrust_f32(0.0, 0.0, f32::NAN).0.is_nan());
    }

    #[test]
    fn nan_stays_nan() {
        let [a, b, c, d] = atan2_lanes_f32([f32::NAN, 0.0, 1.0, f32::NAN], [0.0, f32::NAN, f32::NAN, 1.0]);
        assert!(a.is_nan() && b.is_nan() && c.is_nan() && d.is_nan());
    }
}
