//! Physical parameters of the quadrotor (MODEL.md §3, the paper's Table 1).

use crate::error::{invertible, non_negative, positive, Error};
use crate::real::lit;
use crate::Real;

/// The rotor limit where a vehicle gives none: thrust-to-weight 2, MODEL.md's
/// documented default (§3, §8; Ωmax ≈ 319 rad/s on the paper's vehicle).
pub const DEFAULT_THRUST_TO_WEIGHT: f64 = 2.0;

/// The physical parameters of a plus-configuration quadrotor, as data.
///
/// This is the description; [`Quadrotor::new`](crate::Quadrotor::new)
/// validates it once and derives the model constants. With the `serde`
/// feature, missing fields take the paper's values ([`Params::paper`]).
///
/// # Example
/// ```
/// use safb_core::{Params, Quadrotor};
/// let heavier = Params::<f64> { mass: 0.8, ..Params::paper() };
/// let quad = Quadrotor::new(heavier)?;
/// assert_eq!(quad.params().mass, 0.8);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Params<T> {
    /// g, gravitational acceleration [m/s²].
    pub gravity: T,
    /// m, mass \[kg\].
    pub mass: T,
    /// L, distance from a rotor to the centre of mass \[m\].
    pub arm_length: T,
    /// Ix, roll moment of inertia [kg·m²].
    pub inertia_x: T,
    /// Iy, pitch moment of inertia [kg·m²].
    pub inertia_y: T,
    /// Iz, yaw moment of inertia [kg·m²].
    pub inertia_z: T,
    /// Jr, rotor moment of inertia [kg·m²].
    pub rotor_inertia: T,
    /// b, thrust factor [N·s²]: a rotor at speed Ω gives thrust b·Ω².
    pub thrust_factor: T,
    /// d, drag factor [N·m·s²]: a rotor at speed Ω gives drag moment d·Ω².
    pub drag_factor: T,
    /// Ωmax, the largest rotor speed [rad/s]; `None` for no upper limit
    /// (the paper gives none). Squared speeds are clipped to [0, Ωmax²].
    pub max_rotor_speed: Option<T>,
}

impl<T: Real> Params<T> {
    /// The paper's Table 1 as printed (Iz = 1.3e-3 kg·m²), no rotor limit.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            gravity: lit(9.81),
            mass: lit(0.65),
            arm_length: lit(0.23),
            inertia_x: lit(7.5e-3),
            inertia_y: lit(7.5e-3),
            inertia_z: lit(1.3e-3),
            rotor_inertia: lit(6.5e-5),
            thrust_factor: lit(3.13e-5),
            drag_factor: lit(7.5e-7),
            max_rotor_speed: None,
        }
    }

    /// The OS4 values of the paper's ref. \[13\] (Bouabdallah & Siegwart),
    /// where Iz = 1.3e-2 kg·m²; otherwise as [`Params::paper`].
    #[must_use]
    pub fn os4() -> Self {
        Self { inertia_z: lit(1.3e-2), ..Self::paper() }
    }

    /// The rotor speed at hover, √(m g / 4b) [rad/s] (≈ 225.7 for the paper's values).
    pub fn hover_rotor_speed(&self) -> T {
        (self.mass * self.gravity / (lit::<T>(4.0) * self.thrust_factor)).sqrt()
    }

    /// The same parameters with Ωmax set for a thrust-to-weight ratio:
    /// 4 b Ωmax² = ratio · m g. MODEL.md's documented default where a limit
    /// is needed is [`DEFAULT_THRUST_TO_WEIGHT`].
    ///
    /// ```
    /// let p = safb_core::Params::<f64>::paper().with_thrust_to_weight(2.0);
    /// assert!((p.max_rotor_speed.unwrap() - 319.2).abs() < 0.1);
    /// ```
    #[must_use]
    pub fn with_thrust_to_weight(self, ratio: T) -> Self {
        Self { max_rotor_speed: Some(self.hover_rotor_speed() * ratio.sqrt()), ..self }
    }

    /// Checks every field: each physical quantity finite and > 0 (Jr ≥ 0: a
    /// rotor inertia may be neglected; the mass, the inertias, b and d,
    /// which the model divides by, with a finite reciprocal), and Ωmax, where given, finite and > 0. The error
    /// names the first bad field.
    ///
    /// Fields each valid can still give model constants (a1…a5, b1…b3,
    /// MODEL.md §2) or true estimates φ1…φ10 that leave the normal floats:
    /// an arm of 1e308 m makes b1 = ∞, a mass of 1e308 kg makes φ10 = 1/m
    /// subnormal (its ratios then overflow). Those are refused too, naming
    /// the constant (`"b1"`) or the estimate (`"phi10"`), so that no method
    /// of the model built from them returns a non-finite value.
    ///
    /// ```
    /// use safb_core::{Error, Params};
    /// let long_arm = Params::<f64> { arm_length: 1e308, ..Params::paper() };
    /// assert!(matches!(long_arm.validate(), Err(Error::InvalidParameter { name: "b1", .. })));
    /// ```
    pub fn validate(&self) -> Result<(), Error> {
        positive("gravity", self.gravity)?;
        invertible("mass", self.mass)?;
        positive("arm_length", self.arm_length)?;
        invertible("inertia_x", self.inertia_x)?;
        invertible("inertia_y", self.inertia_y)?;
        invertible("inertia_z", self.inertia_z)?;
        non_negative("rotor_inertia", self.rotor_inertia)?;
        invertible("thrust_factor", self.thrust_factor)?;
        invertible("drag_factor", self.drag_factor)?;
        if let Some(w) = self.max_rotor_speed {
            positive("max_rotor_speed", w)?;
            // 4 b Ωmax² > m g, or the vehicle cannot hover.
            if w.partial_cmp(&self.hover_rotor_speed()) != Some(core::cmp::Ordering::Greater) {
                return Err(Error::InvalidParameter {
                    name: "max_rotor_speed",
                    value: crate::real::to_f64(w),
                    requirement: "above the hover speed sqrt(m g / 4b): at or below it (thrust-to-weight <= 1) the vehicle cannot hover",
                });
            }
        }
        let coeffs = Coefficients::from_params(self);
        let requirement = "a normal float (derived from the parameters, MODEL.md §2)";
        let constants = coeffs.to_array().into_iter().zip(Coefficients::<T>::NAMES);
        let estimates = coeffs.lumped(self).into_iter().zip(Coefficients::<T>::LUMPED_NAMES);
        for (value, name) in constants.chain(estimates) {
            if !value.is_zero_or_normal() {
                return Err(Error::InvalidParameter { name, value: crate::real::to_f64(value), requirement });
            }
        }
        Ok(())
    }
}

