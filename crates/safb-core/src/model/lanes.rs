//! The model's RK4 step in `f32` on four SSE lanes (x86_64, where SSE is
//! part of the baseline): the same operations as the generic
//! [`Quadrotor::rk4`](super::Quadrotor), lane for lane, so the same bits.
//!
//! Each of the state's four 3-vectors takes one register, lane 3 spare;
//! the stage's cross products come from shuffles of those registers
//! rather than from scalars packed and unpacked one by one, as LLVM's
//! vectoriser does with the generic code. The state is read and written as
//! its three 16-byte quarters: the next tick's first loads then forward
//! from this tick's stores (a load that spans two stores waits for both to
//! reach the cache, on the tick's critical path).
//!
//! Lane 3 of the rates is kept 0, and with it lane 3 of each stage's
//! angle increment: so lane 3 of the carried sines stays 0 and of the
//! cosines 1, which the velocity's shuffles use as constants.

use super::Stage;
use crate::{AttitudeTrig, State};
use nalgebra::Vector3;
use safe_arch::{
    bitandnot_m128, cmp_le_mask_m128, cmp_lt_mask_m128, m128, move_mask_m128, set_reversed_m128, set_splat_m128,
    shuffle_abi_f32_all_m128 as shuffle, unpack_high_m128,
};

/// The lanes of a constant `[x, y, z, w]`.
#[inline(always)]
fn lanes(x: f32, y: f32, z: f32, w: f32) -> m128 {
    set_reversed_m128(x, y, z, w)
}

/// H·f(x) of one stage, as [`Stage::increment`](super::Stage): the four
/// 3-vectors (attitude, rates, position, velocity).
#[derive(Clone, Copy)]
struct Increment([m128; 4]);

impl Increment {
    #[inline(always)]
    fn plus(self, other: Self) -> Self {
        let ([a, r, p, v], [oa, or, op, ov]) = (self.0, other.0);
        Self([a + oa, r + or, p + op, v + ov])
    }

    #[inline(always)]
    fn times(self, k: m128) -> Self {
        let [a, r, p, v] = self.0;
        Self([a * k, r * k, p * k, v * k])
    }
}

/// The stage's constants in lanes.
struct Lanes {
    /// H in every lane.
    h: m128,
    /// (H·a1, H·a3, H·a5, 0): the rate products' coefficients.
    products: m128,
    /// (−H·a2, H·a4, 0, 0): the gyroscopic terms' coefficients.
    gyroscopic: m128,
    /// (Ωr, Ωr, 1, 1).
    omega_r: m128,
    /// H·(b1 U2, b2 U3, b3 U4, 0).
    torque: m128,
    /// H·U1/m in every lane.
    thrust: m128,
    /// (0, 0, H·g, 0).
    gravity: m128,
    /// H·F/m under a wrench.
    force: Option<m128>,
}

impl Lanes {
    #[inline(always)]
    fn of(stage: &Stage<f32>) -> Self {
        let [a1, a2, a3, a4, a5] = stage.a;
        let t = stage.torque;
        Self {
            h: set_splat_m128(stage.h),
            products: lanes(a1, a3, a5, 0.0),
            gyroscopic: lanes(-a2, a4, 0.0, 0.0),
            omega_r: lanes(stage.omega_r, stage.omega_r, 1.0, 1.0),
            torque: lanes(t.x, t.y, t.z, 0.0),
            thrust: set_splat_m128(stage.thrust),
            gravity: lanes(0.0, 0.0, stage.gravity, 0.0),
            force: stage.force.map(|f| lanes(f.x, f.y, f.z, 0.0)),
        }
    }

