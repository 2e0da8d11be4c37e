//! Z-Y-X Euler angles and body rates (MODEL.md §9.1, §9.3): η̇ = W(η)·ω,
//! its inverse, the inverse's time derivative, and the attitude as a
//! quaternion.

use nalgebra::{Matrix3, Quaternion, Vector3};

use crate::error::{Error, MIN_COS_TILT};
use crate::model::AttitudeTrig;
use crate::real::lit;
use crate::Real;

/// How a law relates its measured rates to the Euler angles it steers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum AttitudeKinematics {
    /// The paper's small-rate model (MODEL.md §2): body rates taken equal
    /// to Euler-angle rates, W = I, the gyroscopic term as §2 prints it.
    #[default]
    SmallRate,
    /// The rigid body (MODEL.md §9.1, §9.3): η̇ = W(η)·ω, the attitude
    /// channels on body axes, the gyroscopic term as §9.1.
    BodyRates,
}

/// W(η) and W(η)⁻¹ at one attitude η = (φ, θ, ψ):
///
/// ```text
///         | 1   sφ tθ    cφ tθ  |              | 1    0     −sθ    |
/// W(η) =  | 0   cφ       −sφ    |     W(η)⁻¹ = | 0    cφ    sφ cθ  |
///         | 0   sφ/cθ    cφ/cθ  |              | 0   −sφ    cφ cθ  |
/// ```
///
/// W holds tan θ and 1/cos θ: it exists only away from θ = ±90°, so
/// [`EulerKinematics::of`] refuses |cos θ| below [`MIN_COS_TILT`].
///
/// ```
/// use nalgebra::Vector3;
/// use safb_core::EulerKinematics;
/// let k = EulerKinematics::of(&Vector3::new(0.3, -0.5, 1.0))?;
/// let omega = Vector3::new(0.2, -0.1, 0.7);
/// let back = k.body_rates(&k.euler_rates(&omega));
/// assert!((back - omega).norm() < 1e-15);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerKinematics<T> {
    /// sin and cos of φ, θ, ψ.
    pub trig: AttitudeTrig<T>,
    /// tan θ.
    tan_theta: T,
    /// 1/cos θ.
    sec_theta: T,
}

impl<T: Real> EulerKinematics<T> {
    /// At the Euler angles η = (φ, θ, ψ) \[rad\].
    #[inline]
    pub fn of(attitude: &Vector3<T>) -> Result<Self, Error> {
        Self::of_trig(AttitudeTrig::of(attitude))
    }

    /// From the sines and cosines of η; refuses |cos θ| < [`MIN_COS_TILT`]
    /// (or not finite) as [`Error::ThrustAxisDegenerate`].
    #[inline]
    pub fn of_trig(trig: AttitudeTrig<T>) -> Result<Self, Error> {
        let c = trig.cos_theta;
        let usable = c.abs() >= lit(MIN_COS_TILT) && trig.sin_theta.is_finite() && trig.cos_phi.is_finite();
        if !usable {
            return Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta: crate::real::to_f64(trig.cos_tilt()) });
        }
        let sec_theta = T::one() / c;
        Ok(Self { trig, tan_theta: trig.sin_theta * sec_theta, sec_theta })
    }

    /// W(η).
    #[must_use]
    pub fn euler_rates_matrix(&self) -> Matrix3<T> {
        let AttitudeTrig { sin_phi: sp, cos_phi: cp, .. } = self.trig;
        let (zero, one, t, sec) = (T::zero(), T::one(), self.tan_theta, self.sec_theta);
        Matrix3::new(one, sp * t, cp * t, zero, cp, -sp, zero, sp * sec, cp * sec)
    }

    /// W(η)⁻¹.
    #[must_use]
    pub fn body_rates_matrix(&self) -> Matrix3<T> {
        let AttitudeTrig { sin_phi: sp, cos_phi: cp, sin_theta: st, cos_theta: ct, .. } = self.trig;
        let (zero, one) = (T::zero(), T::one());
        Matrix3::new(one, zero, -st, zero, cp, sp * ct, zero, -sp, cp * ct)
    }

    /// d/dt W(η)⁻¹ along the Euler-angle rates η̇ = (φ̇, θ̇, ψ̇):
    ///
    /// ```text
    ///         | 0     0         −cθ θ̇              |
    /// Ẇ⁻¹ =   | 0   −sφ φ̇    cφ cθ φ̇ − sφ sθ θ̇   |
    ///         | 0   −cφ φ̇   −sφ cθ φ̇ − cφ sθ θ̇   |
    /// ```
    #[must_use]
    pub fn body_rates_matrix_rate(&self, euler_rates: &Vector3<T>) -> Matrix3<T> {
        let AttitudeTrig { sin_phi: sp, cos_phi: cp, sin_theta: st, cos_theta: ct, .. } = self.trig;
        let (phi_dot, theta_dot) = (euler_rates.x, euler_rates.y);
        let zero = T::zero();
        Matrix3::new(
            zero,
            zero,
            -ct * theta_dot,
            zero,
            -sp * phi_dot,
            cp * ct * phi_dot - sp * st * theta_dot,
            zero,
            -cp * phi_dot,
            -sp * ct * phi_dot - cp * st * theta_dot,
        )
    }

    /// η̇ = W(η)·ω from the body rates ω = (p, q, r).
    #[must_use]
    pub fn euler_rates(&self, body_rates: &Vector3<T>) -> Vector3<T> {
        let AttitudeTrig { sin_phi: sp, cos_phi: cp, .. } = self.trig;
        let (p, q, r) = (body_rates.x, body_rates.y, body_rates.z);
        let yaw_part = sp * q + cp * r;
        Vector3::new(p + yaw_part * self.tan_theta, cp * q - sp * r, yaw_part * self.sec_theta)
    }

    /// ω = W(η)⁻¹·η̇ from the Euler-angle rates.
    #[must_use]
    pub fn body_rates(&self, euler_rates: &Vector3<T>) -> Vector3<T> {
        let AttitudeTrig { sin_phi: sp, cos_phi: cp, sin_theta: st, cos_theta: ct, .. } = self.trig;
        let (phi_dot, theta_dot, psi_dot) = (euler_rates.x, euler_rates.y, euler_rates.z);
        Vector3::new(phi_dot - st * psi_dot, cp * theta_dot + sp * ct * psi_dot, cp * ct * psi_dot - sp * theta_dot)
    }
}

