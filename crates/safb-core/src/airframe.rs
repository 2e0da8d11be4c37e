//! Airframes (MODEL.md §9.2): the rotors' geometry, the rotor and motor
//! constants, the drag coefficients and the rigid body's mass and inertia.
//!
//! An [`Airframe`] is data, as [`Params`] is; the rigid-body plant and the
//! mixer validate it once.

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::error::{finite, invertible, non_negative, positive};
use crate::params::Params;
use crate::real::{lit, to_f64};
use crate::{Error, Real};

/// The largest condition number (2-norm) of the allocation matrix an
/// airframe may have ([`Airframe::validate`]).
pub const MAX_ALLOCATION_CONDITION: f64 = 1e6;

/// One rotor: where it sits on the body and which way its reaction torque
/// turns the body.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Rotor<T> {
    /// r_i, the hub's position in the body frame (x forward, y left, z up) \[m\].
    pub position: Vector3<T>,
    /// s_i = ±1, the sign of the rotor's reaction torque on the body,
    /// s_i k_m Ω_i² e3 (the rotor spins the other way).
    pub spin: T,
}

/// A quadrotor airframe: four rotors (r_i, s_i), k_f, k_m, the rotor-speed
/// limits, the motor time constant, the drag coefficients, mass and
/// inertia (MODEL.md §9.1–§9.2).
///
/// The presets carry §9.2's published values: [`Airframe::paper`] (the
/// paper's plus frame, Table 1), [`Airframe::crazyflie`] and
/// [`Airframe::quadx_1kg`].
///
/// ```
/// use safb_core::Airframe;
/// let cf = Airframe::<f64>::crazyflie();
/// assert_eq!(cf.mass, 0.030);
/// assert_eq!(cf.rotors.len(), 4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Airframe<T> {
    /// g \[m/s²\].
    pub gravity: T,
    /// m \[kg\].
    pub mass: T,
    /// J = diag(Ix, Iy, Iz) \[kg·m²\], body axes.
    pub inertia: Vector3<T>,
    /// Jr, one rotor's moment of inertia about its axis \[kg·m²\] (the gyroscopic term; 0: none).
    pub rotor_inertia: T,
    /// The four rotors.
    pub rotors: [Rotor<T>; 4],
    /// k_f, thrust coefficient \[N·s²\]: T_i = k_f Ω_i².
    pub thrust_coefficient: T,
    /// k_m, reaction-torque coefficient \[N·m·s²\]: |τ_i| = k_m Ω_i².
    pub moment_coefficient: T,
    /// Ωmin \[rad/s\].
    pub min_rotor_speed: T,
    /// Ωmax \[rad/s\].
    pub max_rotor_speed: T,
    /// τ_m, the motors' first-order time constant \[s\] (0: the rotors take the command at once).
    pub motor_time_constant: T,
    /// k_d, the rotor H-force coefficient in the rotor plane \[N·s²/m\]: H_i = −Ω_i K v_i (0: none).
    pub rotor_drag: T,
    /// k_z, the rotor H-force coefficient along the rotor axis \[N·s²/m\] (0: none).
    pub induced_drag: T,
    /// k_h, translational lift \[N·s²/m²\]: T_i += k_h (v_i,x² + v_i,y²) (0: none).
    pub translational_lift: T,
    /// k_flap, blade flapping \[N·s²\] (0: none).
    pub flapping: T,
    /// C_D = diag(c_Dx, c_Dy, c_Dz), the frame's parasitic drag \[N·s²/m²\], body axes: D = −|v_b| C_D v_b.
    pub parasitic_drag: Vector3<T>,
}

