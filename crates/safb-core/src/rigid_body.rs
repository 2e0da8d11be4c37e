//! The rigid-body plant (MODEL.md §9.1): quaternion attitude, body rates,
//! the rotors' gyroscopic term, rotor H-force and parasitic drag against
//! the airspeed, and first-order motor lag, on any four-rotor [`Airframe`].
//!
//! ```text
//! ṗ = v
//! m v̇ = −m g e3 + R (Σ T_i e3 + Σ H_i + D) + f_ext
//! q̇ = ½ q ⊗ (0, ω)
//! J ω̇ = τ − ω × (J ω) + Jr ω × (Ωr e3) + τ_ext
//! Ω̇_i = (Ω_cmd,i − Ω_i) / τ_m
//!
//! T_i = k_f Ω_i² + k_h (v_i,x² + v_i,y²)      H_i = −Ω_i K v_i,  K = diag(k_d, k_d, k_z)
//! v_i = v_b + ω × r_i                          v_b = Rᵀ (v − wind)
//! D = −|v_b| C_D v_b                           Ωr = Σ s_i Ω_i
//! τ = Σ r_i × (T_i e3 + H_i) + Σ s_i k_m Ω_i² e3 − Σ k_flap Ω_i (v_i × e3)
//! ```
//!
//! The paper's plant ([`Quadrotor`](crate::Quadrotor), MODEL.md §2) is
//! this one on a plus frame without drag, with the kinematics linearised
//! (η̇ = ω) and the gyroscopic term's sign flipped.

use core::ops::{Add, Mul, Sub};

use nalgebra::{Matrix3, Matrix4, Quaternion, Vector3, Vector4};

use crate::airframe::Airframe;
use crate::disturbance::Wrench;
use crate::error::{invertible, non_negative, positive, Error};
use crate::kinematics::{euler_of_quaternion, euler_state_of, quaternion_of_euler, EulerKinematics};
use crate::real::{all_finite, clamped, lit, to_f64};
use crate::state::State;
use crate::Real;

/// The state of the rigid-body plant (MODEL.md §9.1): position and
/// velocity in the inertial frame (z up), the attitude as a unit
/// quaternion (body → inertial), the body rates and the rotor speeds.
///
/// [`to_state`](Self::to_state) and [`from_state`](Self::from_state) read
/// and write the paper's 12-state (Z-Y-X Euler angles and Euler-angle
/// rates η̇ = W(η)·ω). The same layout carries a time derivative
/// ([`RigidBody::derivative`]): ṗ, v̇, q̇, ω̇, Ω̇.
///
/// Default: level at the origin, at rest, rotors stopped.
///
/// ```
/// use nalgebra::{Vector3, Vector4};
/// use safb_core::{RigidBodyState, State};
/// let mut x = State::<f64>::zeros();
/// x.attitude = Vector3::new(0.1, -0.2, 0.3);
/// x.rates = Vector3::new(0.5, 0.0, -0.4); // Euler-angle rates
/// let rigid = RigidBodyState::from_state(&x, Vector4::repeat(200.0))?;
/// let back = rigid.to_state()?;
/// assert!((back.attitude - x.attitude).norm() < 1e-14);
/// assert!((back.rates - x.rates).norm() < 1e-14);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct RigidBodyState<T: Real> {
    /// p, the centre of mass (x, y, z) \[m\], inertial frame, z up.
    pub position: Vector3<T>,
    /// v = ṗ [m/s], inertial frame.
    pub velocity: Vector3<T>,
    /// q = (w, x, y, z), the unit quaternion of R, body → inertial
    /// (serialised as nalgebra stores it, scalar last: `[x, y, z, w]`).
    pub attitude: Quaternion<T>,
    /// ω = (p, q, r), the body rates [rad/s], body axes.
    pub body_rates: Vector3<T>,
    /// Ω1…Ω4, the rotor speeds [rad/s], in the airframe's rotor order.
    pub rotor_speeds: Vector4<T>,
}

impl<T: Real> Default for RigidBodyState<T> {
    fn default() -> Self {
        Self {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            attitude: Quaternion::identity(),
            body_rates: Vector3::zeros(),
            rotor_speeds: Vector4::zeros(),
        }
    }
}

impl<T: Real> RigidBodyState<T> {
    /// From the paper's 12-state (Z-Y-X Euler angles η, Euler-angle rates
    /// η̇) and the rotor speeds Ω1…Ω4 [rad/s]: q of η, ω = W(η)⁻¹ η̇.
    ///
    /// Refuses a non-finite value ([`Error::NonFiniteMeasurement`], naming
    /// `"x1"`…`"x12"` or `"rotor_speeds"`) and, as [`to_state`](Self::to_state)
    /// does, |cos θ| below [`MIN_COS_TILT`](crate::MIN_COS_TILT)
    /// ([`Error::ThrustAxisDegenerate`]): the two conversions share one domain.
    pub fn from_state(state: &State<T>, rotor_speeds: Vector4<T>) -> Result<Self, Error> {
        state.check_finite()?;
        if !all_finite([rotor_speeds.x, rotor_speeds.y, rotor_speeds.z, rotor_speeds.w]) {
            return Err(Error::NonFiniteMeasurement { name: "rotor_speeds" });
        }
        let kinematics = EulerKinematics::of(&state.attitude)?;
        Ok(Self {
            position: state.position,
            velocity: state.velocity,
            attitude: quaternion_of_euler(&state.attitude),
            body_rates: kinematics.body_rates(&state.rates),
            rotor_speeds,
        })
    }

