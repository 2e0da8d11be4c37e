//! One channel of the adaptive backstepping law (MODEL.md §6.1), of which
//! the paper's law (§4) is the special case c1 = kI = ks = 0.

use nalgebra::SVector;

use crate::channel::Channel;
use crate::error::Error;
use crate::real::{all_finite, clamped, lit, to_f64};
use crate::Real;

/// What one channel is asked to follow: q_d and its first two derivatives.
/// The paper's law regulates to a constant set-point (derivatives zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Desired<T> {
    /// q_d, the desired value [rad or m].
    pub value: T,
    /// q̇_d [rad/s or m/s].
    pub rate: T,
    /// q̈_d [rad/s² or m/s²].
    pub accel: T,
}

impl<T: Real> Desired<T> {
    /// A constant set-point (q̇_d = q̈_d = 0).
    pub fn constant(value: T) -> Self {
        Self { value, rate: T::zero(), accel: T::zero() }
    }
}

/// The gains of one channel's law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChannelGains<T> {
    /// c1: the first backstepping step, α = −c1 e1 (0 in the paper's law).
    pub position: T,
    /// c2: the rate (sliding-surface) gain.
    pub rate: T,
    /// kI: integral gain (0 in the paper's law).
    pub integral: T,
    /// ks: boundary-layer sliding gain (0 in the paper's law).
    pub sliding: T,
    /// 1/ε, the inverse of the boundary-layer width ε (> 0).
    pub boundary_layer_inverse: T,
}

/// The part of a channel's computation that its adaptation reuses: the
/// errors and the regressor at the tick, so the update is driven by exactly
/// what the command was computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChannelCommand<T: Real, const N: usize> {
    /// u, the channel's command (U1, U2, U3 or U4).
    pub u: T,
    /// e1 = q − q_d.
    pub e1: T,
    /// e2 = q̇ − α, the sliding surface (q̇ in the paper's law).
    pub e2: T,
    /// Y, the regressor.
    pub regressor: SVector<T, N>,
}

/// The part of a [`ChannelLaw`] an adaptation step changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AdaptiveState<T: Real, const N: usize> {
    b_hat: T,
    theta_hat: SVector<T, N>,
    xi: T,
    carry: Carry<T, N>,
    e2_filtered: T,
    last_step: ChannelStatus,
    /// Whether the step moved the dead zone's filter or the status: the
    /// paper's gradient law does not (unless frozen), and skips their writes.
    moved_status: bool,
}

impl<T: Real, const N: usize> AdaptiveState<T, N> {
    /// b̂ + Σθ̂ + ξ + the dead zone's filter: finite only if each of them is
    /// (an inf or a NaN carries through a sum), so one test clears a step.
    /// A sum that overflows from finite terms sends the caller to
    /// [`is_finite`](Self::is_finite), which decides.
    #[inline(always)]
    pub fn sum(&self) -> T {
        self.theta_hat.iter().fold(self.b_hat + self.xi + self.e2_filtered, |a, &b| a + b)
    }

    /// Whether b̂, θ̂, ξ and the dead zone's filter are all finite.
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        let theta: [T; N] = self.theta_hat.into();
        all_finite([self.b_hat, self.xi, self.e2_filtered]) & all_finite(theta)
    }
}

