//! The mixer (MODEL.md §9.2): a wrench (T, τx, τy, τz) to squared rotor
//! speeds through the allocation matrix of any four-rotor geometry, with
//! PX4's order of desaturation, and the per-axis saturation of what the
//! rotors really deliver.

use core::cmp::Ordering;

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::airframe::Airframe;
use crate::real::{at_least, clamped, lit};
use crate::{Error, Real, Saturation};

/// What the rotors get for a commanded wrench, and what they give.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct Mix<T> {
    /// A⁻¹w, the squared speeds that give the wrench exactly (some may be
    /// negative or above Ω²max) \[rad²/s²\].
    pub unclipped: Vector4<T>,
    /// Ω1²…Ω4² commanded, after desaturation and clipping, each in
    /// [Ω²min, Ω²max] \[rad²/s²\].
    pub speeds_squared: Vector4<T>,
    /// The wrench the commanded speeds deliver, A·Ω² (T \[N\], τx, τy, τz \[N·m\]).
    pub wrench: Vector4<T>,
    /// The axes on which the delivered wrench differs from the command
    /// beyond rounding ([`Mixer::mix`]).
    pub saturation: Saturation,
}

/// The allocation matrix of a validated [`Airframe`], its inverse and the
/// rotor limits: turns a wrench w = (T, τx, τy, τz) into squared rotor
/// speeds Ω² (w = A·Ω², MODEL.md §9.2).
///
/// ```
/// use nalgebra::Vector4;
/// use safb_core::{Airframe, Mixer};
/// let mixer = Mixer::new(&Airframe::<f64>::crazyflie())?;
/// let hover = Vector4::new(0.030 * 9.81, 0.0, 0.0, 1e-5);
/// let mix = mixer.mix(&hover);
/// assert!(!mix.saturation.any());
/// assert!((mix.wrench - hover).norm() < 1e-12);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer<T> {
    /// A: rows T, τx, τy, τz; column i = (k_f, k_f r_i,y, −k_f r_i,x, s_i k_m).
    allocation: Matrix4<T>,
    /// A⁻¹.
    inverse: Matrix4<T>,
    /// c = A⁻¹e1, the squared speeds per newton of thrust with no torque
    /// (each > 0 on a validated airframe).
    collective: Vector4<T>,
    /// 1/c_i.
    collective_reciprocal: Vector4<T>,
    /// Ω²min, Ω²max.
    min_speed_squared: T,
    max_speed_squared: T,
    /// m g \[N\].
    weight: T,
    /// s_i.
    spin: Vector4<T>,
    /// Per axis, the difference between the delivered and the commanded
    /// wrench counted as rounding: the relative tolerance times the axis's
    /// full range Σ_i |A_ji| (Ω²max − Ω²min).
    tolerance: Vector4<T>,
}

impl<T: Real> Mixer<T> {
    /// The relative tolerance of [`Mixer::mix`]'s saturation flags, of the
    /// axis's full range: max(1e-9, 128 ε), 1e-9 in f64 and 1.5e-5 in f32.
    #[must_use]
    pub fn relative_tolerance() -> T {
        let coarse = T::default_epsilon() * lit(128.0);
        let fine = lit::<T>(1e-9);
        if coarse > fine {
            coarse
        } else {
            fine
        }
    }

    /// The mixer of an airframe, which it validates ([`Airframe::validate`]).
    pub fn new(airframe: &Airframe<T>) -> Result<Self, Error> {
        let (allocation, inverse) = airframe.checked_allocation()?;
        let (zero, one) = (T::zero(), T::one());
        let collective = inverse * Vector4::new(one, zero, zero, zero);
        let min_speed_squared = airframe.min_rotor_speed * airframe.min_rotor_speed;
        let max_speed_squared = airframe.max_rotor_speed * airframe.max_rotor_speed;
        let span = (max_speed_squared - min_speed_squared) * Self::relative_tolerance();
        let tolerance = allocation.abs() * Vector4::repeat(span);
        let [r1, r2, r3, r4] = &airframe.rotors;
        Ok(Self {
            allocation,
            inverse,
            collective,
            collective_reciprocal: collective.map(|c| one / c),
            min_speed_squared,
            max_speed_squared,
            weight: airframe.mass * airframe.gravity,
            spin: Vector4::new(r1.spin, r2.spin, r3.spin, r4.spin),
            tolerance,
        })
    }