    /// The paper's 12-state: η = (φ, θ, ψ) of q (Z-Y-X) and the
    /// Euler-angle rates η̇ = W(η)·ω; position and velocity as they are.
    ///
    /// Refuses a non-finite state ([`Error::NonFiniteState`]) and θ within
    /// about 0.6° of ±90°, where W(η) holds 1/cos θ
    /// ([`Error::ThrustAxisDegenerate`], |cos θ| < [`MIN_COS_TILT`](crate::MIN_COS_TILT)).
    pub fn to_state(&self) -> Result<State<T>, Error> {
        self.to_state_with_kinematics().map(|(state, _)| state)
    }

    /// [`to_state`](Self::to_state) and W(η) at its attitude, which a law
    /// on body rates can take instead of building it again
    /// ([`Controller::command_with_kinematics`](crate::Controller::command_with_kinematics)).
    ///
    /// ```
    /// use safb_core::RigidBodyState;
    /// let (x, w) = RigidBodyState::<f64>::default().to_state_with_kinematics()?;
    /// assert_eq!(w.trig.cos_tilt(), 1.0);
    /// assert_eq!(w.body_rates(&x.rates), nalgebra::Vector3::zeros());
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    #[inline]
    pub fn to_state_with_kinematics(&self) -> Result<(State<T>, EulerKinematics<T>), Error> {
        if !self.is_finite() {
            return Err(Error::NonFiniteState);
        }
        euler_state_of(&self.position, &self.velocity, &self.attitude, &self.body_rates)
    }

    /// η = (φ, θ, ψ), the Z-Y-X Euler angles of the attitude \[rad\].
    #[must_use]
    pub fn euler_angles(&self) -> Vector3<T> {
        euler_of_quaternion(&self.attitude)
    }

    /// R, the rotation body → inertial of the attitude (taken as a unit quaternion).
    #[must_use]
    pub fn rotation(&self) -> Matrix3<T> {
        rotation_of(&self.attitude)
    }

    /// Whether every component is finite (branch-free).
    pub fn is_finite(&self) -> bool {
        let (p, v, q, w, o) = (&self.position, &self.velocity, &self.attitude, &self.body_rates, &self.rotor_speeds);
        all_finite([p.x, p.y, p.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k, w.x, w.y, w.z, o.x, o.y, o.z, o.w])
    }

    /// `Ok` when every component is finite, else
    /// [`Error::NonFiniteMeasurement`] naming the first bad field
    /// (`"position"`, `"velocity"`, `"attitude"`, `"body_rates"`, `"rotor_speeds"`).
    pub fn check_finite(&self) -> Result<(), Error> {
        let (p, v, q, w, o) = (&self.position, &self.velocity, &self.attitude, &self.body_rates, &self.rotor_speeds);
        let fields: [(&'static str, bool); 5] = [
            ("position", all_finite([p.x, p.y, p.z])),
            ("velocity", all_finite([v.x, v.y, v.z])),
            ("attitude", all_finite([q.w, q.i, q.j, q.k])),
            ("body_rates", all_finite([w.x, w.y, w.z])),
            ("rotor_speeds", all_finite([o.x, o.y, o.z, o.w])),
        ];
        match fields.iter().find(|(_, ok)| !ok) {
            Some(&(name, _)) => Err(Error::NonFiniteMeasurement { name }),
            None => Ok(()),
        }
    }
}

impl<T: Real> Add for RigidBodyState<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            position: self.position + o.position,
            velocity: self.velocity + o.velocity,
            attitude: self.attitude + o.attitude,
            body_rates: self.body_rates + o.body_rates,
            rotor_speeds: self.rotor_speeds + o.rotor_speeds,
        }
    }
}

impl<T: Real> Sub for RigidBodyState<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            position: self.position - o.position,
            velocity: self.velocity - o.velocity,
            attitude: self.attitude - o.attitude,
            body_rates: self.body_rates - o.body_rates,
            rotor_speeds: self.rotor_speeds - o.rotor_speeds,
        }
    }
}

impl<T: Real> Mul<T> for RigidBodyState<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, h: T) -> Self {
        Self {
            position: self.position * h,
            velocity: self.velocity * h,
            attitude: self.attitude * h,
            body_rates: self.body_rates * h,
            rotor_speeds: self.rotor_speeds * h,
        }
    }
}

/// What acts on the vehicle besides gravity and its rotors over a step:
/// the wind and an external wrench (a [`Wrench`], as the paper's plant takes).
///
/// Default: calm, no wrench.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Environment<T: Real> {
    /// The wind's velocity [m/s], inertial frame: the airspeed is v − wind.
    pub wind: Vector3<T>,
    /// f_ext, a force on the centre of mass \[N\], inertial frame.
    pub force: Vector3<T>,
    /// τ_ext, a torque about the body axes [N·m], body frame.
    pub torque: Vector3<T>,
}