/// One channel `q̈ = b·g·u + θᵀY` with estimates b̂, θ̂ and integral state ξ,
/// where g is a known input gain (cos φ cos θ for altitude, 1 otherwise):
///
/// ```text
/// e1 = q − q_d            α  = q̇_d − c1 e1 − kI ξ        e2 = q̇ − α
/// α' = q̈_d − c1 (q̇ − q̇_d) − kI e1
/// v  = α' − e1 − c2 e2 − ks sat(e2/ε)
/// u  = (v − θ̂ᵀY) / (b̂ g)
/// θ̂' = Γ Y e2    b̂' = γb g u e2    ξ' = e1
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChannelLaw<T: Real, const N: usize> {
    pub channel: Channel,
    /// Fixed at construction (the `regulator` flag is derived from them).
    gains: ChannelGains<T>,
    /// γb, the adaptation gain of b̂.
    pub gamma_b: T,
    /// Γ (diagonal), the adaptation gains of θ̂.
    pub gamma: SVector<T, N>,
    /// b̂, the control-effectiveness estimate.
    pub b_hat: T,
    /// θ̂, the estimates of the regressor's parameters.
    pub theta_hat: SVector<T, N>,
    /// ξ, the integral of e1.
    pub xi: T,
    /// The low-order parts of b̂, θ̂, ξ lost to rounding (compensated sums).
    pub carry: Carry<T, N>,
    /// The safeguards of MODEL.md §6.2 (all off in the paper's law).
    pub robust: Robust<T, N>,
    /// e2 through the dead zone's low-pass ([`Robust::zone_filter`]).
    pub e2_filtered: T,
    /// Whether any safeguard is on (derived from `robust` at construction):
    /// without, the adaptation takes the paper's plain gradient path.
    guarded: bool,
    /// What the last adaptation step did (`on_bound` is not kept: see
    /// [`status`](Self::status)).
    last_step: ChannelStatus,
    reference: Desired<T>,
    /// The paper's regulator: c1 = kI = ks = 0 and q̇_d = q̈_d = 0. Then
    /// α = α' = +0, e2 = q̇ and v = (0 − e1) − c2 q̇: the general law's bits
    /// in fewer operations (derived by `set_reference`, its one writer outside tests).
    regulator: bool,
}

/// The safeguards of MODEL.md §6.2 on one channel's adaptation:
///
/// ```text
/// θ̂' = Proj( Γ Y e2 · [|e2| ≥ e2₀] − σ (θ̂ − θ̂₀) )      b̂' likewise
/// ```
///
/// with Proj zeroing a component's rate when its estimate sits on a bound
/// and would leave it, and the estimate clamped into its bounds after each
/// step. [`Robust::off`] is the paper's law: no dead zone, no leakage,
/// unbounded estimates (the same bits as the plain gradient law).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Robust<T: Real, const N: usize> {
    /// e2₀: no gradient update while |e2| < e2₀ (0: none).
    pub dead_zone: T,
    /// σ \[1/s\]: leakage toward the nominal values, inside the zone too (0: none).
    pub sigma: T,
    /// b̂₀, the nominal value b̂ leaks toward.
    pub b_nominal: T,
    /// θ̂₀, the nominal values θ̂ leaks toward.
    pub theta_nominal: SVector<T, N>,
    /// The bounds of b̂ (both > 0 where the law divides by b̂).
    pub b_bounds: (T, T),
    /// The lower bounds of θ̂.
    pub theta_lower: SVector<T, N>,
    /// The upper bounds of θ̂.
    pub theta_upper: SVector<T, N>,
    /// dt/τ_f: the dead zone tests a first-order low-pass of e2 of time
    /// constant τ_f instead of e2 itself (0: e2 itself). Averaged, e2's
    /// noise is √(dt/2τ_f) of its own, so the zone can be that much
    /// narrower and the errors it leaves that much smaller.
    pub zone_filter: T,
    /// Whether the leakage acts outside the dead zone too (`false`: only
    /// inside it, so that a parameter error is carried by the estimates
    /// rather than pulled back to nominal while the error is large).
    pub leak_outside_zone: bool,
}

impl<T: Real, const N: usize> Robust<T, N> {
    /// Whether any safeguard acts: a dead zone, leakage, or a finite bound.
    pub fn is_on(&self) -> bool {
        let bounded = |v: T| v.is_finite();
        self.dead_zone > T::zero()
            || self.sigma > T::zero()
            || bounded(self.b_bounds.0)
            || bounded(self.b_bounds.1)
            || self.theta_lower.iter().chain(self.theta_upper.iter()).any(|&v| bounded(v))
    }