    /// A, the allocation matrix ([`Airframe::allocation`]).
    #[must_use]
    pub fn allocation(&self) -> &Matrix4<T> {
        &self.allocation
    }

    /// A⁻¹.
    #[must_use]
    pub fn inverse(&self) -> &Matrix4<T> {
        &self.inverse
    }

    /// The wrench w = A·Ω² that squared speeds give (T \[N\], τx, τy, τz \[N·m\]).
    #[must_use]
    pub fn wrench_of(&self, speeds_squared: &Vector4<T>) -> Vector4<T> {
        self.allocation * speeds_squared
    }

    /// Ωr = Σ s_i Ω_i of squared speeds (≥ 0) \[rad/s\]: on the paper's plus
    /// frame Ω2 + Ω4 − Ω1 − Ω3.
    #[must_use]
    pub fn residual_speed(&self, speeds_squared: &Vector4<T>) -> T {
        self.spin.iter().zip(speeds_squared.iter()).fold(T::zero(), |sum, (s, w)| sum + *s * w.fsqrt())
    }

    /// Ω²min and Ω²max \[rad²/s²\].
    #[must_use]
    pub fn speed_squared_limits(&self) -> (T, T) {
        (self.min_speed_squared, self.max_speed_squared)
    }

    /// The largest collective thrust with no torque, every rotor at or
    /// below Ω²max: min_i Ω²max/(A⁻¹e1)_i, 4 k_f Ωmax² on a symmetric frame \[N\].
    #[must_use]
    pub fn max_thrust(&self) -> T {
        self.collective_reciprocal.map(|r| self.max_speed_squared * r).min()
    }

    /// The smallest collective thrust with no torque, every rotor at or
    /// above Ω²min \[N\].
    #[must_use]
    pub fn min_thrust(&self) -> T {
        self.collective_reciprocal.map(|r| self.min_speed_squared * r).max()
    }

    /// The torque authority at hover: per body axis, the largest |τ| \[N·m\]
    /// the rotors give in either direction with the collective thrust at
    /// the weight m g, the other torques zero and every rotor in range.
    ///
    /// ```
    /// use safb_core::{Airframe, Mixer};
    /// let mixer = Mixer::new(&Airframe::<f64>::paper())?;
    /// // Plus frame at T/W 2: rotor 4 at Ω²max, rotor 2 at 0, τx = b L Ω²max.
    /// let (_, max) = mixer.speed_squared_limits();
    /// assert!((mixer.torque_authority().x - 3.13e-5 * 0.23 * max).abs() < 1e-12);
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    #[must_use]
    pub fn torque_authority(&self) -> Vector3<T> {
        let zero = T::zero();
        let hover = self.collective * self.weight;
        let authority = |axis: Vector4<T>| {
            let direction = self.inverse * axis;
            hover.iter().zip(direction.iter()).fold(f_max(), |most, (h, d)| {
                let d = d.abs();
                if d > zero {
                    let room = min_of(self.max_speed_squared - *h, *h - self.min_speed_squared);
                    min_of(most, at_least(room, zero) / d)
                } else {
                    most
                }
            })
        };
        let one = T::one();
        Vector3::new(
            authority(Vector4::new(zero, one, zero, zero)),
            authority(Vector4::new(zero, zero, one, zero)),
            authority(Vector4::new(zero, zero, zero, one)),
        )
    }