impl<T: Real> Airframe<T> {
    /// The plus frame of the paper's plant (MODEL.md §2): rotor 1 on +x,
    /// 2 on −y, 3 on −x, 4 on +y at the arm L, s = (−1, +1, −1, +1), so that
    /// U2 = b(Ω4² − Ω2²) = τx/L, U3 = b(Ω3² − Ω1²) = τy/L,
    /// U4 = d(Ω2² + Ω4² − Ω1² − Ω3²) and Ωr = Ω2 + Ω4 − Ω1 − Ω3. The rotor
    /// limit is `params.max_rotor_speed`, or thrust-to-weight 2 where it
    /// has none; no drag, no motor lag.
    ///
    /// ```
    /// use safb_core::{Airframe, Params};
    /// let a = Airframe::<f64>::plus(&Params::paper());
    /// assert_eq!(a.rotors[3].position.y, 0.23);
    /// ```
    #[must_use]
    pub fn plus(params: &Params<T>) -> Self {
        let (zero, one, l) = (T::zero(), T::one(), params.arm_length);
        let rotor = |x: T, y: T, spin: T| Rotor { position: Vector3::new(x, y, zero), spin };
        let max = params.max_rotor_speed.unwrap_or_else(|| params.hover_rotor_speed() * lit::<T>(2.0).sqrt());
        Self {
            gravity: params.gravity,
            mass: params.mass,
            inertia: Vector3::new(params.inertia_x, params.inertia_y, params.inertia_z),
            rotor_inertia: params.rotor_inertia,
            rotors: [rotor(l, zero, -one), rotor(zero, -l, one), rotor(-l, zero, -one), rotor(zero, l, one)],
            thrust_coefficient: params.thrust_factor,
            moment_coefficient: params.drag_factor,
            min_rotor_speed: zero,
            max_rotor_speed: max,
            motor_time_constant: zero,
            rotor_drag: zero,
            induced_drag: zero,
            translational_lift: zero,
            flapping: zero,
            parasitic_drag: Vector3::zeros(),
        }
    }

    /// The paper's vehicle (Table 1) on its plus frame, Ωmax at
    /// thrust-to-weight 2 (≈ 319.16 rad/s).
    #[must_use]
    pub fn paper() -> Self {
        Self::plus(&Params::paper().with_thrust_to_weight(lit(crate::params::DEFAULT_THRUST_TO_WEIGHT)))
    }

    /// An X frame: rotor i at d·(±1, ±1, 0) in rotorpy's order, front-left
    /// (+x, +y), front-right, back-right, back-left, with s = (+1, −1, +1, −1).
    fn x_frame(d: T) -> [Rotor<T>; 4] {
        let (zero, one) = (T::zero(), T::one());
        let rotor = |x: T, y: T, spin: T| Rotor { position: Vector3::new(x, y, zero), spin };
        [rotor(d, d, one), rotor(d, -d, -one), rotor(-d, -d, one), rotor(-d, d, -one)]
    }

    /// Bitcraze's Crazyflie 2 (Förster 2015; motor delay from Eschmann et
    /// al. 2024; rotor drag as rotorpy 3): 30 g, arm 0.043 m on an X frame,
    /// k_f 2.3e-8, k_m 7.8e-10, Ω ≤ 2 500 rad/s, τ_m 72 ms.
    #[must_use]
    pub fn crazyflie() -> Self {
        let arm = lit::<T>(0.043);
        Self {
            gravity: lit(9.81),
            mass: lit(0.030),
            inertia: Vector3::new(lit(1.43e-5), lit(1.43e-5), lit(2.89e-5)),
            rotor_inertia: T::zero(),
            rotors: Self::x_frame(arm * lit::<T>(core::f64::consts::FRAC_1_SQRT_2)),
            thrust_coefficient: lit(2.3e-8),
            moment_coefficient: lit(7.8e-10),
            min_rotor_speed: T::zero(),
            max_rotor_speed: lit(2500.0),
            motor_time_constant: lit(0.072),
            rotor_drag: lit(1.02506e-6),
            induced_drag: lit(7.553e-7),
            translational_lift: T::zero(),
            flapping: T::zero(),
            parasitic_drag: Vector3::zeros(),
        }
    }

