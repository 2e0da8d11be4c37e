//! The `[airframe]` section and the choice of plant (MODEL.md §9).

use nalgebra::Vector3;

use crate::airframe::{Airframe, Rotor};
use crate::error::Error;
use crate::params::Params;
use crate::Real;

/// Which plant flies a scenario (`[plant] model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PlantModel {
    /// The paper's small-rate model on its plus frame (MODEL.md §2), the
    /// vehicle of `params`: figures 2–10 and the §8 studies as first written.
    #[default]
    Paper,
    /// The rigid body of MODEL.md §9.1 on the scenario's `[airframe]`.
    RigidBody,
}

impl PlantModel {
    /// `"paper"` or `"rigid_body"`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            PlantModel::Paper => "paper",
            PlantModel::RigidBody => "rigid_body",
        }
    }
}

/// A named airframe of MODEL.md §9.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum AirframePreset {
    /// The paper's vehicle on its plus frame, from the scenario's `params`
    /// ([`Airframe::plus`]).
    #[default]
    Paper,
    /// [`Airframe::crazyflie`].
    Crazyflie,
    /// [`Airframe::quadx_1kg`].
    #[cfg_attr(feature = "serde", serde(rename = "quadx_1kg"))]
    Quadx1kg,
}

impl AirframePreset {
    /// Every preset, in the order of MODEL.md §9.2.
    pub const ALL: [AirframePreset; 3] = [AirframePreset::Paper, AirframePreset::Crazyflie, AirframePreset::Quadx1kg];

    /// `"paper"`, `"crazyflie"` or `"quadx_1kg"`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            AirframePreset::Paper => "paper",
            AirframePreset::Crazyflie => "crazyflie",
            AirframePreset::Quadx1kg => "quadx_1kg",
        }
    }

    /// The preset of that name.
    #[must_use]
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset's airframe ([`Airframe::paper`], [`Airframe::crazyflie`],
    /// [`Airframe::quadx_1kg`]).
    #[must_use]
    pub fn airframe<T: Real>(self) -> Airframe<T> {
        match self {
            AirframePreset::Paper => Airframe::paper(),
            AirframePreset::Crazyflie => Airframe::crazyflie(),
            AirframePreset::Quadx1kg => Airframe::quadx_1kg(),
        }
    }
}

/// The `[airframe]` section: a preset, then any field of [`Airframe`]
/// laid over it (`rotor` as four `[[airframe.rotor]]` tables). This is the
/// nominal vehicle of a `rigid_body` scenario, what the controller
/// believes; `[plant]` says where the true one differs.
///
/// ```
/// use safb_core::{AirframePreset, AirframeSpec, Params};
/// let spec = AirframeSpec::<f64> { preset: AirframePreset::Crazyflie, mass: Some(0.035), ..Default::default() };
/// let a = spec.airframe(&Params::paper())?;
/// assert_eq!((a.mass, a.max_rotor_speed), (0.035, 2500.0));
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct AirframeSpec<T> {
    /// The preset the fields below override (default: the paper's vehicle).
    pub preset: AirframePreset,
    /// g \[m/s²\].
    pub gravity: Option<T>,
    /// m \[kg\].
    pub mass: Option<T>,
    /// Ix, Iy, Iz \[kg·m²\].
    pub inertia: Option<[T; 3]>,
    /// Jr \[kg·m²\].
    pub rotor_inertia: Option<T>,
    /// The four rotors (position \[m\], spin ±1).
    pub rotor: Option<[RotorSpec<T>; 4]>,
    /// k_f \[N·s²\].
    pub thrust_coefficient: Option<T>,
    /// k_m \[N·m·s²\].
    pub moment_coefficient: Option<T>,
    /// Ωmin \[rad/s\].
    pub min_rotor_speed: Option<T>,
    /// Ωmax \[rad/s\].
    pub max_rotor_speed: Option<T>,
    /// τ_m \[s\].
    pub motor_time_constant: Option<T>,
    /// k_d.
    pub rotor_drag: Option<T>,
    /// k_z.
    pub induced_drag: Option<T>,
    /// k_h.
    pub translational_lift: Option<T>,
    /// k_flap.
    pub flapping: Option<T>,
    /// c_Dx, c_Dy, c_Dz.
    pub parasitic_drag: Option<[T; 3]>,
}