impl<T: Real> Default for Environment<T> {
    fn default() -> Self {
        Self { wind: Vector3::zeros(), force: Vector3::zeros(), torque: Vector3::zeros() }
    }
}

impl<T: Real> From<Wrench<T>> for Environment<T> {
    /// The wrench in calm air.
    fn from(w: Wrench<T>) -> Self {
        Self { wind: Vector3::zeros(), force: w.force, torque: w.torque }
    }
}

impl<T: Real> Environment<T> {
    /// A wind [m/s, inertial] and a wrench (force inertial, torque body).
    #[must_use]
    pub fn new(wind: Vector3<T>, wrench: &Wrench<T>) -> Self {
        Self { wind, force: wrench.force, torque: wrench.torque }
    }

    /// `Ok` when every component is finite, else
    /// [`Error::NonFiniteMeasurement`] naming `"wind"`, `"force"` or `"torque"`.
    pub fn check_finite(&self) -> Result<(), Error> {
        let (w, f, t) = (&self.wind, &self.force, &self.torque);
        if !all_finite([w.x, w.y, w.z]) {
            return Err(Error::NonFiniteMeasurement { name: "wind" });
        }
        if !all_finite([f.x, f.y, f.z]) {
            return Err(Error::NonFiniteMeasurement { name: "force" });
        }
        if !all_finite([t.x, t.y, t.z]) {
            return Err(Error::NonFiniteMeasurement { name: "torque" });
        }
        Ok(())
    }
}

/// The coefficients of the airspeed-dependent terms, present when any is not 0.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Aerodynamics<T> {
    /// K = diag(k_d, k_d, k_z) \[N·s²/m\], the rotor H-force.
    rotor_drag: Vector3<T>,
    /// k_h \[N·s²/m²\], translational lift.
    lift: T,
    /// k_flap \[N·s²\], blade flapping.
    flapping: T,
    /// C_D = diag(c_Dx, c_Dy, c_Dz) \[N·s²/m²\], the frame's parasitic drag.
    parasitic: Vector3<T>,
    /// Whether k_h or k_flap is not 0 (else each rotor adds its H-force alone).
    lift_or_flapping: bool,
    /// Whether C_D is not 0 (else no |v_b| to take).
    parasitic_on: bool,
}

impl<T: Real> Aerodynamics<T> {
    /// The body-frame force and torque of the airspeed-dependent terms at
    /// airspeed v_b and body rates ω, rotors at Ω_i on arms r_i:
    /// Σ (k_h |v_i,xy|² e3 + H_i) + D and their moments, minus the flapping moments.
    #[inline(always)]
    fn wrench(
        &self,
        airspeed: &Vector3<T>,
        body_rates: &Vector3<T>,
        speeds: &Vector4<T>,
        arms: &[Vector3<T>; 4],
    ) -> (Vector3<T>, Vector3<T>) {
        let zero = T::zero();
        let mut force = if self.parasitic_on {
            -self.parasitic.component_mul(airspeed) * airspeed.norm_squared().fsqrt()
        } else {
            Vector3::zeros()
        };
        let mut torque = Vector3::zeros();
        if self.lift_or_flapping {
            for (arm, &speed) in arms.iter().zip(speeds.iter()) {
                let hub = airspeed + body_rates.cross(arm);
                let lift = self.lift * (hub.x * hub.x + hub.y * hub.y);
                let h = self.rotor_drag.component_mul(&hub) * (-speed);
                let f = Vector3::new(h.x, h.y, h.z + lift);
                force += f;
                // − k_flap Ω_i (v_i × e3), v × e3 = (v_y, −v_x, 0).
                torque += arm.cross(&f) + Vector3::new(-hub.y, hub.x, zero) * (self.flapping * speed);
            }
        } else {
            // The terms above with k_h = k_flap = 0: the H-forces and their moments.
            for (arm, &speed) in arms.iter().zip(speeds.iter()) {
                let h = self.rotor_drag.component_mul(&(airspeed + body_rates.cross(arm))) * (-speed);
                force += h;
                torque += arm.cross(&h);
            }
        }
        (force, torque)
    }
}

/// The rotors' wrench at one set of speeds: the allocation's k_f ΣΩ², its
/// moments and the reaction torques, and Ωr.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RotorWrench<T> {
    /// Σ k_f Ω_i² \[N\], along body z.
    thrust: T,
    /// Σ r_i × k_f Ω_i² e3 + Σ s_i k_m Ω_i² e3 [N·m], body axes.
    torque: Vector3<T>,
    /// Ωr = Σ s_i Ω_i [rad/s].
    residual_speed: T,
}

/// What a step holds: the clipped command and the environment, scaled once.
#[derive(Debug, Clone, Copy)]
struct Held<T> {
    /// Ω_cmd clipped to [Ωmin, Ωmax].
    commanded: Vector4<T>,
    /// The wind [m/s], inertial.
    wind: Vector3<T>,
    /// f_ext/m − g e3 [m/s²].
    acceleration: Vector3<T>,
    /// J⁻¹ τ_ext [rad/s²].
    angular_acceleration: Vector3<T>,
    /// The rotors' wrench at the command, when τ_m = 0 (the rotors turn at
    /// the command all step): computed once, not per stage.
    fixed_rotors: Option<RotorWrench<T>>,
}