/// The unit quaternion (w, x, y, z) of R = Rz(ψ)·Ry(θ)·Rx(φ), body → inertial.
#[must_use]
pub fn quaternion_of_euler<T: Real>(attitude: &Vector3<T>) -> Quaternion<T> {
    let half = lit::<T>(0.5);
    let ([sr, sp, sy], [cr, cp, cy]) = T::sin_and_cos_lanes([attitude.x * half, attitude.y * half, attitude.z * half]);
    Quaternion::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
}

/// The Z-Y-X Euler angles (φ, θ, ψ) of a unit quaternion (w, x, y, z),
/// φ, ψ in (−π, π], θ in [−π/2, π/2] (sin θ clamped into [−1, 1] against
/// rounding).
#[must_use]
pub fn euler_of_quaternion<T: Real>(q: &Quaternion<T>) -> Vector3<T> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (one, two) = (T::one(), lit::<T>(2.0));
    let roll = (two * (w * x + y * z)).atan2(one - two * (x * x + y * y));
    let sin_pitch = crate::real::clamped(two * (w * y - z * x), -one, one);
    let pitch = sin_pitch.asin();
    let yaw = (two * (w * z + x * y)).atan2(one - two * (y * y + z * z));
    Vector3::new(roll, pitch, yaw)
}

/// What a flight controller measures, as the laws' 12-state (the paper's
/// order, Euler-angle rates): position and velocity (inertial, z up), the
/// attitude as a unit quaternion (w, x, y, z; body → inertial) and the
/// gyro's body rates ω. Refused: a non-finite value (named) and a
/// quaternion whose norm is off 1 by more than 1e-3 (`"attitude"`); θ = ±90°
/// ([`Error::ThrustAxisDegenerate`]).
///
/// ```
/// use nalgebra::{Quaternion, Vector3};
/// use safb_core::state_of_body_measurement;
/// let q = Quaternion::new(1.0, 0.0, 0.0, 0.0);
/// let x = state_of_body_measurement(&Vector3::zeros(), &Vector3::zeros(), &q, &Vector3::new(0.1, 0.0, 0.0))?;
/// assert_eq!(x.rates.x, 0.1); // level: η̇ = ω
/// assert!(state_of_body_measurement(&Vector3::zeros(), &Vector3::zeros(), &(q * 2.0), &Vector3::zeros()).is_err());
/// # Ok::<(), safb_core::Error>(())
/// ```
pub fn state_of_body_measurement<T: Real>(
    position: &Vector3<T>,
    velocity: &Vector3<T>,
    attitude: &Quaternion<T>,
    body_rates: &Vector3<T>,
) -> Result<crate::State<T>, Error> {
    let named = |name: &'static str, v: &[T]| {
        if v.iter().all(|x: &T| x.is_finite()) {
            Ok(())
        } else {
            Err(Error::NonFiniteMeasurement { name })
        }
    };
    named("position", &[position.x, position.y, position.z])?;
    named("velocity", &[velocity.x, velocity.y, velocity.z])?;
    named("attitude", &[attitude.w, attitude.i, attitude.j, attitude.k])?;
    named("body_rates", &[body_rates.x, body_rates.y, body_rates.z])?;
    let norm = attitude.norm();
    let unit = (norm - T::one()).abs() <= lit(1e-3); // false for NaN
    if !unit {
        return Err(Error::InvalidParameter {
            name: "attitude",
            value: crate::real::to_f64(norm),
            requirement: "a unit quaternion (its norm within 1e-3 of 1)",
        });
    }
    let (state, _) = euler_state_of(position, velocity, &(attitude / norm), body_rates)?;
    Ok(state)
}