    /// H·f at rates `r` and velocity `v`, given the sines and cosines.
    #[inline(always)]
    fn increment(&self, r: m128, v: m128, sin: m128, cos: m128) -> Increment {
        // a1 θ̇ ψ̇ + (t.x − a2 θ̇ Ωr), a3 φ̇ ψ̇ + (t.y + a4 φ̇ Ωr), a5 φ̇ θ̇ + t.z.
        let first = shuffle::<0b11_00_00_01>(r, r); // θ̇ φ̇ φ̇ ·
        let second = shuffle::<0b11_01_10_10>(r, r); // ψ̇ ψ̇ θ̇ ·
        let products = self.products * first * second;
        // Lane 2 of the gyroscopic term is −0 (0·(−0)·1), so that t.z + it
        // is t.z exactly, as in the generic sum, whatever t.z's sign.
        let gyro_rates = shuffle::<0b00_00_00_01>(r, set_splat_m128(-0.0)); // θ̇ φ̇ −0 −0
        let input = self.torque + self.gyroscopic * gyro_rates * self.omega_r;
        let rates = products + input;
        // ((cφ sθ cψ + sφ sψ), (cφ sθ sψ − sφ cψ), cφ cθ)·H·U1/m − (0, 0, H·g).
        let (cos_phi, sin_phi) = (shuffle::<0>(cos, cos), shuffle::<0>(sin, sin));
        let pitch = shuffle::<0b01_01_01_01>(sin, cos); // sθ sθ cθ cθ
        let yaw = unpack_high_m128(cos, sin); // cψ sψ 1 0
        let yaw_swapped = unpack_high_m128(sin, cos); // sψ cψ 0 1
        let flip = lanes(0.0, -0.0, 0.0, 0.0);
        let axis = cos_phi * pitch * yaw + ((sin_phi * yaw_swapped) ^ flip);
        let velocity = axis * self.thrust - self.gravity;
        let velocity = match self.force {
            Some(f) => velocity + f,
            None => velocity,
        };
        Increment([r * self.h, rates, v * self.h, velocity])
    }
}

/// The sines and cosines at base + δ from those at base, as
/// [`AttitudeTrig::moved_by`] with the series of
/// [`small_sin_cos_lanes_f32`](crate::trig); `None` when a lane of δ is
/// beyond 2⁻⁵ (or NaN).
#[inline(always)]
fn moved_by(sin: m128, cos: m128, delta: m128) -> Option<(m128, m128)> {
    let magnitude = bitandnot_m128(set_splat_m128(-0.0), delta);
    #[allow(clippy::cast_possible_truncation)] // 2^-5, exact
    let within = cmp_le_mask_m128(magnitude, set_splat_m128(crate::trig::SMALL_ANGLE as f32));
    if move_mask_m128(within) != 0b1111 {
        return None;
    }
    // Below 2⁻¹³ sin δ = δ and cos δ = 1, correctly rounded; the series
    // run on 0 there, so that δ⁴ never goes subnormal.
    let tiny = cmp_lt_mask_m128(magnitude, set_splat_m128(crate::trig::SMALL_TINY_F32));
    let y = bitandnot_m128(tiny, delta);
    let z = y * y;
    let z2 = z * z;
    let sin_y = y + y * z * set_splat_m128(crate::trig::SMALL_SIN_F32);
    let s = (tiny & delta) | bitandnot_m128(tiny, sin_y);
    let c = (set_splat_m128(1.0) - set_splat_m128(0.5) * z) + z2 * set_splat_m128(crate::trig::SMALL_COS_F32);
    Some((sin * c + cos * s, cos * c - sin * s))
}

/// [`Stage::rk4`]: in lanes, or when a stage moves an angle beyond 2⁻⁵ or
/// by a non-finite amount, by the generic code out of line (with no
/// second path to merge with, LLVM keeps the lanes' three 16-byte stores).
#[inline(always)]
pub(crate) fn rk4(stage: &Stage<f32>, x: &State<f32>, trig: &AttitudeTrig<f32>) -> State<f32> {
    match in_lanes(stage, x, trig) {
        Some(next) => next,
        None => generic(stage, x, trig),
    }
}