impl<T> Default for AirframeSpec<T> {
    fn default() -> Self {
        Self {
            preset: AirframePreset::Paper,
            gravity: None,
            mass: None,
            inertia: None,
            rotor_inertia: None,
            rotor: None,
            thrust_coefficient: None,
            moment_coefficient: None,
            min_rotor_speed: None,
            max_rotor_speed: None,
            motor_time_constant: None,
            rotor_drag: None,
            induced_drag: None,
            translational_lift: None,
            flapping: None,
            parasitic_drag: None,
        }
    }
}

/// One `[[airframe.rotor]]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct RotorSpec<T> {
    /// r_i \[m\], body frame (x forward, y left, z up).
    pub position: [T; 3],
    /// s_i = ±1, the sign of the rotor's reaction torque on the body.
    pub spin: T,
}

impl<T: Real> AirframeSpec<T> {
    /// Of a whole airframe: its every field given, over the paper preset.
    #[must_use]
    pub fn of(a: &Airframe<T>) -> Self {
        let i = a.inertia;
        let d = a.parasitic_drag;
        Self {
            preset: AirframePreset::Paper,
            gravity: Some(a.gravity),
            mass: Some(a.mass),
            inertia: Some([i.x, i.y, i.z]),
            rotor_inertia: Some(a.rotor_inertia),
            rotor: Some(a.rotors.map(|r| RotorSpec { position: r.position.into(), spin: r.spin })),
            thrust_coefficient: Some(a.thrust_coefficient),
            moment_coefficient: Some(a.moment_coefficient),
            min_rotor_speed: Some(a.min_rotor_speed),
            max_rotor_speed: Some(a.max_rotor_speed),
            motor_time_constant: Some(a.motor_time_constant),
            rotor_drag: Some(a.rotor_drag),
            induced_drag: Some(a.induced_drag),
            translational_lift: Some(a.translational_lift),
            flapping: Some(a.flapping),
            parasitic_drag: Some([d.x, d.y, d.z]),
        }
    }

    /// The airframe: the preset (`paper` from `params`, [`Airframe::plus`])
    /// with the given fields laid over it, validated.
    pub fn airframe(&self, params: &Params<T>) -> Result<Airframe<T>, Error> {
        let base = match self.preset {
            AirframePreset::Paper => Airframe::plus(params),
            other => other.airframe(),
        };
        let or = |given: Option<T>, preset: T| given.unwrap_or(preset);
        let a = Airframe {
            gravity: or(self.gravity, base.gravity),
            mass: or(self.mass, base.mass),
            inertia: self.inertia.map_or(base.inertia, Vector3::from),
            rotor_inertia: or(self.rotor_inertia, base.rotor_inertia),
            rotors: self
                .rotor
                .map_or(base.rotors, |r| r.map(|r| Rotor { position: Vector3::from(r.position), spin: r.spin })),
            thrust_coefficient: or(self.thrust_coefficient, base.thrust_coefficient),
            moment_coefficient: or(self.moment_coefficient, base.moment_coefficient),
            min_rotor_speed: or(self.min_rotor_speed, base.min_rotor_speed),
            max_rotor_speed: or(self.max_rotor_speed, base.max_rotor_speed),
            motor_time_constant: or(self.motor_time_constant, base.motor_time_constant),
            rotor_drag: or(self.rotor_drag, base.rotor_drag),
            induced_drag: or(self.induced_drag, base.induced_drag),
            translational_lift: or(self.translational_lift, base.translational_lift),
            flapping: or(self.flapping, base.flapping),
            parasitic_drag: self.parasitic_drag.map_or(base.parasitic_drag, Vector3::from),
        };
        a.validate()?;
        Ok(a)
    }
}