    /// No safeguard: the paper's gradient law.
    pub fn off() -> Self {
        let inf = T::max_value().unwrap_or_else(T::one) * lit(2.0);
        Self {
            dead_zone: T::zero(),
            sigma: T::zero(),
            b_nominal: T::zero(),
            theta_nominal: SVector::zeros(),
            b_bounds: (-inf, inf),
            theta_lower: SVector::repeat(-inf),
            theta_upper: SVector::repeat(inf),
            zone_filter: T::zero(),
            leak_outside_zone: true,
        }
    }
}

/// What a channel's last adaptation step did (for diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ChannelStatus {
    /// The channel saturated: estimates and integral state were frozen.
    pub frozen: bool,
    /// An estimate sits on one of its projection bounds.
    pub on_bound: bool,
    /// |e2| < e2₀: inside the dead zone (no gradient update, leakage only).
    pub in_dead_zone: bool,
}

/// `value` clamped into its bounds.
///
/// This is MODEL.md §6.2's projection for an Euler step: from an estimate
/// inside its bounds, zeroing a rate that would take it out of a bound it
/// sits on and then clamping gives the same value as clamping alone (the
/// zeroed step would have been clamped back to that bound), so the zeroing
/// is not done separately. A compensated sum's carry (less than half an ulp)
/// is kept through a clamp: the next step's clamp absorbs it.
#[inline(always)]
fn clamp_into<T: Real>(value: &mut T, (lower, upper): (T, T)) {
    *value = clamped(*value, lower, upper);
}

/// The rounding carried by the compensated (Kahan) sums of the estimates.
///
/// With the paper's γ = 0.01 at dt = 1 ms an adaptation step is
/// γ·dt·(driver) ~ 1e-8, below half an f32 ulp of φ̂9 = 9.81 (4.8e-7): a
/// plain `+=` would drop every step and freeze the f32 estimates. The
/// carry keeps what rounding removed and feeds it back on the next step.
/// Used for f32-like precision only (see `compensated`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Carry<T: Real, const N: usize> {
    pub b_hat: T,
    pub theta_hat: SVector<T, N>,
    pub xi: T,
}

impl<T: Real, const N: usize> Carry<T, N> {
    pub fn zero() -> Self {
        Self { b_hat: T::zero(), theta_hat: SVector::zeros(), xi: T::zero() }
    }
}

/// Whether the estimates need compensated sums: for a float of f32's
/// precision (ε ≈ 1.2e-7), where an adaptation step can fall below half an
/// ulp of the estimate. In f64 (ε ≈ 2.2e-16) the same step is ~10⁷ ulps and
/// plain addition loses at most half an ulp a step (≈ 1e-11 on φ̂9 over 10⁴
/// steps); the check folds to a constant.
#[inline(always)]
fn compensated<T: Real>() -> bool {
    T::default_epsilon() > crate::real::lit(1e-10)
}

/// `sum += inc`; compensated where [`compensated`] says so, with `carry`
/// holding the rounding error of the sum (it stays zero otherwise).
#[inline(always)]
fn accumulate<T: Real>(sum: &mut T, carry: &mut T, inc: T) {
    if !compensated::<T>() {
        *sum += inc;
        return;
    }
    let y = inc - *carry;
    let t = *sum + y;
    *carry = (t - *sum) - y;
    *sum = t;
}

impl<T: Real, const N: usize> ChannelLaw<T, N> {
    /// Replaces the estimates, dropping the rounding carried for the old ones.
    pub fn set_estimates(&mut self, b_hat: T, theta_hat: SVector<T, N>) {
        self.b_hat = b_hat;
        self.theta_hat = theta_hat;
        self.carry.b_hat = T::zero();
        self.carry.theta_hat = SVector::zeros();
    }

