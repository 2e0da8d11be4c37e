//! Single-precision sine and cosine, in `f32` arithmetic only.
//!
//! The `libm` crate's `sinf`/`cosf` (musl's) compute in `f64`, which a
//! single-precision FPU (Cortex-M4F) does in software: slow, and ~5 KiB of
//! code. This is the classic Cephes `sinf`/`cosf` scheme: reduce by
//! multiples of π/2 in three parts (Cody–Waite), then minimax polynomials on
//! [−π/4, π/4]. For |x| ≤ 8192 rad it is within 2 ulp-of-one (≈ 2.4e-7) of
//! the true values (tested against `f64`). Beyond, whole turns come off
//! first; an f32 that large is itself only known to ~|x|·2⁻²⁴ (8192 rad:
//! 5e-4 rad), and the result is within that. NaN and ±∞ give NaN.

/// (sin x, cos x) for `f32`.
///
/// ```
/// let (s, c) = safb_core::sin_cos_f32(0.5);
/// assert!((s - 0.5f64.sin() as f32).abs() < 3e-7 && (c - 0.5f64.cos() as f32).abs() < 3e-7);
/// ```
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    // Beyond 8192 rad: whole turns off first. `%` is fmod, exact, against
    // f32's τ, which is 1.7e-7 short: |x|/τ turns carry |x|·2.8e-8 ≈ half an
    // ulp of x of error, the argument's own precision.
    let x = if x.abs() > 8192.0 { x % core::f32::consts::TAU } else { x };
    // j = nearest integer to x·2/π, |j| ≤ 5216; x·2/π rounds to within an
    // ulp, so y below stays within π/4 plus a few ulps.
    let half = if x < 0.0 { -0.5 } else { 0.5 };
    let j = (x * core::f32::consts::FRAC_2_PI + half) as i32;
    let jf = j as f32;
    // π/2 = P1 + P2 + P3: P1 has 8 significant bits, so j·P1 is exact.
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_513e-4;
    const P3: f32 = 7.549_79e-8;
    let y = ((x - jf * P1) - jf * P2) - jf * P3;
    let z = y * y;
    let sin_y = y + y * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let cos_y = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    match j & 3 {
        0 => (sin_y, cos_y),
        1 => (cos_y, -sin_y),
        2 => (-sin_y, -cos_y),
        _ => (-cos_y, sin_y),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos_f32;

    /// Against f64's sin/cos of the same f32 argument, over [−8192, 8192]:
    /// dense near zero (where the attitude lives), sparse beyond.
    #[test]
    fn within_two_ulps_of_one() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let (s, c) = sin_cos_f32(x);
            let (es, ec) = (f64::from(x).sin(), f64::from(x).cos());
            worst = worst.max((f64::from(s) - es).abs()).max((f64::from(c) - ec).abs());
        };
        for i in -200_000..=200_000 {
            check(i as f32 * 1e-4); // [−20, 20]
        }
        for i in -100_000..=100_000 {
            check(i as f32 * 0.081_92); // [−8192, 8192]
        }
        for x in [0.0, -0.0, 1e-30, -1e-30, core::f32::consts::FRAC_PI_4, core::f32::consts::PI, 8192.0, -8192.0] {
            check(x);
        }
        assert!(worst <= 2.0 * f64::from(f32::EPSILON), "worst error {worst:e}");
    }

    /// Beyond 8192 rad: within 8·|x|·2⁻²⁴ of f64's sin/cos of the same f32.
    #[test]
    fn beyond_the_range_within_the_arguments_own_precision() {
        for x in [8192.5f32, -9000.0, 1e5, -3.3e5, 1e6, 4.2e7, -1e9, 3.4e38, f32::MAX, f32::MIN] {
            let (s, c) = sin_cos_f32(x);
            let (es, ec) = (f64::from(x).sin(), f64::from(x).cos());
            let tolerance = 8.0 * f64::from(x).abs() * f64::from(f32::EPSILON) / 2.0;
            assert!(s.is_finite() && c.is_finite() && s.abs() <= 1.0 + 1e-6 && c.abs() <= 1.0 + 1e-6, "{x}: {s}, {c}");
            if tolerance < 1.0 {
                assert!((f64::from(s) - es).abs() <= tolerance, "sin {x}: {s} vs {es}");
                assert!((f64::from(c) - ec).abs() <= tolerance, "cos {x}: {c} vs {ec}");
            }
        }
    }

    #[test]
    fn non_finite_gives_nan() {
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos_f32(x);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