    /// PX4's SIH quadrotor defaults (SIH_MASS 1 kg, SIH_IXX… 0.025, 0.025,
    /// 0.030, SIH_L_ROLL 0.17 m per axis, SIH_T_MAX 5 N at Ω 1 000 rad/s,
    /// SIH_T_TAU 50 ms, c_D 0.01): an X frame of arm 0.24 m.
    #[must_use]
    pub fn quadx_1kg() -> Self {
        Self {
            gravity: lit(9.81),
            mass: lit(1.0),
            inertia: Vector3::new(lit(0.025), lit(0.025), lit(0.030)),
            rotor_inertia: T::zero(),
            rotors: Self::x_frame(lit(0.17)),
            thrust_coefficient: lit(5e-6),
            moment_coefficient: lit(1e-7),
            min_rotor_speed: T::zero(),
            max_rotor_speed: lit(1000.0),
            motor_time_constant: lit(0.05),
            rotor_drag: T::zero(),
            induced_drag: T::zero(),
            translational_lift: T::zero(),
            flapping: T::zero(),
            parasitic_drag: Vector3::repeat(lit(0.01)),
        }
    }

    /// Checks the airframe once, for the plant and the mixer: every field
    /// finite; m, Ix, Iy, Iz, k_f, k_m > 0 with finite reciprocals; g > 0;
    /// Jr, τ_m and every drag coefficient ≥ 0; each spin exactly ±1; no
    /// rotor at the centre (r_i,x² + r_i,y² > 0); 0 ≤ Ωmin < Ωmax;
    /// 4 k_f Ωmax² > m g; the allocation matrix ([`Airframe::allocation`])
    /// invertible with a 2-norm condition number at most
    /// [`MAX_ALLOCATION_CONDITION`]; and hover possible, every rotor's
    /// share of m g with no torque, m g·(A⁻¹e1)_i, strictly between Ω²min
    /// and Ω²max.
    ///
    /// The error names the field: `"mass"`, `"thrust_coefficient"`,
    /// `"max_rotor_speed"`, `"parasitic_drag"`, `"rotor.spin"`,
    /// `"rotor.position"` (a rotor at the centre or not finite), `"rotors"`
    /// (a singular or ill-conditioned geometry, or one that cannot hover
    /// level: the value is the condition number or the rotor's thrust
    /// share).
    ///
    /// ```
    /// use safb_core::Airframe;
    /// assert!(Airframe::<f64>::quadx_1kg().validate().is_ok());
    /// let mut a = Airframe::<f64>::crazyflie();
    /// a.max_rotor_speed = 1000.0; // 4 k_f Ωmax² = 0.092 N < m g = 0.294 N
    /// let e = a.validate().unwrap_err();
    /// assert!(matches!(e, safb_core::Error::InvalidParameter { name: "max_rotor_speed", .. }));
    /// ```
    pub fn validate(&self) -> Result<(), Error> {
        self.checked_allocation().map(|_| ())
    }