    /// Squared speeds for a wrench w = (T \[N\], τx, τy, τz \[N·m\]), kept in
    /// [Ω²min, Ω²max] in PX4's order of desaturation: roll and pitch ahead
    /// of the collective thrust, the collective ahead of yaw.
    ///
    /// ```text
    /// A⁻¹w within range        → A⁻¹w, the wrench exactly
    /// otherwise, with c = A⁻¹e1, p = A⁻¹(0, τx, τy, 0), y = A⁻¹(0, 0, 0, τz):
    /// 1. roll, pitch:  k = the largest in [0, 1] with t c + k p in range
    ///                  for some thrust t (1: shift the collective only)
    /// 2. thrust:       t = the thrust nearest T for which t c + k p + f y is
    ///                  in range for some f in [0, 1] (f = 0 included)
    /// 3. yaw:          f = the largest in [0, 1] with t c + k p + f y in range
    /// 4. clip:         each Ω² into [Ω²min, Ω²max] (rounding; NaN → Ω²min)
    /// ```
    ///
    /// So roll and pitch keep their ratio and are scaled down only when no
    /// collective thrust fits them; then the thrust moves only as far as
    /// they need (where k < 1, to the one thrust that fits the most of
    /// them); the yaw torque is cut first. Roll and pitch are fitted
    /// without the yaw, as PX4 does: on a frame whose opposite rotors
    /// mirror each other (every preset) the yaw cannot make room for them,
    /// the k of step 1 is the most of them any Ω² gives and the result is
    /// continuous in w; on a lopsided frame the yaw might have made room.
    /// Unlike PX4's default mixer the thrust may rise as well as fall for
    /// roll and pitch (PX4's air-mode), and it is never lowered to make
    /// room for yaw (PX4's `MC_REDUCE_THRUST` off).
    ///
    /// Axis j is flagged in [`Mix::saturation`] when the delivered
    /// (A·Ω²)_j differs from w_j by more than
    /// [`relative_tolerance`](Self::relative_tolerance) of its full range
    /// Σ_i |A_ji| (Ω²max − Ω²min) (a non-finite w_j is flagged).
    ///
    /// ```
    /// use nalgebra::Vector4;
    /// use safb_core::{Airframe, Mixer};
    /// let mixer = Mixer::new(&Airframe::<f64>::quadx_1kg())?;
    /// let w = Vector4::new(9.81, 0.0, 0.0, 1.0); // yaw five times the authority
    /// let mix = mixer.mix(&w);
    /// assert!(mix.saturation.yaw && !mix.saturation.thrust);
    /// assert!((mix.wrench.x - 9.81).abs() < 1e-9);
    /// assert!((mix.wrench.w - mixer.torque_authority().z).abs() < 1e-9);
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    #[must_use]
    pub fn mix(&self, wrench: &Vector4<T>) -> Mix<T> {
        let unclipped = self.inverse * wrench;
        let speeds_squared = if unclipped.iter().all(|w| self.in_range(*w)) {
            unclipped
        } else {
            self.desaturate(wrench).map(|w| self.clip(w))
        };
        let delivered = self.allocation * speeds_squared;
        let off = |d: T, w: T, tolerance: T| (d - w).abs().partial_cmp(&tolerance).is_none_or(Ordering::is_gt);
        let saturation = Saturation {
            thrust: off(delivered.x, wrench.x, self.tolerance.x),
            roll: off(delivered.y, wrench.y, self.tolerance.y),
            pitch: off(delivered.z, wrench.z, self.tolerance.z),
            yaw: off(delivered.w, wrench.w, self.tolerance.w),
        };
        Mix { unclipped, speeds_squared, wrench: delivered, saturation }
    }

    /// Steps 1–3 of [`Mixer::mix`], before the clip.
    fn desaturate(&self, wrench: &Vector4<T>) -> Vector4<T> {
        let zero = T::zero();
        let roll_pitch = self.inverse * Vector4::new(zero, wrench.y, wrench.z, zero);
        let yaw = self.inverse * Vector4::new(zero, zero, zero, wrench.w);
        let base = scaled(&roll_pitch, self.largest_fraction(&Vector4::zeros(), &roll_pitch));
        let (lowest, highest) = self.thrust_range(&base, &yaw);
        let thrust = clamped(wrench.x, lowest, highest);
        let level = base + self.collective * thrust;
        level + scaled(&yaw, self.yaw_fraction(&level, &yaw))
    }

    fn in_range(&self, w: T) -> bool {
        w >= self.min_speed_squared && w <= self.max_speed_squared
    }

    fn clip(&self, w: T) -> T {
        if self.in_range(w) {
            w
        } else if w > self.max_speed_squared {
            self.max_speed_squared
        } else {
            self.min_speed_squared
        }
    }