    /// The paper's law on one channel: rate gain c, no position step, no
    /// integral, no sliding term, a constant set-point.
    pub fn paper(
        channel: Channel,
        rate: T,
        gamma_b: T,
        gamma: SVector<T, N>,
        b_hat: T,
        theta_hat: SVector<T, N>,
        setpoint: T,
    ) -> Self {
        let zero = T::zero();
        let mut law = Self {
            channel,
            gains: ChannelGains {
                position: zero,
                rate,
                integral: zero,
                sliding: zero,
                boundary_layer_inverse: T::one(),
            },
            gamma_b,
            gamma,
            b_hat,
            theta_hat,
            xi: zero,
            carry: Carry::zero(),
            e2_filtered: zero,
            robust: Robust::off(),
            guarded: false,
            last_step: ChannelStatus::default(),
            reference: Desired::constant(setpoint),
            regulator: false,
        };
        law.set_reference(Desired::constant(setpoint));
        law
    }

    /// The general law of MODEL.md §6.1 with the safeguards of §6.2.
    pub fn new(
        channel: Channel,
        gains: ChannelGains<T>,
        gamma_b: T,
        gamma: SVector<T, N>,
        robust: Robust<T, N>,
    ) -> Self {
        let mut law = Self {
            channel,
            gains,
            gamma_b,
            gamma,
            b_hat: robust.b_nominal,
            theta_hat: robust.theta_nominal,
            xi: T::zero(),
            carry: Carry::zero(),
            e2_filtered: T::zero(),
            guarded: robust.is_on(),
            robust,
            last_step: ChannelStatus::default(),
            reference: Desired::constant(T::zero()),
            regulator: false,
        };
        law.set_reference(Desired::constant(T::zero()));
        law
    }

    /// What the last adaptation step did, and whether an estimate sits on
    /// one of its bounds now (read from the estimates, not kept per tick).
    pub fn status(&self) -> ChannelStatus {
        let r = &self.robust;
        // A parameter pinned by equal bounds (Jr = 0 makes Jr/Ix's [0, 0]) is not "on a bound".
        let on = |v: T, (lower, upper): (T, T)| lower < upper && (v >= upper || v <= lower);
        let on_bound = self.guarded
            && (on(self.b_hat, r.b_bounds)
                || self
                    .theta_hat
                    .iter()
                    .zip(r.theta_lower.iter().zip(r.theta_upper.iter()))
                    .any(|(&v, (&lower, &upper))| on(v, (lower, upper))));
        ChannelStatus { on_bound, ..self.last_step }
    }

    /// The reference q_d, q̇_d, q̈_d.
    pub fn reference(&self) -> &Desired<T> {
        &self.reference
    }

    /// Replaces the reference.
    pub fn set_reference(&mut self, reference: Desired<T>) {
        let g = &self.gains;
        let zero = T::zero();
        self.regulator = g.position == zero
            && g.integral == zero
            && g.sliding == zero
            && reference.rate == zero
            && reference.accel == zero;
        self.reference = reference;
    }

    /// e1 and e2 at (q, q̇) against the reference `r`.
    #[inline]
    pub fn errors_to(&self, r: &Desired<T>, q: T, q_dot: T) -> (T, T) {
        let g = &self.gains;
        let e1 = q - r.value;
        let alpha = r.rate - g.position * e1 - g.integral * self.xi;
        (e1, q_dot - alpha)
    }

    /// `true` when the command u (from [`law`](Self::law)) is usable: b̂
    /// finite and positive, u finite. Branch-free, so a caller can fold every
    /// channel's check into one test.
    #[inline(always)]
    pub fn usable(&self, u: T) -> bool {
        (self.b_hat > T::zero()) & all_finite([self.b_hat, u])
    }

    /// Why u is not [`usable`](Self::usable), in the order of the law's
    /// guards: the effectiveness estimate first (a finite command, 0, is
    /// still unusable), then the command.
    pub fn check(&self, u: T) -> Result<(), Error> {
        if !self.usable(T::zero()) {
            return Err(Error::InvalidEffectiveness { channel: self.channel, value: to_f64(self.b_hat) });
        }
        if !self.usable(u) {
            return Err(Error::NonFiniteCommand { channel: self.channel });
        }
        Ok(())
    }