impl<T: Real> Default for Params<T> {
    /// [`Params::paper`].
    fn default() -> Self {
        Self::paper()
    }
}

/// The constants of the simplified dynamics (MODEL.md §2), derived from
/// [`Params`] once.
///
/// ```text
/// a1 = (Iy − Iz)/Ix   a2 = Jr/Ix   a3 = (Iz − Ix)/Iy   a4 = Jr/Iy
/// a5 = (Ix − Iy)/Iz   b1 = L/Ix    b2 = L/Iy          b3 = 1/Iz
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct Coefficients<T> {
    /// a1 = (Iy − Iz)/Ix.
    pub a1: T,
    /// a2 = Jr/Ix.
    pub a2: T,
    /// a3 = (Iz − Ix)/Iy.
    pub a3: T,
    /// a4 = Jr/Iy.
    pub a4: T,
    /// a5 = (Ix − Iy)/Iz.
    pub a5: T,
    /// b1 = L/Ix [1/(kg·m)].
    pub b1: T,
    /// b2 = L/Iy [1/(kg·m)].
    pub b2: T,
    /// b3 = 1/Iz [1/(kg·m²)].
    pub b3: T,
}

impl<T: Real> Coefficients<T> {
    /// The names a1…a5, b1…b3 go by.
    pub const NAMES: [&'static str; 8] = ["a1", "a2", "a3", "a4", "a5", "b1", "b2", "b3"];

    /// a1…a5, b1…b3 in that order (the order of [`NAMES`](Self::NAMES)).
    pub fn to_array(&self) -> [T; 8] {
        [self.a1, self.a2, self.a3, self.a4, self.a5, self.b1, self.b2, self.b3]
    }

    /// The names the lumped parameters φ1…φ10 go by: `phi1`…`phi10`.
    pub const LUMPED_NAMES: [&'static str; 10] =
        ["phi1", "phi2", "phi3", "phi4", "phi5", "phi6", "phi7", "phi8", "phi9", "phi10"];

    /// The lumped parameters φ1…φ10 the adaptive laws estimate (MODEL.md §4):
    /// φ1 = b1, φ2 = a2, φ3 = a1, φ4 = b2, φ5 = −a4, φ6 = a3, φ7 = b3,
    /// φ8 = a5, φ9 = g, φ10 = 1/m.
    pub fn lumped(&self, p: &Params<T>) -> [T; 10] {
        [self.b1, self.a2, self.a1, self.b2, -self.a4, self.a3, self.b3, self.a5, p.gravity, T::one() / p.mass]
    }

    /// Derives a1…a5, b1…b3 from the parameters (no validation: see
    /// [`Params::validate`]).
    pub fn from_params(p: &Params<T>) -> Self {
        Self {
            a1: (p.inertia_y - p.inertia_z) / p.inertia_x,
            a2: p.rotor_inertia / p.inertia_x,
            a3: (p.inertia_z - p.inertia_x) / p.inertia_y,
            a4: p.rotor_inertia / p.inertia_y,
            a5: (p.inertia_x - p.inertia_y) / p.inertia_z,
            b1: p.arm_length / p.inertia_x,
            b2: p.arm_length / p.inertia_y,
            b3: T::one() / p.inertia_z,
        }
    }
}