/// The 12-state of a unit quaternion attitude and body rates, and the
/// W(η) that turned ω into η̇ (a law on body rates needs it again).
#[inline(always)]
pub(crate) fn euler_state_of<T: Real>(
    position: &Vector3<T>,
    velocity: &Vector3<T>,
    attitude: &Quaternion<T>,
    body_rates: &Vector3<T>,
) -> Result<(crate::State<T>, EulerKinematics<T>), Error> {
    let eta = euler_of_quaternion(attitude);
    let k = EulerKinematics::of(&eta)?;
    let state =
        crate::State { attitude: eta, rates: k.euler_rates(body_rates), position: *position, velocity: *velocity };
    Ok((state, k))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::{euler_of_quaternion, quaternion_of_euler, EulerKinematics};

    fn rotation(eta: &Vector3<f64>) -> Matrix3<f64> {
        let (sr, cr) = eta.x.sin_cos();
        let (sp, cp) = eta.y.sin_cos();
        let (sy, cy) = eta.z.sin_cos();
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        rz * ry * rx
    }

    const ATTITUDES: [[f64; 3]; 5] =
        [[0.0, 0.0, 0.0], [0.3, -0.5, 1.0], [-1.2, 0.9, -2.8], [2.9, 1.3, 0.4], [-0.01, -1.4, 3.1]];

    /// η̇ = W ω is the ω that Ṙ = R [ω]× gives, by finite differences of R
    /// along η + η̇ h (an independent reading of the kinematics).
    #[test]
    fn euler_rates_match_the_rotation_derivative() {
        for a in ATTITUDES {
            let eta = Vector3::from(a);
            let eta_dot = Vector3::new(0.7, -0.4, 1.1);
            let h = 1e-6;
            let r_dot = (rotation(&(eta + eta_dot * h)) - rotation(&(eta - eta_dot * h))) / (2.0 * h);
            let skew = rotation(&eta).transpose() * r_dot;
            let omega = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
            let k = EulerKinematics::of(&eta).unwrap();
            assert!((k.body_rates(&eta_dot) - omega).norm() < 1e-8, "{a:?}");
            assert!((k.euler_rates(&omega) - eta_dot).norm() < 1e-7, "{a:?}");
            assert!((k.body_rates_matrix() * eta_dot - omega).norm() < 1e-8);
            assert!((k.euler_rates_matrix() * k.body_rates_matrix() - Matrix3::identity()).norm() < 1e-12);
        }
    }

    /// Ẇ⁻¹ against a central difference of W⁻¹ along η̇.
    #[test]
    fn body_rates_matrix_rate_is_its_derivative() {
        for a in ATTITUDES {
            let eta = Vector3::from(a);
            let eta_dot = Vector3::new(-0.9, 0.6, 2.0);
            let h = 1e-6;
            let plus = EulerKinematics::of(&(eta + eta_dot * h)).unwrap().body_rates_matrix();
            let minus = EulerKinematics::of(&(eta - eta_dot * h)).unwrap().body_rates_matrix();
            let numeric = (plus - minus) / (2.0 * h);
            let k = EulerKinematics::of(&eta).unwrap();
            assert!((k.body_rates_matrix_rate(&eta_dot) - numeric).norm() < 1e-8, "{a:?}");
        }
    }

    #[test]
    fn quaternion_round_trips_and_rotates_as_r() {
        for a in ATTITUDES {
            let eta = Vector3::from(a);
            let q = quaternion_of_euler(&eta);
            assert!((q.norm() - 1.0).abs() < 1e-15);
            let r = nalgebra::UnitQuaternion::from_quaternion(q).to_rotation_matrix().into_inner();
            assert!((r - rotation(&eta)).norm() < 1e-14, "{a:?}");
            assert!((euler_of_quaternion(&q) - eta).norm() < 1e-12, "{a:?}");
        }
    }

    #[test]
    fn refuses_theta_at_ninety_degrees() {
        assert!(EulerKinematics::of(&Vector3::new(0.0, core::f64::consts::FRAC_PI_2, 0.0)).is_err());
        assert!(EulerKinematics::of(&Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    }
}