    /// The command u from (q, q̇), the regressor Y and the input gain g,
    /// unchecked: see [`usable`](Self::usable) and [`check`](Self::check).
    /// One division, by b̂·g (the altitude channel's sits on the closed
    /// loop's critical path).
    #[inline(always)]
    pub fn law(&self, q: T, q_dot: T, regressor: SVector<T, N>, input_gain: T) -> ChannelCommand<T, N> {
        if self.regulator {
            let e1 = q - self.reference.value;
            let v = (T::zero() - e1) - self.gains.rate * q_dot;
            let u = (v - self.theta_hat.dot(&regressor)) / (self.b_hat * input_gain);
            return ChannelCommand { u, e1, e2: q_dot, regressor };
        }
        self.law_to(&self.reference, q, q_dot, regressor, input_gain)
    }

    /// [`law`](Self::law) against a reference `r` given at the tick (the
    /// tracking law's references move every tick), always the general path.
    #[inline(always)]
    pub fn law_to(
        &self,
        r: &Desired<T>,
        q: T,
        q_dot: T,
        regressor: SVector<T, N>,
        input_gain: T,
    ) -> ChannelCommand<T, N> {
        let g = &self.gains;
        let (e1, e2) = self.errors_to(r, q, q_dot);
        let alpha_dot = r.accel - g.position * (q_dot - r.rate) - g.integral * e1;
        let mut v = alpha_dot - e1 - g.rate * e2;
        if g.sliding > T::zero() {
            v -= g.sliding * saturate(e2 * g.boundary_layer_inverse);
        }
        let u = (v - self.theta_hat.dot(&regressor)) / (self.b_hat * input_gain);
        ChannelCommand { u, e1, e2, regressor }
    }

    /// The gains (c1, c2, kI, ks, 1/ε).
    #[inline(always)]
    pub fn gains(&self) -> &ChannelGains<T> {
        &self.gains
    }

    /// The second backstepping step with the first done outside (the
    /// body-rate law of MODEL.md §9.3, where e1 is per Euler angle and e2
    /// per body axis): v = `feedforward` − c2 e2 − ks sat(e2/ε),
    /// u = (v − θ̂ᵀY) / b̂, with `feedforward` = ω̇_d − (Wᵀe1)_axis.
    #[inline(always)]
    pub fn law_from_errors(&self, e1: T, e2: T, feedforward: T, regressor: SVector<T, N>) -> ChannelCommand<T, N> {
        let g = &self.gains;
        let mut v = feedforward - g.rate * e2;
        if g.sliding > T::zero() {
            v -= g.sliding * saturate(e2 * g.boundary_layer_inverse);
        }
        let u = (v - self.theta_hat.dot(&regressor)) / self.b_hat;
        ChannelCommand { u, e1, e2, regressor }
    }