    /// Everything [`Airframe::validate`] checks; on success the allocation
    /// matrix A and its inverse.
    pub(crate) fn checked_allocation(&self) -> Result<(Matrix4<T>, Matrix4<T>), Error> {
        positive("gravity", self.gravity)?;
        invertible("mass", self.mass)?;
        invertible("inertia", self.inertia.x)?;
        invertible("inertia", self.inertia.y)?;
        invertible("inertia", self.inertia.z)?;
        non_negative("rotor_inertia", self.rotor_inertia)?;
        for rotor in &self.rotors {
            for x in rotor.position.iter() {
                finite("rotor.position", *x)?;
            }
            if rotor.spin != T::one() && rotor.spin != -T::one() {
                return Err(Error::InvalidParameter {
                    name: "rotor.spin",
                    value: to_f64(rotor.spin),
                    requirement: "exactly +1 or -1",
                });
            }
            let (x, y) = (rotor.position.x, rotor.position.y);
            if x * x + y * y <= T::zero() {
                return Err(Error::InvalidParameter {
                    name: "rotor.position",
                    value: to_f64((x * x + y * y).sqrt()),
                    requirement: "off the centre: a rotor on the z axis makes no roll or pitch torque",
                });
            }
        }
        invertible("thrust_coefficient", self.thrust_coefficient)?;
        invertible("moment_coefficient", self.moment_coefficient)?;
        non_negative("min_rotor_speed", self.min_rotor_speed)?;
        positive("max_rotor_speed", self.max_rotor_speed)?;
        if self.min_rotor_speed >= self.max_rotor_speed {
            return Err(Error::InvalidParameter {
                name: "min_rotor_speed",
                value: to_f64(self.min_rotor_speed),
                requirement: "below max_rotor_speed",
            });
        }
        let weight = self.mass * self.gravity;
        let max_squared = self.max_rotor_speed * self.max_rotor_speed;
        let min_squared = self.min_rotor_speed * self.min_rotor_speed;
        // 4 k_f Ωmax² > m g, or the vehicle cannot hover (false for an overflow to ∞ too).
        let max_thrust = lit::<T>(4.0) * self.thrust_coefficient * max_squared;
        if !(max_thrust.is_finite() && max_thrust > weight) {
            return Err(Error::InvalidParameter {
                name: "max_rotor_speed",
                value: to_f64(self.max_rotor_speed),
                requirement: "above the hover speed sqrt(m g / 4 k_f), with 4 k_f max_rotor_speed^2 finite: at or below it the vehicle cannot hover",
            });
        }
        non_negative("motor_time_constant", self.motor_time_constant)?;
        non_negative("rotor_drag", self.rotor_drag)?;
        non_negative("induced_drag", self.induced_drag)?;
        non_negative("translational_lift", self.translational_lift)?;
        non_negative("flapping", self.flapping)?;
        for c in self.parasitic_drag.iter() {
            non_negative("parasitic_drag", *c)?;
        }

        let allocation = self.allocation();
        let condition = condition_number(&allocation);
        let inverse = match allocation.try_inverse() {
            Some(inverse)
                if condition <= lit(MAX_ALLOCATION_CONDITION)
                    && inverse.iter().all(nalgebra::ComplexField::is_finite) =>
            {
                inverse
            }
            _ => {
                return Err(Error::InvalidParameter {
                    name: "rotors",
                    value: to_f64(condition),
                    requirement: "a geometry whose allocation matrix is invertible with condition number <= 1e6 (this one is singular or ill-conditioned: rotors on one line, or spins that cancel no yaw)",
                });
            }
        };
        // Every field is finite here, and A⁻¹ too: the comparisons below see no NaN.
        // Hover: each rotor's share of the weight with no torque, m g (A⁻¹e1)_i, in (Ω²min, Ω²max).
        let hover = inverse * Vector4::new(weight, T::zero(), T::zero(), T::zero());
        for share in hover.iter() {
            if *share <= T::zero() {
                return Err(Error::InvalidParameter {
                    name: "rotors",
                    value: to_f64(*share),
                    requirement: "around the centre of mass: hovering with no torque needs every rotor's thrust > 0",
                });
            }
            if *share >= max_squared {
                return Err(Error::InvalidParameter {
                    name: "max_rotor_speed",
                    value: to_f64(self.max_rotor_speed),
                    requirement: "above every rotor's hover speed: a rotor would have to exceed it to hover level",
                });
            }
            if *share <= min_squared {
                return Err(Error::InvalidParameter {
                    name: "min_rotor_speed",
                    value: to_f64(self.min_rotor_speed),
                    requirement:
                        "below every rotor's hover speed: the rotors at min_rotor_speed would lift more than the weight",
                });
            }
        }
        Ok((allocation, inverse))
    }

