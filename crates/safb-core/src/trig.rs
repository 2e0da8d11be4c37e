//! Sine and cosine, computed by safb itself: the model's and the
//! controllers' trigonometry (through [`Real`](crate::Real)) on every
//! platform and with or without `std`, the `f64` kernel for `f64` and the
//! `f32` kernel for `f32`.
//!
//! One kernel per float, in that float's arithmetic only, over a fixed-size
//! array of angles so that the compiler can keep several lanes in one SIMD
//! register (the RK4 stages and the controller need the sines and cosines
//! of three Euler angles at once):
//!
//! 1. fast path, one predictable branch for the whole array: every lane 0
//!    or within [floor, π/4] (an attitude's usual case) goes straight to
//!    the polynomials, with no reduction and no per-lane select; every lane
//!    within π/4 but one below the floor: the same with the tiny-angle
//!    select, still no reduction;
//! 2. otherwise reduce by the nearest multiple j of π/2, with π/2 split in
//!    three parts (Cody–Waite) so that j·(first part) is exact, and swap and
//!    negate by j mod 4 with bit operations;
//! 3. Cephes' minimax polynomials on [−π/4, π/4], evaluated in z² over
//!    pairs of coefficients: half the dependent multiply-adds of Horner's
//!    rule, for a closed loop whose tick is latency-bound.
//!
//! Below the floor (2⁻²⁴⁰ in f64, 2⁻²⁶ in f32) y⁴ times the smallest
//! coefficient would be subnormal, which costs a microcode assist of ~100
//! cycles on x86: such lanes take the general path, where sin y = y and
//! cos y = 1 below a "tiny" bound (the same bits the polynomials give).
//!
//! The results are the same bits on every platform (IEEE arithmetic, no
//! libm call, no fused multiply-add), so a run reproduces exactly on glibc,
//! musl, macOS, Windows and a Cortex-M4F. Accuracy, tested against the
//! platform's `f64` sin/cos: within 2⁻⁵² (f64) and 2⁻²² (f32) in the
//! kernel's range (|x| ≤ 65 536 rad in f64, 8 192 rad in f32). Beyond it
//! whole turns come off first by an exact `fmod` against the float's τ,
//! which adds at most |x|·ε/2 of error: within the precision the argument
//! itself carries. NaN and ±∞ give NaN.

/// (sin x, cos x) for `f64`.
///
/// ```
/// let (s, c) = safb_core::trig::sin_cos_f64(0.5);
/// assert!((s - 0.5f64.sin()).abs() < 3e-16 && (c - 0.5f64.cos()).abs() < 3e-16);
/// ```
#[inline]
#[must_use]
pub fn sin_cos_f64(x: f64) -> (f64, f64) {
    let ([s], [c]) = sin_cos_lanes_f64([x]);
    (s, c)
}

/// (sin x, cos x) for `f32`.
///
/// ```
/// let (s, c) = safb_core::trig::sin_cos_f32(0.5);
/// assert!((s - 0.5f64.sin() as f32).abs() < 3e-7 && (c - 0.5f64.cos() as f32).abs() < 3e-7);
/// ```
#[inline]
#[must_use]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let ([s], [c]) = sin_cos_lanes_f32([x]);
    (s, c)
}

/// c0 + c1·z + c2·z² + … (coefficients lowest first), as a polynomial in z²
/// over the pairs (c0 + c1·z), (c2 + c3·z), …: half the dependent
/// multiply-adds of Horner's rule, for a kernel that sits on the closed
/// loop's critical path twice a tick.
macro_rules! poly {
    ($z:ident, $z2:ident; $c:expr) => { $c };
    ($z:ident, $z2:ident; $c0:expr, $c1:expr) => { $c0 + $c1 * $z };
    ($z:ident, $z2:ident; $c0:expr, $c1:expr, $($rest:expr),+) => {
        ($c0 + $c1 * $z) + $z2 * poly!($z, $z2; $($rest),+)
    };
}