/// A validated rigid-body quadrotor (MODEL.md §9.1) on an [`Airframe`],
/// with what its step derives once: 1/m, J⁻¹, the inertia ratios, Jr/J,
/// the allocation of Ω² to thrust and torque, 1/τ_m.
///
/// ```text
/// ṗ = v                                   q̇ = ½ q ⊗ (0, ω)
/// m v̇ = −m g e3 + R (Σ T_i e3 + Σ H_i + D) + f_ext
/// J ω̇ = τ − ω × (J ω) + Jr ω × (Ωr e3) + τ_ext
/// Ω̇_i = (Ω_cmd,i − Ω_i) / τ_m             (τ_m = 0: Ω_i = Ω_cmd,i)
/// ```
///
/// The module's docs give every term. The rotors spin opposite to their
/// reaction torque's sign s_i, so their angular momentum is −Jr Ωr e3.
///
/// # Example
/// ```
/// use nalgebra::{Vector3, Vector4};
/// use safb_core::{Airframe, Environment, RigidBody};
/// let plant = RigidBody::new(Airframe::<f64>::crazyflie())?;
/// let hover = plant.hover_state(Vector3::new(0.0, 0.0, 1.0));
/// let command = Vector4::repeat(plant.hover_speed());
/// let mut x = hover;
/// for _ in 0..1000 {
///     x = plant.step(&x, &command, &Environment::default(), 1e-3);
/// }
/// assert!((x.position - hover.position).norm() < 1e-12); // thrust balances weight
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody<T: Real> {
    airframe: Airframe<T>,
    /// 1/m \[1/kg\].
    inverse_mass: T,
    /// (1/Ix, 1/Iy, 1/Iz).
    inverse_inertia: Vector3<T>,
    /// ((Iy − Iz)/Ix, (Iz − Ix)/Iy, (Ix − Iy)/Iz): −J⁻¹(ω × Jω) = ratios ∘ (qr, rp, pq).
    inertia_ratios: Vector3<T>,
    /// (Jr/Ix, Jr/Iy): J⁻¹ Jr ω × (Ωr e3) = Ωr (Jr/Ix · q, −Jr/Iy · p, 0);
    /// `None` for Jr = 0.
    gyroscopic: Option<(T, T)>,
    /// g e3 [m/s²].
    gravity: Vector3<T>,
    /// Rows thrust, τx, τy, τz per Ω_i²: column i is (k_f, k_f r_i,y, −k_f r_i,x, s_i k_m).
    allocation: Matrix4<T>,
    /// (s_1, …, s_4).
    spins: Vector4<T>,
    /// r_1 … r_4 \[m\], body frame.
    arms: [Vector3<T>; 4],
    /// 1/τ_m \[1/s\]; `None` for τ_m = 0.
    inverse_time_constant: Option<T>,
    /// The airspeed-dependent terms; `None` when every coefficient is 0.
    aerodynamics: Option<Aerodynamics<T>>,
    /// √(m g / 4 k_f) [rad/s].
    hover_speed: T,
}

/// The rotors' names in errors, by index.
const ROTOR_NAMES: [&str; 4] = ["airframe.rotors[0]", "airframe.rotors[1]", "airframe.rotors[2]", "airframe.rotors[3]"];