    /// Forward-Euler step of the estimates and ξ over `dt`, driven by the
    /// command's errors and regressor and by the g·u the plant really got
    /// (compensated sums in f32, see [`Carry`]); ξ only with integral action.
    ///
    /// With the safeguards of [`Robust`]: no gradient inside the dead zone,
    /// leakage σ toward the nominal values, projection onto the bounds; and
    /// nothing at all (estimates and ξ frozen) while `frozen`, i.e. while
    /// the channel's actuators saturate.
    ///
    /// Returns the new state, changing nothing: a law checks every
    /// channel's step before it [`commit`](Self::commit)s one.
    #[inline(always)]
    pub fn stepped(&self, cmd: &ChannelCommand<T, N>, u_applied: T, dt: T, frozen: bool) -> AdaptiveState<T, N> {
        let mut s = AdaptiveState {
            b_hat: self.b_hat,
            theta_hat: self.theta_hat,
            xi: self.xi,
            carry: self.carry,
            e2_filtered: self.e2_filtered,
            last_step: self.last_step,
            moved_status: true,
        };
        if frozen {
            s.last_step = ChannelStatus { frozen: true, on_bound: false, in_dead_zone: false };
            return s;
        }
        if !self.guarded {
            // The paper's gradient law: no zone, no leakage, no bounds.
            let step = dt * cmd.e2;
            accumulate(&mut s.b_hat, &mut s.carry.b_hat, self.gamma_b * u_applied * step);
            for ((theta, carry), (&gamma, &y)) in s
                .theta_hat
                .iter_mut()
                .zip(s.carry.theta_hat.iter_mut())
                .zip(self.gamma.iter().zip(cmd.regressor.iter()))
            {
                accumulate(theta, carry, gamma * y * step);
            }
            if self.gains.integral > T::zero() {
                accumulate(&mut s.xi, &mut s.carry.xi, dt * cmd.e1);
            }
            s.moved_status = false;
            return s;
        }
        let r = &self.robust;
        let zone_signal = if r.zone_filter > T::zero() {
            s.e2_filtered += r.zone_filter * (cmd.e2 - s.e2_filtered);
            s.e2_filtered
        } else {
            cmd.e2
        };
        let in_dead_zone = zone_signal.abs() < r.dead_zone;
        let step = if in_dead_zone { T::zero() } else { dt * cmd.e2 };
        // Leakage σ(θ̂ − θ̂₀) inside the dead zone, and outside it where
        // `leak_outside_zone` (σ = 0: no leakage, the same sums).
        let leak = if in_dead_zone || r.leak_outside_zone { dt * r.sigma } else { T::zero() };
        let inc = self.gamma_b * u_applied * step - leak * (s.b_hat - r.b_nominal);
        accumulate(&mut s.b_hat, &mut s.carry.b_hat, inc);
        clamp_into(&mut s.b_hat, r.b_bounds);
        for ((theta, carry), (&gamma, &y), (&nominal, (&lower, &upper))) in itertools3(
            s.theta_hat.iter_mut().zip(s.carry.theta_hat.iter_mut()),
            self.gamma.iter().zip(cmd.regressor.iter()),
            r.theta_nominal.iter().zip(r.theta_lower.iter().zip(r.theta_upper.iter())),
        ) {
            let inc = gamma * y * step - leak * (*theta - nominal);
            accumulate(theta, carry, inc);
            clamp_into(theta, (lower, upper));
        }
        if self.gains.integral > T::zero() {
            accumulate(&mut s.xi, &mut s.carry.xi, dt * cmd.e1);
        }
        s.last_step = ChannelStatus { frozen: false, on_bound: false, in_dead_zone };
        s
    }

    /// Takes a [`stepped`](Self::stepped) state as the channel's own.
    #[inline(always)]
    pub fn commit(&mut self, s: &AdaptiveState<T, N>) {
        self.b_hat = s.b_hat;
        self.theta_hat = s.theta_hat;
        self.xi = s.xi;
        self.carry = s.carry;
        if s.moved_status {
            self.e2_filtered = s.e2_filtered;
            self.last_step = s.last_step;
        }
    }

    /// V = ½e1² + ½kI ξ² + ½e2² + Σ θ̃²/(2γ) + b̃²/(2γb), with θ̃ = θ − θ̂
    /// against the true `b`, `theta`. A parameter whose gain is 0 is never
    /// adapted, so its (constant) term is left out.
    pub fn lyapunov(&self, q: T, q_dot: T, b: T, theta: &SVector<T, N>) -> T {
        self.lyapunov_to(&self.reference, q, q_dot, b, theta)
    }

    /// [`lyapunov`](Self::lyapunov) against the reference `r`.
    pub fn lyapunov_to(&self, r: &Desired<T>, q: T, q_dot: T, b: T, theta: &SVector<T, N>) -> T {
        let half = lit::<T>(0.5);
        let (e1, e2) = self.errors_to(r, q, q_dot);
        let weighted = |err: T, gamma: T| {
            if gamma > T::zero() {
                err * err / gamma
            } else {
                T::zero()
            }
        };
        let mut v = e1 * e1 + self.gains.integral * self.xi * self.xi + e2 * e2;
        v += weighted(b - self.b_hat, self.gamma_b);
        for ((&th, &th_hat), &gamma) in theta.iter().zip(self.theta_hat.iter()).zip(self.gamma.iter()) {
            v += weighted(th - th_hat, gamma);
        }
        v * half
    }
}