/// Defines the lane-wise kernel of one float: `$lanes` on `[$float; N]`,
/// with the constants of that float's precision.
macro_rules! kernel {
    (
        $(#[$doc:meta])*
        $lanes:ident, $float:ident, $bits:ty,
        range: $range:expr,
        tiny: $tiny:expr,
        floor: $floor:expr,
        magic: $magic:expr,
        rem_tau: $rem_tau:ident,
        pio2: [$p1:expr, $p2:expr, $p3:expr],
        sin: [$($s:expr),+ $(,)?],
        cos: [$($c:expr),+ $(,)?] $(,)?
    ) => {
        $(#[$doc])*
        #[inline(always)]
        pub(crate) fn $lanes<const N: usize>(x: [$float; N]) -> ([$float; N], [$float; N]) {
            /// One lane, |x| ≤ range: out of line (one copy, whatever N)
            /// where flash is small, inlined into `outside` on x86.
            #[cfg_attr(any(target_arch = "x86", target_arch = "x86_64"), inline(always))]
            #[cfg_attr(not(any(target_arch = "x86", target_arch = "x86_64")), inline(never))]
            fn lane(x: $float) -> ($float, $float) {
                // j = round(x·2/π) by the magic-number trick: adding
                // 1.5·2^(p−1) leaves j in the low bits of the significand.
                const MAGIC: $float = $magic;
                const SIGN_SHIFT: u32 = <$bits>::BITS - 1;
                let t = x * core::$float::consts::FRAC_2_PI + MAGIC;
                let j = t - MAGIC;
                let quadrant = t.to_bits() & 3;
                // π/2 = P1 + P2 + P3, P1 short enough that j·P1 is exact.
                let y = ((x - j * $p1) - j * $p2) - j * $p3;
                let (sin_y, cos_y) = near_zero(y);
                // sin x = (sin y, cos y, −sin y, −cos y) by quadrant, and cos x
                // the same shifted by one; select and negate on the bits.
                let swap = (quadrant & 1).wrapping_neg();
                let (sb, cb) = (sin_y.to_bits(), cos_y.to_bits());
                let sin_bits = (sb & !swap) | (cb & swap);
                let cos_bits = (cb & !swap) | (sb & swap);
                let sin_sign = (quadrant >> 1) << SIGN_SHIFT;
                let cos_sign = (((quadrant + 1) >> 1) & 1) << SIGN_SHIFT;
                ($float::from_bits(sin_bits ^ sin_sign), $float::from_bits(cos_bits ^ cos_sign))
            }

            /// |y| ≤ π/4 and y = 0 or |y| ≥ `$floor`: the minimax
            /// polynomials, with no product subnormal.
            #[inline(always)]
            fn polynomials(y: $float) -> ($float, $float) {
                let z = y * y;
                let z2 = z * z;
                let sin_y = y + y * z * poly!(z, z2; $($s),+);
                let cos_y = (1.0 - 0.5 * z) + z2 * poly!(z, z2; $($c),+);
                (sin_y, cos_y)
            }

            /// |y| ≤ π/4. Below `$tiny`, sin y = y and cos y = 1 correctly
            /// rounded (y²/6 and y²/2 are under half an ulp): there the
            /// polynomials run on 0 instead, so that y⁴ never goes
            /// subnormal (a microcode assist of a hundred cycles on x86).
            #[inline(always)]
            fn near_zero(y: $float) -> ($float, $float) {
                let tiny = y.abs() < $tiny;
                let (sin_y, cos_y) = polynomials(if tiny { 0.0 } else { y });
                (if tiny { y } else { sin_y }, cos_y)
            }

            /// An array with a lane beyond π/4: reduced by π/2 (`lane`), and
            /// beyond the range whole turns off first (an exact fmod), NaN
            /// for the non-finite. Out of line: one copy of the reduction
            /// for every call site (a yaw beyond 45° comes here).
            #[cold]
            #[inline(never)]
            fn outside<const N: usize>(x: [$float; N]) -> ([$float; N], [$float; N]) {
                let mut sin = [$float::NAN; N];
                let mut cos = [$float::NAN; N];
                for ((s, c), &v) in sin.iter_mut().zip(cos.iter_mut()).zip(x.iter()) {
                    if v.abs() <= $range {
                        (*s, *c) = lane(v);
                    } else if v.is_finite() {
                        (*s, *c) = lane($rem_tau(v));
                    }
                }
                (sin, cos)
            }

            let mut sin = [0.0; N];
            let mut cos = [0.0; N];
            // Predictable branches, one for the whole array: every lane 0 or
            // within [floor, π/4] (an attitude's usual case: no reduction, no
            // subnormal), every lane within π/4, or the reduction out of
            // line. NaN fails every test.
            let direct = |a: $float| (a <= core::$float::consts::FRAC_PI_4) & ((a >= $floor) | (a == 0.0));
            if x.iter().fold(true, |ok, v| ok & direct(v.abs())) {
                for ((s, c), &v) in sin.iter_mut().zip(cos.iter_mut()).zip(x.iter()) {
                    (*s, *c) = polynomials(v);
                }
            } else if x.iter().fold(true, |ok, v| ok & (v.abs() <= core::$float::consts::FRAC_PI_4)) {
                // Within π/4 with a lane below the floor (a tiny, non-zero
                // angle, e.g. a yaw that rounding keeps off zero): no
                // reduction either (j = 0 makes `lane` exactly this).
                for ((s, c), &v) in sin.iter_mut().zip(cos.iter_mut()).zip(x.iter()) {
                    (*s, *c) = near_zero(v);
                }
            } else if cfg!(any(target_arch = "x86", target_arch = "x86_64"))
                && x.iter().fold(true, |ok, v| ok & (v.abs() <= $range))
            {
                // On x86 the reduction inlines too (flash is no concern there).
                for ((s, c), &v) in sin.iter_mut().zip(cos.iter_mut()).zip(x.iter()) {
                    (*s, *c) = lane(v);
                }
            } else {
                return outside(x);
            }
            (sin, cos)
        }
    };
}

kernel! {
    /// (sin, cos) of each lane, `f64` (Cephes `sin`/`cos`, fdlibm's split of π/2).
    sin_cos_lanes_f64, f64, u64,
    // |j| ≤ 41 722 < 2^16 and P1 has 33 significant bits: j·P1 is exact.
    range: 65_536.0,
    tiny: 7.450_580_596_923_828e-9, // 2^-27
    // y ≥ 2^-240: y⁴·c ≥ 2^-960·2^-29 for the smallest coefficient, normal.
    floor: 5.659_799_424_266_695e-73,
    magic: 6_755_399_441_055_744.0, // 1.5·2^52
    rem_tau: rem_tau_f64,
    pio2: [1.570_796_326_734_125_6, 6.077_100_506_303_966e-11, 2.022_266_248_711_166_5e-21],
    sin: [
        -1.666_666_666_666_663e-1,
        8.333_333_333_322_119e-3,
        -1.984_126_982_958_954e-4,
        2.755_731_362_138_572e-6,
        -2.505_074_776_285_780_7e-8,
        1.589_623_015_765_465_7e-10,
    ],
    cos: [
        4.166_666_666_666_659_3e-2,
        -1.388_888_888_887_305_6e-3,
        2.480_158_728_885_170_5e-5,
        -2.755_731_417_929_674e-7,
        2.087_570_084_197_473e-9,
        -1.135_853_652_138_768_2e-11,
    ],
}

kernel! {
    /// (sin, cos) of each lane, `f32` (Cephes `sinf`/`cosf`).
    sin_cos_lanes_f32, f32, u32,
    // |j| ≤ 5 216 < 2^13 and P1 has 8 significant bits: j·P1 is exact.
    range: 8_192.0,
    tiny: 1.220_703_1e-4, // 2^-13
    // y ≥ 2^-26: y⁴·c ≥ 2^-104·2^-16 for the smallest coefficient, normal.
    floor: 1.490_116_1e-8,
    magic: 12_582_912.0, // 1.5·2^23
    rem_tau: rem_tau_f32,
    pio2: [1.570_312_5, 4.837_513e-4, 7.549_79e-8],
    sin: [-1.666_665_5e-1, 8.332_161e-3, -1.951_529_6e-4],
    cos: [4.166_664_6e-2, -1.388_731_6e-3, 2.443_315_7e-5],
}

/// x mod τ (τ the float nearest 2π), exactly: the bits of `x % TAU`, by
/// binary long division of the significands, for |x| ≥ τ. With no `fmod`
/// call, whose software routine is larger than the whole controller on a
/// Cortex-M4F.
macro_rules! rem_tau {
    ($name:ident, $float:ident, $bits:ident) => {
        #[cold]
        #[inline(never)]
        fn $name(x: $float) -> $float {
            const FRACTION_BITS: u32 = $float::MANTISSA_DIGITS - 1;
            const IMPLICIT: $bits = 1 << FRACTION_BITS;
            const TAU: $float = core::$float::consts::TAU;
            let significand = |bits: $bits| (bits & (IMPLICIT - 1)) | IMPLICIT;
            let (xb, tb) = (x.abs().to_bits(), TAU.to_bits());
            let divisor = significand(tb);
            // |x| = m·2^e, τ = divisor·2^e_τ with e ≥ e_τ: the remainder of
            // m·2^(e − e_τ) by divisor, one bit at a time.
            let mut r = significand(xb);
            if r >= divisor {
                r -= divisor;
            }
            for _ in 0..(xb >> FRACTION_BITS).saturating_sub(tb >> FRACTION_BITS) {
                r <<= 1;
                if r >= divisor {
                    r -= divisor;
                }
            }
            // r < divisor < 2^(FRACTION_BITS + 1): exact as a float, and so is
            // its product with τ/divisor, a power of two.
            (r as $float * (TAU / divisor as $float)).copysign(x)
        }
    };
}

rem_tau!(rem_tau_f64, f64, u64);
rem_tau!(rem_tau_f32, f32, u32);

/// The largest step |δ| \[rad\] the small-angle series take: 2⁻⁵. An RK4
/// stage at 1 kHz moves an angle by at most dt·|rate|, so below 31 rad/s
/// every stage of the model's step takes them.
pub const SMALL_ANGLE: f64 = 0.031_25;

/// Below this |δ| (2⁻¹³) the f32 series give sin δ = δ and cos δ = 1,
/// correctly rounded.
pub(crate) const SMALL_TINY_F32: f32 = 1.220_703_1e-4;

/// The f32 series' one coefficient each: sin δ = δ + δ³·(−1/6), cos δ =
/// (1 − δ²/2) + δ⁴·(1/24) (also `model/lanes.rs`'s).
pub(crate) const SMALL_SIN_F32: f32 = -1.0 / 6.0;
pub(crate) const SMALL_COS_F32: f32 = 1.0 / 24.0;

/// (sin δ, cos δ) for |δ| ≤ 2⁻⁵ by truncated Taylor series whose first
/// dropped term is under a tenth of an ulp of the result, all lanes or
/// none (`None` when a lane is larger, or NaN). Below `tiny`, sin δ = δ
/// and cos δ = 1 correctly rounded, and on x86 the series run on 0
/// instead, so that δ⁴ never goes subnormal (a microcode assist of a
/// hundred cycles there, as in the kernel above; the Cortex-M4F's FPU
/// takes subnormals at full speed).
macro_rules! small_kernel {
    (
        $(#[$doc:meta])* $name:ident, $float:ident, tiny: $tiny:expr,
        sin: [$($s:expr),+], cos: [$($c:expr),+] $(,)?
    ) => {
        $(#[$doc])*
        #[inline(always)]
        pub(crate) fn $name<const N: usize>(delta: [$float; N]) -> Option<([$float; N], [$float; N])> {
            #[allow(clippy::cast_possible_truncation)] // 2^-5, exact in either float
            const BOUND: $float = SMALL_ANGLE as $float;
            if !delta.iter().fold(true, |ok, d| ok & (d.abs() <= BOUND)) {
                return None;
            }
            let mut sin = [0.0; N];
            let mut cos = [0.0; N];
            for ((s, c), &d) in sin.iter_mut().zip(cos.iter_mut()).zip(delta.iter()) {
                // The same bits either way (below `tiny` the series round to
                // δ and 1): the select only spares x86 its subnormal assists.
                let tiny = cfg!(any(target_arch = "x86", target_arch = "x86_64")) && d.abs() < $tiny;
                let y = if tiny { 0.0 } else { d };
                let z = y * y;
                let z2 = z * z;
                let sin_y = y + y * z * poly!(z, z2; $($s),+);
                *s = if tiny { d } else { sin_y };
                *c = (1.0 - 0.5 * z) + z2 * poly!(z, z2; $($c),+);
            }
            Some((sin, cos))
        }
    };
}

small_kernel! {
    /// Small-angle (sin, cos), `f64`: sin to δ⁷, cos to δ⁶ (dropped:
    /// δ⁹/9! and δ⁸/8!, under 2.5·10⁻¹⁷ at 2⁻⁵).
    small_sin_cos_lanes_f64, f64, tiny: 7.450_580_596_923_828e-9, // 2^-27
    sin: [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0],
    cos: [1.0 / 24.0, -1.0 / 720.0],
}

small_kernel! {
    /// Small-angle (sin, cos), `f32`: sin to δ³, cos to δ⁴ (dropped:
    /// δ⁵/5! and δ⁶/6!, under 10⁻⁸ at 2⁻⁵).
    small_sin_cos_lanes_f32, f32, tiny: SMALL_TINY_F32,
    sin: [SMALL_SIN_F32],
    cos: [SMALL_COS_F32],
}

#[cfg(test)]
mod tests {
    use super::{
        sin_cos_f32, sin_cos_f64, sin_cos_lanes_f32, sin_cos_lanes_f64, small_sin_cos_lanes_f32,
        small_sin_cos_lanes_f64, SMALL_ANGLE,
    };

    /// The long division gives `%`'s bits, f32 and f64, from τ to the
    /// largest finite, both signs.
    #[test]
    fn rem_tau_is_fmod() {
        let mut x = core::f64::consts::TAU;
        while x.is_finite() {
            for v in [x, x * 1.000_123_7, -x * 1.618_034].into_iter().filter(|v| v.is_finite()) {
                assert_eq!(super::rem_tau_f64(v).to_bits(), (v % core::f64::consts::TAU).to_bits(), "{v}");
                #[allow(clippy::cast_possible_truncation)] // the f32 nearest v
                let w = v as f32;
                if w.is_finite() && w.abs() >= core::f32::consts::TAU {
                    assert_eq!(super::rem_tau_f32(w).to_bits(), (w % core::f32::consts::TAU).to_bits(), "{w}");
                }
            }
            x *= 1.37;
        }
        assert_eq!(super::rem_tau_f64(f64::MAX).to_bits(), (f64::MAX % core::f64::consts::TAU).to_bits());
        assert_eq!(super::rem_tau_f32(f32::MAX).to_bits(), (f32::MAX % core::f32::consts::TAU).to_bits());
    }

    /// The small-angle series against f64's sin/cos over [−2⁻⁵, 2⁻⁵]:
    /// within an ulp of the result (f64), within 2⁻²³ (f32); refused
    /// beyond the bound and for NaN.
    #[test]
    fn small_angle_series_within_an_ulp() {
        let n = 200_000;
        for i in -n..=n {
            let d = SMALL_ANGLE * f64::from(i) / f64::from(n);
            let r64 = small_sin_cos_lanes_f64([d]);
            assert!(r64.is_some(), "{d} refused");
            let Some(([s], [c])) = r64 else { continue };
            assert!((s - d.sin()).abs() <= f64::EPSILON * d.abs(), "sin {d}");
            assert!((c - d.cos()).abs() <= f64::EPSILON / 2.0, "cos {d}");
            #[allow(clippy::cast_possible_truncation)] // the f32 nearest d
            let d32 = d as f32;
            let r32 = small_sin_cos_lanes_f32([d32]);
            assert!(r32.is_some(), "{d32} refused");
            let Some(([s], [c])) = r32 else { continue };
            let exact = f64::from(d32);
            assert!((f64::from(s) - exact.sin()).abs() <= f64::from(f32::EPSILON) * exact.abs(), "sin {d32}");
            assert!((f64::from(c) - exact.cos()).abs() <= f64::from(f32::EPSILON) / 2.0, "cos {d32}");
        }
        let beyond = SMALL_ANGLE * (1.0 + f64::EPSILON);
        assert!(small_sin_cos_lanes_f64([0.0, beyond]).is_none());
        assert!(small_sin_cos_lanes_f64([0.0, f64::NAN]).is_none());
        assert!(small_sin_cos_lanes_f32([0.0, f32::NAN]).is_none());
    }

    /// The largest |error| of `f` against f64's sin/cos over `xs`.
    fn worst(xs: impl Iterator<Item = f64>, f: impl Fn(f64) -> (f64, f64)) -> f64 {
        xs.map(|x| {
            let (s, c) = f(x);
            (s - x.sin()).abs().max((c - x.cos()).abs())
        })
        .fold(0.0, f64::max)
    }

    /// Dense near zero (where the attitude lives), sparse to the range's edge.
    fn grid(range: f64) -> impl Iterator<Item = f64> {
        let dense = (-200_000..=200_000).map(|i| f64::from(i) * 1e-4); // [−20, 20]
        let sparse = (-100_000..=100_000).map(move |i| f64::from(i) * range * 1e-5);
        let special = [0.0, -0.0, 1e-300, -1e-30, core::f64::consts::FRAC_PI_4, core::f64::consts::PI, range, -range];
        dense.chain(sparse).chain(special)
    }

    #[test]
    fn f64_within_one_ulp_of_one() {
        let e = worst(grid(65_536.0), sin_cos_f64);
        assert!(e <= f64::EPSILON, "worst error {e:e}");
    }

    #[test]
    fn f32_within_two_ulps_of_one() {
        let f = |x: f64| {
            #[allow(clippy::cast_possible_truncation)] // the f32 nearest x
            let (s, c) = sin_cos_f32(x as f32);
            (f64::from(s), f64::from(c))
        };
        // Against f64's sin/cos of the same f32 argument.
        #[allow(clippy::cast_possible_truncation)] // the f32 nearest x
        let e = worst(grid(8_192.0).map(|x| f64::from(x as f32)), f);
        assert!(e <= 2.0 * f64::from(f32::EPSILON), "worst error {e:e}");
    }

    /// Small arguments keep their relative accuracy (sin x ≈ x, no reduction).
    #[test]
    fn tiny_arguments_are_exact() {
        for x in [1e-300, -1e-200, 1e-12, -3e-9, 5e-324] {
            assert_eq!(sin_cos_f64(x), (x, 1.0));
        }
        for x in [1e-30f32, -1e-20, 1e-6, 1e-45] {
            assert_eq!(sin_cos_f32(x), (x, 1.0));
        }
    }

    /// Beyond the range: within the argument's own precision, |x|·ε.
    #[test]
    fn beyond_the_range_within_the_arguments_own_precision() {
        for x in [65_536.5, -1e5, 3.3e7, -1e9, 1e15, 1e300, f64::MAX, f64::MIN] {
            let (s, c) = sin_cos_f64(x);
            assert!(s.abs() <= 1.0 && c.abs() <= 1.0, "{x}: {s}, {c}");
            let tolerance = 4.0 * x.abs() * f64::EPSILON;
            if tolerance < 1.0 {
                assert!((s - x.sin()).abs() <= tolerance && (c - x.cos()).abs() <= tolerance, "{x}: {s}, {c}");
            }
        }
        for x in [8192.5f32, -9000.0, 1e5, -3.3e5, 1e6, 4.2e7, -1e9, 3.4e38, f32::MAX, f32::MIN] {
            let (s, c) = sin_cos_f32(x);
            let (es, ec) = (f64::from(x).sin(), f64::from(x).cos());
            assert!(s.abs() <= 1.0 + 1e-6 && c.abs() <= 1.0 + 1e-6, "{x}: {s}, {c}");
            let tolerance = 8.0 * f64::from(x).abs() * f64::from(f32::EPSILON);
            if tolerance < 1.0 {
                assert!((f64::from(s) - es).abs() <= tolerance && (f64::from(c) - ec).abs() <= tolerance, "{x}");
            }
        }
    }

    #[test]
    fn non_finite_gives_nan() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos_f64(x);
            assert!(s.is_nan() && c.is_nan());
        }
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos_f32(x);
            assert!(s.is_nan() && c.is_nan());
        }
    }

    /// From the floor up, the polynomials give the bits the tiny-angle
    /// branch gives (y and 1 below `tiny`): which branch a lane takes
    /// depends on its neighbours, its result must not.
    #[test]
    fn branches_agree_above_the_floor() {
        // (kernel, its floor, a neighbour below the floor, up to where)
        macro_rules! agree {
            ($lanes:ident, $floor:expr, $below:expr, $to:expr) => {
                let mut y = $floor;
                while y < $to {
                    for v in [y, -y] {
                        let (direct, general) = ($lanes([v, 0.0]), $lanes([v, $below]));
                        assert_eq!(direct.0[0].to_bits(), general.0[0].to_bits(), "sin {v}");
                        assert_eq!(direct.1[0].to_bits(), general.1[0].to_bits(), "cos {v}");
                    }
                    y *= 1.113;
                }
            };
        }
        agree!(sin_cos_lanes_f64, 5.659_799_424_266_695e-73, 1e-300, 1e-3); // 2^-240
        agree!(sin_cos_lanes_f32, 1.490_116_1e-8f32, 1e-30, 1e-2); // 2^-26
    }

    /// A lane's result does not depend on its neighbours, in range or not.
    #[test]
    fn lanes_are_independent() {
        // Each array takes a different path: fast; general (a lane beyond
        // π/4, or below the floor); out of range.
        for x in [[0.3, -0.2, 0.0], [0.3, 2.5, -0.7], [0.3, 1e-300, -0.2], [0.3, -1e6, 1e-9], [f64::NAN, 0.1, -7.0]] {
            let (s, c) = sin_cos_lanes_f64(x);
            for ((&v, &s), &c) in x.iter().zip(&s).zip(&c) {
                let (es, ec) = sin_cos_f64(v);
                assert!(s.to_bits() == es.to_bits() && c.to_bits() == ec.to_bits(), "{v} in {x:?}");
            }
        }
        for x in
            [[0.3f32, -0.2, 0.0], [0.3, 2.5, -0.7], [0.3, 1e-12, -0.2], [0.3, -1e6, 1e-9], [f32::INFINITY, 0.1, -7.0]]
        {
            let (s, c) = sin_cos_lanes_f32(x);
            for ((&v, &s), &c) in x.iter().zip(&s).zip(&c) {
                let (es, ec) = sin_cos_f32(v);
                assert!(s.to_bits() == es.to_bits() && c.to_bits() == ec.to_bits(), "{v} in {x:?}");
            }
        }
    }
}