impl<T: Real> RigidBody<T> {
    /// Checks what the plant needs of the airframe and derives its
    /// constants: g, Jr, k_m, Ωmin, τ_m and every drag coefficient finite
    /// and ≥ 0; m, Ix, Iy, Iz finite and > 0 with finite reciprocals; k_f
    /// finite and > 0; Ωmax finite and ≥ Ωmin; 1/τ_m finite when τ_m > 0;
    /// every rotor's position and spin finite. Errors name the field
    /// (`"airframe.mass"`, `"airframe.inertia.y"`, `"airframe.rotors[2]"`, …).
    ///
    /// ```
    /// use safb_core::{Airframe, Error, RigidBody};
    /// let heavy = Airframe::<f64> { mass: -1.0, ..Airframe::quadx_1kg() };
    /// assert!(matches!(RigidBody::new(heavy), Err(Error::InvalidParameter { name: "airframe.mass", .. })));
    /// ```
    ///
    /// The plant checks only what its equations need, so that a body in
    /// free fall (g = 0) or with its rotors at the centre can be integrated;
    /// [`Airframe::validate`] (the geometry's conditioning, Ωmax above
    /// hover) is the closed loop's ([`RigidBodyLoop`](crate::RigidBodyLoop))
    /// and the mixer's.
    pub fn new(airframe: Airframe<T>) -> Result<Self, Error> {
        let a = &airframe;
        let gravity = non_negative("airframe.gravity", a.gravity)?;
        let mass = invertible("airframe.mass", a.mass)?;
        let inertia = Vector3::new(
            invertible("airframe.inertia.x", a.inertia.x)?,
            invertible("airframe.inertia.y", a.inertia.y)?,
            invertible("airframe.inertia.z", a.inertia.z)?,
        );
        let rotor_inertia = non_negative("airframe.rotor_inertia", a.rotor_inertia)?;
        let thrust = positive("airframe.thrust_coefficient", a.thrust_coefficient)?;
        let moment = non_negative("airframe.moment_coefficient", a.moment_coefficient)?;
        let min_speed = non_negative("airframe.min_rotor_speed", a.min_rotor_speed)?;
        if !(a.max_rotor_speed.is_finite() && a.max_rotor_speed >= min_speed) {
            return Err(Error::InvalidParameter {
                name: "airframe.max_rotor_speed",
                value: to_f64(a.max_rotor_speed),
                requirement: "finite and >= airframe.min_rotor_speed",
            });
        }
        let time_constant = non_negative("airframe.motor_time_constant", a.motor_time_constant)?;
        let inverse_time_constant = if time_constant > T::zero() {
            Some(T::one() / invertible("airframe.motor_time_constant", time_constant)?)
        } else {
            None
        };
        let aero = Aerodynamics {
            rotor_drag: Vector3::new(
                non_negative("airframe.rotor_drag", a.rotor_drag)?,
                a.rotor_drag,
                non_negative("airframe.induced_drag", a.induced_drag)?,
            ),
            lift: non_negative("airframe.translational_lift", a.translational_lift)?,
            flapping: non_negative("airframe.flapping", a.flapping)?,
            parasitic: Vector3::new(
                non_negative("airframe.parasitic_drag.x", a.parasitic_drag.x)?,
                non_negative("airframe.parasitic_drag.y", a.parasitic_drag.y)?,
                non_negative("airframe.parasitic_drag.z", a.parasitic_drag.z)?,
            ),
            lift_or_flapping: a.translational_lift != T::zero() || a.flapping != T::zero(),
            parasitic_on: a.parasitic_drag != Vector3::zeros(),
        };
        let zero = T::zero();
        let drag_off = aero.rotor_drag == Vector3::zeros() && !aero.lift_or_flapping && !aero.parasitic_on;
        for (rotor, &name) in a.rotors.iter().zip(ROTOR_NAMES.iter()) {
            let r = &rotor.position;
            if !all_finite([r.x, r.y, r.z, rotor.spin]) {
                let bad = [r.x, r.y, r.z, rotor.spin].into_iter().find(|v| !v.is_finite()).unwrap_or(zero);
                return Err(Error::InvalidParameter {
                    name,
                    value: to_f64(bad),
                    requirement: "a finite position and spin",
                });
            }
        }
        let arms = a.rotors.map(|r| r.position);
        let spins = Vector4::from(a.rotors.map(|r| r.spin));
        let [c1, c2, c3, c4] =
            a.rotors.map(|r| Vector4::new(thrust, thrust * r.position.y, -thrust * r.position.x, r.spin * moment));
        let allocation = Matrix4::from_columns(&[c1, c2, c3, c4]);
        let one = T::one();
        let inverse_inertia = Vector3::new(one / inertia.x, one / inertia.y, one / inertia.z);
        let plant = Self {
            airframe,
            inverse_mass: one / mass,
            inverse_inertia,
            inertia_ratios: Vector3::new(
                (inertia.y - inertia.z) * inverse_inertia.x,
                (inertia.z - inertia.x) * inverse_inertia.y,
                (inertia.x - inertia.y) * inverse_inertia.z,
            ),
            gyroscopic: (rotor_inertia > zero)
                .then(|| (rotor_inertia * inverse_inertia.x, rotor_inertia * inverse_inertia.y)),
            gravity: Vector3::new(zero, zero, gravity),
            allocation,
            spins,
            arms,
            inverse_time_constant,
            aerodynamics: if drag_off { None } else { Some(aero) },
            hover_speed: (mass * gravity / (lit::<T>(4.0) * thrust)).sqrt(),
        };
        let derived = [
            ("hover_rotor_speed", plant.hover_speed),
            ("inertia_ratios", plant.inertia_ratios.norm_squared()),
            ("rotor_inertia / inertia", plant.gyroscopic.map_or(zero, |(x, y)| x + y)),
            ("allocation", plant.allocation.norm_squared()),
        ];
        for (name, value) in derived {
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    name,
                    value: to_f64(value),
                    requirement: "finite (derived from the airframe, MODEL.md §9.1)",
                });
            }
        }
        Ok(plant)
    }

    /// The airframe it was built from.
    pub fn airframe(&self) -> &Airframe<T> {
        &self.airframe
    }

    /// The hover speed √(m g / 4 k_f) [rad/s]: the four rotors at it carry the weight.
    pub fn hover_speed(&self) -> T {
        self.hover_speed
    }

    /// Level (q = 1) at `position` \[m\], at rest, every rotor at the hover speed.
    #[must_use]
    pub fn hover_state(&self, position: Vector3<T>) -> RigidBodyState<T> {
        RigidBodyState { position, rotor_speeds: Vector4::repeat(self.hover_speed), ..RigidBodyState::default() }
    }

    /// Ωr = Σ s_i Ω_i [rad/s], the residual rotor speed of x's rotors (on
    /// the plus frame Ω2 + Ω4 − Ω1 − Ω3, as MODEL.md §2).
    pub fn residual_speed(&self, x: &RigidBodyState<T>) -> T {
        self.spins.dot(&x.rotor_speeds)
    }

    /// Rotor speeds clipped to [Ωmin, Ωmax]; a non-finite speed becomes
    /// Ωmin (the rotor idles), never NaN.
    #[must_use]
    pub fn clip_speeds(&self, speeds: &Vector4<T>) -> Vector4<T> {
        let (lo, hi) = (self.airframe.min_rotor_speed, self.airframe.max_rotor_speed);
        speeds.map(|w| if w.is_finite() { clamped(w, lo, hi) } else { lo })
    }

    /// The time derivative (ṗ, v̇, q̇, ω̇, Ω̇) at x, in the state's layout,
    /// the command Ω_cmd [rad/s] clipped as [`step`](Self::step) clips it
    /// and `environment` held. With τ_m = 0 the rotors turn at the clipped
    /// command (x's rotor speeds are not used) and Ω̇ = 0.
    #[inline]
    pub fn derivative(
        &self,
        x: &RigidBodyState<T>,
        commanded_speeds: &Vector4<T>,
        environment: &Environment<T>,
    ) -> RigidBodyState<T> {
        let held = self.held(commanded_speeds, environment);
        match self.inverse_time_constant {
            Some(_) => self.rate(x, &held),
            None => self.rate(&RigidBodyState { rotor_speeds: held.commanded, ..*x }, &held),
        }
    }

    /// One classical RK4 step over `dt` \[s\] with the command and the
    /// environment held (zero-order hold):
    ///
    /// - Ω_cmd is clipped to [Ωmin, Ωmax] ([`clip_speeds`](Self::clip_speeds));
    /// - with τ_m > 0 the rotor speeds are part of the state in every stage
    ///   and are clipped again after the step; with τ_m = 0 they equal the
    ///   clipped command over the whole step;
    /// - the quaternion is renormalised after the step (left as it is if
    ///   its norm is 0 or not finite, which [`step_checked`](Self::step_checked) refuses).
    ///
    /// ```
    /// use nalgebra::{Vector3, Vector4};
    /// use safb_core::{Airframe, Environment, RigidBody};
    /// let plant = RigidBody::new(Airframe::<f64>::paper())?;
    /// let x = plant.hover_state(Vector3::zeros());
    /// let climb = Vector4::repeat(1.01 * plant.hover_speed());
    /// let next = plant.step(&x, &climb, &Environment::default(), 1e-3);
    /// assert!(next.velocity.z > 0.0);
    /// assert_eq!(next.rotor_speeds, climb); // no motor lag on the paper's vehicle
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    #[inline]
    pub fn step(
        &self,
        x: &RigidBodyState<T>,
        commanded_speeds: &Vector4<T>,
        environment: &Environment<T>,
        dt: T,
    ) -> RigidBodyState<T> {
        let held = self.held(commanded_speeds, environment);
        let x0 = match self.inverse_time_constant {
            Some(_) => *x,
            None => RigidBodyState { rotor_speeds: held.commanded, ..*x },
        };
        let half = dt * lit::<T>(0.5);
        let k1 = self.rate(&x0, &held);
        let k2 = self.rate(&(x0 + k1 * half), &held);
        let k3 = self.rate(&(x0 + k2 * half), &held);
        let k4 = self.rate(&(x0 + k3 * dt), &held);
        let mut next = x0 + (k1 + (k2 + k3) * lit::<T>(2.0) + k4) * (dt * lit::<T>(1.0 / 6.0));
        next.attitude = normalised(next.attitude);
        if self.inverse_time_constant.is_some() {
            next.rotor_speeds = self.clip_speeds(&next.rotor_speeds);
        }
        next
    }

    /// [`step`](Self::step), refusing what would make it meaningless:
    /// a non-finite state, command or environment
    /// ([`Error::NonFiniteMeasurement`] naming the field, `"commanded_speeds"`,
    /// `"wind"`, `"force"`, `"torque"`), an attitude that is not a unit
    /// quaternion (| |q| − 1 | > 1e-3, [`Error::InvalidParameter`] `"attitude"`),
    /// dt not finite and > 0, and a result that leaves the floats
    /// ([`Error::NonFiniteState`]).
    pub fn step_checked(
        &self,
        x: &RigidBodyState<T>,
        commanded_speeds: &Vector4<T>,
        environment: &Environment<T>,
        dt: T,
    ) -> Result<RigidBodyState<T>, Error> {
        x.check_finite()?;
        let c = commanded_speeds;
        if !all_finite([c.x, c.y, c.z, c.w]) {
            return Err(Error::NonFiniteMeasurement { name: "commanded_speeds" });
        }
        environment.check_finite()?;
        positive("dt", dt)?;
        let norm = x.attitude.norm();
        if (norm - T::one()).abs() > lit(1e-3) {
            return Err(Error::InvalidParameter {
                name: "attitude",
                value: to_f64(norm),
                requirement: "a unit quaternion (| |q| - 1 | <= 1e-3)",
            });
        }
        let next = self.step(x, commanded_speeds, environment, dt);
        if next.is_finite() {
            Ok(next)
        } else {
            Err(Error::NonFiniteState)
        }
    }

    /// The step's held values: the clipped command, the environment's
    /// accelerations, and the rotors' wrench when it cannot change.
    #[inline(always)]
    fn held(&self, commanded_speeds: &Vector4<T>, environment: &Environment<T>) -> Held<T> {
        let commanded = self.clip_speeds(commanded_speeds);
        Held {
            commanded,
            wind: environment.wind,
            acceleration: environment.force * self.inverse_mass - self.gravity,
            angular_acceleration: environment.torque.component_mul(&self.inverse_inertia),
            fixed_rotors: match self.inverse_time_constant {
                Some(_) => None,
                None => Some(self.rotor_wrench(&commanded)),
            },
        }
    }

    /// The allocation's wrench and Ωr at rotor speeds Ω.
    #[inline(always)]
    fn rotor_wrench(&self, speeds: &Vector4<T>) -> RotorWrench<T> {
        let w = self.allocation * speeds.component_mul(speeds);
        RotorWrench { thrust: w.x, torque: Vector3::new(w.y, w.z, w.w), residual_speed: self.spins.dot(speeds) }
    }

    /// f(x): the derivative at x with the step's held values (x's rotor
    /// speeds are the ones turning).
    #[inline(always)]
    fn rate(&self, x: &RigidBodyState<T>, held: &Held<T>) -> RigidBodyState<T> {
        let rotors = match held.fixed_rotors {
            Some(r) => r,
            None => self.rotor_wrench(&x.rotor_speeds),
        };
        let w = x.body_rates;
        let zero = T::zero();
        // R (Σ T_i e3 + Σ H_i + D)/m and τ; without drag the thrust alone, along R e3.
        let (acceleration, torque) = match &self.aerodynamics {
            None => (thrust_axis(&x.attitude) * (rotors.thrust * self.inverse_mass), rotors.torque),
            Some(aero) => {
                let rotation = rotation_of(&x.attitude);
                let airspeed = rotation.tr_mul(&(x.velocity - held.wind));
                let (f, t) = aero.wrench(&airspeed, &w, &x.rotor_speeds, &self.arms);
                let force = Vector3::new(f.x, f.y, f.z + rotors.thrust);
                (rotation * (force * self.inverse_mass), rotors.torque + t)
            }
        };
        let coupling = Vector3::new(w.y * w.z, w.z * w.x, w.x * w.y);
        let mut body_rates = torque.component_mul(&self.inverse_inertia) + self.inertia_ratios.component_mul(&coupling);
        if let Some((gyro_x, gyro_y)) = self.gyroscopic {
            body_rates += Vector3::new(gyro_x * w.y, -(gyro_y * w.x), zero) * rotors.residual_speed;
        }
        let body_rates = body_rates + held.angular_acceleration;
        let q = &x.attitude;
        let half = lit::<T>(0.5);
        // ½ q ⊗ (0, ω) = ½ (−q_v·ω, q_w ω + q_v × ω).
        let attitude = Quaternion::new(
            -(q.i * w.x + q.j * w.y + q.k * w.z) * half,
            (q.w * w.x + q.j * w.z - q.k * w.y) * half,
            (q.w * w.y + q.k * w.x - q.i * w.z) * half,
            (q.w * w.z + q.i * w.y - q.j * w.x) * half,
        );
        RigidBodyState {
            position: x.velocity,
            velocity: acceleration + held.acceleration,
            attitude,
            body_rates,
            rotor_speeds: match self.inverse_time_constant {
                Some(k) => (held.commanded - x.rotor_speeds) * k,
                None => Vector4::zeros(),
            },
        }
    }
}