/// [`Stage::rk4`], generic.
#[cold]
#[inline(never)]
fn generic(stage: &Stage<f32>, x: &State<f32>, trig: &AttitudeTrig<f32>) -> State<f32> {
    stage.rk4(x, trig)
}

/// [`Stage::rk4`] in lanes; `None` when a stage moves an angle beyond 2⁻⁵
/// (or NaN).
#[inline(always)]
fn in_lanes(stage: &Stage<f32>, x: &State<f32>, trig: &AttitudeTrig<f32>) -> Option<State<f32>> {
    let k = Lanes::of(stage);
    let sin = lanes(trig.sin_phi, trig.sin_theta, trig.sin_psi, 0.0);
    let cos = lanes(trig.cos_phi, trig.cos_theta, trig.cos_psi, 1.0);
    // The state's 48 bytes as three quarters: φ θ ψ φ̇ | θ̇ ψ̇ x y | z ẋ ẏ ż.
    let (a, r, p, v) = (&x.attitude, &x.rates, &x.position, &x.velocity);
    let [q0, q1, q2] = [lanes(a.x, a.y, a.z, r.x), lanes(r.y, r.z, p.x, p.y), lanes(p.z, v.x, v.y, v.z)];
    let attitude = q0;
    let rates = shuffle::<0b01_00_11_11>(q0, q1); // φ̇ φ̇ θ̇ ψ̇
    let rates = shuffle::<0b11_11_10_00>(rates, rates) & m128::from_bits([!0, !0, !0, 0]); // φ̇ θ̇ ψ̇ 0
    let position = shuffle::<0b00_00_11_10>(q1, q2); // x y z ·
    let velocity = shuffle::<0b11_11_10_01>(q2, q2); // ẋ ẏ ż ·

    let d1 = k.increment(rates, velocity, sin, cos);
    let at = |d: &Increment| (rates + d.0[1], velocity + d.0[3]);
    let (s2, c2) = moved_by(sin, cos, d1.0[0])?;
    let (r2, v2) = at(&d1);
    let d2 = k.increment(r2, v2, s2, c2);
    let (s3, c3) = moved_by(sin, cos, d2.0[0])?;
    let (r3, v3) = at(&d2);
    let d3 = k.increment(r3, v3, s3, c3);
    let d3_twice = d3.plus(d3);
    let (s4, c4) = moved_by(sin, cos, d3_twice.0[0])?;
    let (r4, v4) = at(&d3_twice);
    let d4 = k.increment(r4, v4, s4, c4);
    let sum = d1.plus(d2.plus(d3).times(set_splat_m128(2.0))).plus(d4).times(set_splat_m128(1.0 / 3.0));
    let [da, dr, dp, dv] = sum.0;
    let (a, r, p, v) = (attitude + da, rates + dr, position + dp, velocity + dv);

    // Back into quarters, so that the state is written as three 16-byte stores.
    let q0 = shuffle::<0b10_00_01_00>(a, shuffle::<0b00_00_10_10>(a, r)); // φ θ ψ φ̇
    let q1 = shuffle::<0b01_00_10_01>(r, p); // θ̇ ψ̇ x y
    let q2 = shuffle::<0b01_00_10_00>(shuffle::<0b00_00_10_10>(p, v), shuffle::<0b00_00_10_01>(v, v)); // z ẋ ẏ ż
    let ([a0, a1, a2, r0], [r1, r2, p0, p1], [p2, v0, v1, v2]) = (q0.to_array(), q1.to_array(), q2.to_array());
    Some(State {
        attitude: Vector3::new(a0, a1, a2),
        rates: Vector3::new(r0, r1, r2),
        position: Vector3::new(p0, p1, p2),
        velocity: Vector3::new(v0, v1, v2),
    })
}