    /// In thrust units per rotor, t c + b + f d in range is
    /// lower_i(f) ≤ t ≤ upper_i(f) with lower_i = (Ω²min − b_i)/c_i − f s_i,
    /// upper_i = (Ω²max − b_i)/c_i − f s_i, s_i = d_i/c_i: the bounds at
    /// f = 0 and the slopes s.
    fn thrust_bounds(&self, base: &Vector4<T>, direction: &Vector4<T>) -> [Vector4<T>; 3] {
        let r = &self.collective_reciprocal;
        let lower = (Vector4::repeat(self.min_speed_squared) - base).component_mul(r);
        let upper = (Vector4::repeat(self.max_speed_squared) - base).component_mul(r);
        [lower, upper, direction.component_mul(r)]
    }

    /// The largest f in [0, 1] such that t c + b + f d is in range for some
    /// thrust t: every lower_i(f) ≤ every upper_j(f), i.e.
    /// f (s_j − s_i) ≤ upper_j(0) − lower_i(0) for each pair (0 when b
    /// itself fits nowhere).
    fn largest_fraction(&self, base: &Vector4<T>, direction: &Vector4<T>) -> T {
        let [lower, upper, slope] = self.thrust_bounds(base, direction);
        let mut fraction = T::one();
        for (l, si) in lower.iter().zip(slope.iter()) {
            for (u, sj) in upper.iter().zip(slope.iter()) {
                let rise = *sj - *si;
                if rise > T::zero() {
                    let bound = (*u - *l) / rise;
                    if bound < fraction {
                        fraction = bound;
                    }
                }
            }
        }
        at_least(fraction, T::zero())
    }

    /// The thrusts t for which t c + b + f d is in range for some f in
    /// [0, f_max]: from the least of the lower envelope max_i lower_i(f)
    /// to the most of the upper envelope min_i upper_i(f). Both envelopes
    /// are piecewise linear, so the extremes sit at f = 0, f_max or where
    /// two lines cross.
    fn thrust_range(&self, base: &Vector4<T>, direction: &Vector4<T>) -> (T, T) {
        let most = self.largest_fraction(base, direction);
        let [lower, upper, slope] = self.thrust_bounds(base, direction);
        let lower_envelope = |f: T| lower.iter().zip(slope.iter()).map(|(l, s)| *l - f * *s).fold(f_min(), max_of);
        let upper_envelope = |f: T| upper.iter().zip(slope.iter()).map(|(u, s)| *u - f * *s).fold(f_max(), min_of);
        let mut lowest = lower_envelope(T::zero()).min(lower_envelope(most));
        let mut highest = upper_envelope(T::zero()).max(upper_envelope(most));
        for (i, (si, (li, ui))) in slope.iter().zip(lower.iter().zip(upper.iter())).enumerate() {
            for (sj, (lj, uj)) in slope.iter().zip(lower.iter().zip(upper.iter())).skip(i + 1) {
                let run = *si - *sj;
                if run != T::zero() {
                    let at = |f: T| clamped(f, T::zero(), most);
                    lowest = min_of(lowest, lower_envelope(at((*li - *lj) / run)));
                    highest = max_of(highest, upper_envelope(at((*ui - *uj) / run)));
                }
            }
        }
        (lowest, highest)
    }

    /// The largest f in [0, 1] with b + f d in range on every rotor.
    fn yaw_fraction(&self, base: &Vector4<T>, direction: &Vector4<T>) -> T {
        let zero = T::zero();
        let mut fraction = T::one();
        for (b, d) in base.iter().zip(direction.iter()) {
            let bound = if *d > zero {
                (self.max_speed_squared - *b) / *d
            } else if *d < zero {
                (self.min_speed_squared - *b) / *d
            } else {
                continue;
            };
            if bound < fraction {
                fraction = bound;
            }
        }
        at_least(fraction, zero)
    }
}

/// f·v, and 0 for f = 0 even where v overflowed to ±∞ (an axis cut
/// entirely leaves no NaN behind).
fn scaled<T: Real>(v: &Vector4<T>, f: T) -> Vector4<T> {
    if f > T::zero() {
        v * f
    } else {
        Vector4::zeros()
    }
}