/// Three zipped iterators as one of triples.
#[inline(always)]
fn itertools3<A: Iterator, B: Iterator, C: Iterator>(
    a: A,
    b: B,
    c: C,
) -> impl Iterator<Item = (A::Item, B::Item, C::Item)> {
    a.zip(b).zip(c).map(|((a, b), c)| (a, b, c))
}

/// sat(s) = s clamped to [−1, 1].
#[inline]
fn saturate<T: Real>(s: T) -> T {
    clamped(s, -T::one(), T::one())
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;

    use super::ChannelLaw;
    use crate::Channel;

    /// The second step alone, given e1, e2 = q̇ − α and α' − e1 (what the
    /// body-rate law hands it with W = I), is §6.1's law on one channel.
    #[test]
    fn law_from_errors_with_w_identity_is_the_channel_law() {
        use super::{ChannelGains, Desired, Robust};
        use nalgebra::Vector3;
        let gains: ChannelGains<f64> =
            ChannelGains { position: 10.0, rate: 12.0, integral: 20.0, sliding: 1.0, boundary_layer_inverse: 5.0 };
        let mut law = ChannelLaw::new(Channel::Roll, gains, 0.1, Vector3::new(0.1, 0.2, 0.3), Robust::off());
        law.b_hat = 30.0;
        law.theta_hat = Vector3::new(0.01, -0.5, 2.0);
        law.xi = -0.03;
        for (q, q_dot, value, rate, accel) in
            [(0.3, -1.2, 0.1, 0.4, -2.0), (-0.02, 0.05, 0.0, 0.0, 0.0), (1.1, 3.0, -0.4, -0.7, 9.0)]
        {
            let r = Desired { value, rate, accel };
            let y = Vector3::new(q_dot * 0.7, -q, 1.0);
            let reference = law.law_to(&r, q, q_dot, y, 1.0);
            // α and α' as §6.1 writes them, computed here.
            let e1 = q - value;
            let alpha = rate - 10.0 * e1 - 20.0 * law.xi;
            let alpha_dot = accel - 10.0 * (q_dot - rate) - 20.0 * e1;
            let split = law.law_from_errors(e1, q_dot - alpha, alpha_dot - e1, y);
            assert!((split.u - reference.u).abs() <= 1e-13 * reference.u.abs().max(1.0), "{split:?} vs {reference:?}");
            assert_eq!(split.e1, reference.e1);
            assert!((split.e2 - reference.e2).abs() < 1e-14);
        }
    }

    /// The regulator's shortcut gives the general law's bits, signed zeros
    /// included, over a grid of (q, q̇) and set-points through zero.
    #[test]
    fn regulator_shortcut_is_the_general_law_bit_for_bit() {
        let values: [f64; 8] = [0.0, -0.0, 1e-300, -3.5e-8, 0.1, -0.7, 2.5, -40.0];
        for setpoint in [0.0f64, -0.0, 0.3, -1.0] {
            let mut law = ChannelLaw::paper(
                Channel::Roll,
                1.7,
                0.01,
                Vector2::new(0.01, 0.02),
                31.0,
                Vector2::new(0.002, -0.5),
                setpoint,
            );
            for &q in &values {
                for &q_dot in &values {
                    let y = Vector2::new(q_dot * 0.3, -q);
                    law.regulator = true;
                    let fast = law.law(q, q_dot, y, 1.0);
                    law.regulator = false;
                    let general = law.law(q, q_dot, y, 1.0);
                    for (a, b) in [(fast.u, general.u), (fast.e1, general.e1), (fast.e2, general.e2)] {
                        assert_eq!(a.to_bits(), b.to_bits(), "q = {q}, q̇ = {q_dot}, q_d = {setpoint}: {a} vs {b}");
                    }
                }
            }
        }
    }
}