#[cfg(test)]
mod tests {
    use super::{in_lanes, rk4};
    use crate::model::Stage;
    use crate::state::Input;
    use crate::{AttitudeTrig, Quadrotor, State};
    use nalgebra::Vector3;
    use rand_xoshiro::rand_core::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A value of magnitude up to `scale`, or one of the edge cases the
    /// lanes treat apart: ±0, tiny (below 2⁻¹³ after a stage), subnormal.
    fn value(rng: &mut Xoshiro256PlusPlus, scale: f32) -> f32 {
        #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
        let uniform = (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0;
        match rng.next_u32() % 8 {
            0 => 0.0,
            1 => -0.0,
            2 => uniform * 1e-12,
            3 => uniform * 1e-39,
            _ => uniform * scale,
        }
    }

    fn vector(rng: &mut Xoshiro256PlusPlus, scale: f32) -> Vector3<f32> {
        Vector3::new(value(rng, scale), value(rng, scale), value(rng, scale))
    }

    fn bits(s: &State<f32>) -> [u32; 12] {
        let [a, r, p, v] = [s.attitude, s.rates, s.position, s.velocity];
        [a.x, a.y, a.z, r.x, r.y, r.z, p.x, p.y, p.z, v.x, v.y, v.z].map(f32::to_bits)
    }

    #[test]
    fn lanes_give_the_generic_bits() {
        let quad = Quadrotor::<f32>::paper();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
        let (mut in_lanes_count, mut fallback_count) = (0, 0);
        for case in 0..200_000 {
            // Rates up to 40 rad/s: some stages move beyond 2⁻⁵ at dt = 2 ms.
            let x = State {
                attitude: vector(&mut rng, 3.0),
                rates: vector(&mut rng, 40.0),
                position: vector(&mut rng, 10.0),
                velocity: vector(&mut rng, 10.0),
            };
            let u = Input {
                thrust: value(&mut rng, 20.0),
                roll_force: value(&mut rng, 2.0),
                pitch_force: value(&mut rng, 2.0),
                yaw_moment: value(&mut rng, 1.0),
            };
            let omega_r = value(&mut rng, 500.0);
            let dt = if case % 2 == 0 { 1e-3 } else { 2e-3 };
            // A wrench's accelerations in a third of the cases.
            let wrench = (case % 3 == 0).then(|| State {
                attitude: Vector3::zeros(),
                rates: vector(&mut rng, 5.0),
                position: Vector3::zeros(),
                velocity: vector(&mut rng, 5.0),
            });
            let stage = Stage::of(&quad, &u, omega_r, wrench.as_ref(), dt * 0.5);
            let trig = AttitudeTrig::of(&x.attitude);
            let generic = stage.rk4(&x, &trig);
            match in_lanes(&stage, &x, &trig) {
                Some(next) => {
                    in_lanes_count += 1;
                    assert_eq!(bits(&next), bits(&generic), "case {case}: {x:?} {u:?} Ωr {omega_r}");
                }
                None => fallback_count += 1,
            }
            assert_eq!(bits(&rk4(&stage, &x, &trig)), bits(&generic), "case {case}");
        }
        // Both paths were taken, the lanes' most of the time.
        assert!(in_lanes_count > 100_000 && fallback_count > 1_000, "{in_lanes_count} {fallback_count}");
    }

    #[test]
    fn a_state_that_is_not_finite_falls_back() {
        let quad = Quadrotor::<f32>::paper();
        let u = Input { thrust: 6.0, roll_force: 0.1, pitch_force: 0.0, yaw_moment: 0.0 };
        let stage = Stage::of(&quad, &u, 10.0, None, 5e-4);
        for bad in [f32::NAN, f32::INFINITY] {
            let mut x = State::<f32>::zeros();
            x.rates.y = bad;
            let trig = AttitudeTrig::of(&x.attitude);
            assert!(in_lanes(&stage, &x, &trig).is_none());
            let next = rk4(&stage, &x, &trig);
            assert!(next.rates.y.is_nan() || next.rates.y.is_infinite());
        }
    }
}