    /// The allocation matrix A, the wrench w = (T, τx, τy, τz) = A·(Ω1², …, Ω4²)
    /// (MODEL.md §9.2): column i is (k_f, k_f r_i,y, −k_f r_i,x, s_i k_m),
    /// from τ = Σ r_i × (k_f Ω_i² e3) + Σ s_i k_m Ω_i² e3. Not validated:
    /// see [`Airframe::validate`] and [`Mixer`](crate::Mixer).
    ///
    /// ```
    /// use safb_core::Airframe;
    /// let a = Airframe::<f64>::paper().allocation();
    /// let (b, l) = (3.13e-5, 0.23);
    /// assert_eq!(a.row(0).sum(), 4.0 * b);          // U1 = b ΣΩ²
    /// assert!((a.m24 - b * l).abs() < 1e-18);       // τx = b L (Ω4² − Ω2²)
    /// assert!((a.m22 + b * l).abs() < 1e-18);
    /// ```
    #[must_use]
    pub fn allocation(&self) -> Matrix4<T> {
        let (k_f, k_m) = (self.thrust_coefficient, self.moment_coefficient);
        let column = |r: &Rotor<T>| Vector4::new(k_f, k_f * r.position.y, -k_f * r.position.x, r.spin * k_m);
        let [r1, r2, r3, r4] = &self.rotors;
        Matrix4::from_columns(&[column(r1), column(r2), column(r3), column(r4)])
    }

    /// The largest thrust, 4 k_f Ωmax² \[N\].
    pub fn max_thrust(&self) -> T {
        lit::<T>(4.0) * self.thrust_coefficient * self.max_rotor_speed * self.max_rotor_speed
    }

    /// Thrust-to-weight, 4 k_f Ωmax² / (m g).
    pub fn thrust_to_weight(&self) -> T {
        self.max_thrust() / (self.mass * self.gravity)
    }

    /// The hover speed √(m g / 4 k_f) \[rad/s\].
    pub fn hover_rotor_speed(&self) -> T {
        (self.mass * self.gravity / (lit::<T>(4.0) * self.thrust_coefficient)).sqrt()
    }

    /// The largest |r_i,y|, the roll lever (the plus frame's L; a/√2 for
    /// an X frame of arm a).
    pub fn roll_lever(&self) -> T {
        self.rotors.iter().map(|r| r.position.y.abs()).fold(T::zero(), nalgebra::RealField::max)
    }

    /// The largest |r_i,x|, the pitch lever.
    pub fn pitch_lever(&self) -> T {
        self.rotors.iter().map(|r| r.position.x.abs()).fold(T::zero(), nalgebra::RealField::max)
    }

    /// What the paper's laws take: the [`Params`] of this airframe, its arm
    /// the largest roll lever (the paper's U2 = τx/L), k_f and k_m as b and
    /// d, Ωmax as the rotor limit.
    pub fn params(&self) -> Params<T> {
        Params {
            gravity: self.gravity,
            mass: self.mass,
            arm_length: self.roll_lever(),
            inertia_x: self.inertia.x,
            inertia_y: self.inertia.y,
            inertia_z: self.inertia.z,
            rotor_inertia: self.rotor_inertia,
            thrust_factor: self.thrust_coefficient,
            drag_factor: self.moment_coefficient,
            max_rotor_speed: Some(self.max_rotor_speed),
        }
    }
}

/// σmax/σmin of a 4 × 4 matrix in the 2-norm (∞ when singular, or when the
/// SVD does not converge).
fn condition_number<T: Real>(a: &Matrix4<T>) -> T {
    let infinite = T::one() / T::zero();
    let Some(svd) = nalgebra::SVD::try_new_unordered(*a, false, false, T::default_epsilon(), 1000) else {
        return infinite;
    };
    let (largest, smallest) = (svd.singular_values.max(), svd.singular_values.min());
    if smallest > T::zero() {
        largest / smallest
    } else {
        infinite
    }
}