/// R of a unit quaternion q = (w, x, y, z), body → inertial.
#[inline(always)]
fn rotation_of<T: Real>(q: &Quaternion<T>) -> Matrix3<T> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (one, two) = (T::one(), lit::<T>(2.0));
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
    Matrix3::new(
        one - two * (yy + zz),
        two * (xy - wz),
        two * (xz + wy),
        two * (xy + wz),
        one - two * (xx + zz),
        two * (yz - wx),
        two * (xz - wy),
        two * (yz + wx),
        one - two * (xx + yy),
    )
}

/// R e3, the body's z axis in the inertial frame, of a unit quaternion q = (w, x, y, z).
#[inline(always)]
fn thrust_axis<T: Real>(q: &Quaternion<T>) -> Vector3<T> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let two = lit::<T>(2.0);
    Vector3::new(two * (x * z + w * y), two * (y * z - w * x), T::one() - two * (x * x + y * y))
}

/// q/|q|; q itself when |q|² is 0 or not finite.
#[inline(always)]
fn normalised<T: Real>(q: Quaternion<T>) -> Quaternion<T> {
    let n2 = q.norm_squared();
    if n2.is_finite() && n2 > T::zero() {
        q * (T::one() / n2.fsqrt())
    } else {
        q
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector4};

    use super::{normalised, rotation_of, thrust_axis, Environment, RigidBody, RigidBodyState};
    use crate::{Airframe, Error, State};

    #[test]
    fn rotation_matches_nalgebra() {
        let q = Quaternion::new(0.3, -0.5, 0.7, 0.2).normalize();
        let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix().into_inner();
        assert!((rotation_of(&q) - r).norm() < 1e-15);
        assert!((thrust_axis(&q) - r.column(2)).norm() < 1e-15);
    }

    #[test]
    fn conversions_round_trip() {
        let s = State {
            attitude: Vector3::new(0.4, -0.7, 2.5),
            rates: Vector3::new(0.3, -1.2, 0.8),
            position: Vector3::new(1.0, 2.0, 3.0),
            velocity: Vector3::new(-1.0, 0.5, 0.25),
        };
        let x = RigidBodyState::from_state(&s, Vector4::<f64>::new(1.0, 2.0, 3.0, 4.0)).unwrap();
        assert!((x.attitude.norm() - 1.0).abs() < 1e-15);
        let back = x.to_state().unwrap();
        assert!((back.to_paper() - s.to_paper()).norm() < 1e-13);
        let again = RigidBodyState::from_state(&back, x.rotor_speeds).unwrap();
        assert!((again.body_rates - x.body_rates).norm() < 1e-13);
    }

    #[test]
    fn clip_refuses_nan_and_limits() {
        let plant = RigidBody::new(Airframe::<f64>::crazyflie()).unwrap();
        let c = plant.clip_speeds(&Vector4::new(f64::NAN, -5.0, 1e9, 100.0));
        assert_eq!(c, Vector4::new(0.0, 0.0, 2500.0, 100.0));
    }

    #[test]
    fn degenerate_quaternions_are_left_alone() {
        assert_eq!(normalised(Quaternion::new(0.0, 0.0, 0.0, 0.0)), Quaternion::new(0.0, 0.0, 0.0, 0.0));
        assert!((normalised(Quaternion::<f64>::new(2.0, 0.0, 0.0, 0.0)).w - 1.0).abs() < 1e-16);
    }

    #[test]
    fn step_checked_refuses_a_non_unit_quaternion() {
        let plant = RigidBody::new(Airframe::<f64>::paper()).unwrap();
        let x = RigidBodyState { attitude: Quaternion::new(2.0, 0.0, 0.0, 0.0), ..plant.hover_state(Vector3::zeros()) };
        let e = plant.step_checked(&x, &x.rotor_speeds, &Environment::default(), 1e-3).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { name: "attitude", .. }));
    }

    #[cfg(feature = "serde")]
    #[test]
    fn state_and_environment_round_trip_through_json() {
        let x = RigidBodyState::<f64> {
            position: Vector3::new(1.0, -2.0, 3.5),
            attitude: Quaternion::new(0.5, 0.5, -0.5, 0.5),
            rotor_speeds: Vector4::new(1.0, 2.0, 3.0, 4.0),
            ..RigidBodyState::default()
        };
        let json = serde_json::to_string(&x).unwrap();
        assert!(json.contains(r#""attitude":[0.5,-0.5,0.5,0.5]"#), "{json}");
        assert_eq!(serde_json::from_str::<RigidBodyState<f64>>(&json).unwrap(), x);
        let e = Environment::<f64> { wind: Vector3::new(1.0, 0.0, -1.0), ..Environment::default() };
        assert_eq!(serde_json::from_str::<Environment<f64>>(&serde_json::to_string(&e).unwrap()).unwrap(), e);
        let partial: RigidBodyState<f64> = serde_json::from_str(r#"{"position": [0.0, 0.0, 1.0]}"#).unwrap();
        assert_eq!(partial.attitude, Quaternion::identity());
        assert!(serde_json::from_str::<Environment<f64>>(r#"{"gust": [0.0, 0.0, 1.0]}"#).is_err());
    }

    #[test]
    fn refuses_bad_airframes_by_name() {
        let base = Airframe::<f64>::quadx_1kg();
        let mut bad_rotor = base;
        bad_rotor.rotors[2].position.y = f64::NAN;
        let cases = [
            (Airframe { inertia: Vector3::new(0.1, 0.0, 0.1), ..base }, "airframe.inertia.y"),
            (Airframe { thrust_coefficient: 0.0, ..base }, "airframe.thrust_coefficient"),
            (Airframe { motor_time_constant: f64::NAN, ..base }, "airframe.motor_time_constant"),
            (Airframe { max_rotor_speed: -1.0, ..base }, "airframe.max_rotor_speed"),
            (Airframe { rotor_drag: -1e-6, ..base }, "airframe.rotor_drag"),
            (Airframe { parasitic_drag: Vector3::new(0.0, 0.0, -0.1), ..base }, "airframe.parasitic_drag.z"),
            (bad_rotor, "airframe.rotors[2]"),
        ];
        for (airframe, expected) in cases {
            let refused = RigidBody::new(airframe).err();
            assert!(matches!(refused, Some(Error::InvalidParameter { name, .. }) if name == expected), "{refused:?}");
        }
    }
}