/// −∞, the identity of [`max_of`].
fn f_min<T: Real>() -> T {
    -T::one() / T::zero()
}

/// +∞, the identity of [`min_of`].
fn f_max<T: Real>() -> T {
    T::one() / T::zero()
}

/// The larger of two, `a` when `b` is NaN.
fn max_of<T: Real>(a: T, b: T) -> T {
    if b > a {
        b
    } else {
        a
    }
}

/// The smaller of two, `a` when `b` is NaN.
fn min_of<T: Real>(a: T, b: T) -> T {
    if b < a {
        b
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]

    use super::*;

    /// A lopsided frame, so that c = A⁻¹e1 differs rotor to rotor.
    fn lopsided() -> Mixer<f64> {
        let mut a = Airframe::<f64>::quadx_1kg();
        let rotor = |x: f64, y: f64, spin: f64| crate::Rotor { position: Vector3::new(x, y, 0.0), spin };
        a.rotors =
            [rotor(0.20, 0.15, 1.0), rotor(0.17, -0.19, -1.0), rotor(-0.15, -0.17, 1.0), rotor(-0.18, 0.13, -1.0)];
        a.min_rotor_speed = 150.0;
        Mixer::new(&a).unwrap()
    }

    struct Uniform(u64);
    impl Uniform {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn vector(&mut self, scale: f64) -> Vector4<f64> {
            Vector4::from([0; 4].map(|_| scale * (2.0 * self.next() - 1.0)))
        }
    }

    /// The thrusts t with t c + b + f d in range, computed directly: [max_i, min_i].
    fn interval(m: &Mixer<f64>, b: &Vector4<f64>, d: &Vector4<f64>, f: f64) -> (f64, f64) {
        let (lo, hi) = m.speed_squared_limits();
        let p = b + d * f;
        let lower = (0..4).map(|i| (lo - p[i]) / m.collective[i]).fold(f64::NEG_INFINITY, f64::max);
        let upper = (0..4).map(|i| (hi - p[i]) / m.collective[i]).fold(f64::INFINITY, f64::min);
        (lower, upper)
    }

    /// `largest_fraction` against bisection on the direct feasibility test,
    /// and `thrust_range` against the union of the intervals over a fine
    /// grid of f, for random bases and directions on a lopsided frame.
    #[test]
    fn fraction_and_thrust_range_against_brute_force() {
        let m = lopsided();
        let (_, hi) = m.speed_squared_limits();
        let mut rng = Uniform(3);
        let mut cut = 0;
        for _ in 0..300 {
            let base = m.collective * 8.0 + rng.vector(0.3 * hi);
            let scale = rng.next() * 2.0 * hi;
            let direction = rng.vector(scale);
            let (l0, u0) = interval(&m, &base, &direction, 0.0);
            if l0 > u0 {
                continue; // the base fits at no thrust
            }
            let feasible = |f: f64| {
                let (l, u) = interval(&m, &base, &direction, f);
                l <= u
            };
            let most = if feasible(1.0) {
                1.0
            } else {
                let (mut a, mut b) = (0.0, 1.0);
                for _ in 0..60 {
                    let mid = 0.5 * (a + b);
                    if feasible(mid) {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                cut += 1;
                a
            };
            let got = m.largest_fraction(&base, &direction);
            assert!((got - most).abs() <= 1e-9, "{got} vs {most}");

            let n = 5_000;
            let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..=n {
                let (l, u) = interval(&m, &base, &direction, most * f64::from(k) / f64::from(n));
                lowest = lowest.min(l);
                highest = highest.max(u);
            }
            let (l, u) = m.thrust_range(&base, &direction);
            // The grid misses an extreme by at most a slope times half a step.
            let slack = 1e-9 + direction.amax() / m.collective.min() * most / f64::from(n);
            assert!(l <= lowest + 1e-9 && l >= lowest - slack, "{l} vs {lowest}");
            assert!(u >= highest - 1e-9 && u <= highest + slack, "{u} vs {highest}");
        }
        assert!(cut > 30, "{cut}");
    }
}
