//! The sections of a scenario beyond the paper's: which law, which
//! reference, and the true vehicle where it differs from the nominal one.

use crate::control::{PidGains, TrackingGains};
use crate::error::{invertible, Error};
use crate::params::Params;
use crate::real::{lit, to_f64};
use crate::reference::Shaping;
use crate::Real;

/// Which controller a scenario flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Law {
    /// The paper's law (MODEL.md §4): attitude and altitude to constant set-points.
    #[default]
    Paper,
    /// The tracking law (MODEL.md §6).
    Tracking,
    /// The PX4-style cascaded PID (MODEL.md §7), the non-adaptive baseline.
    Pid,
}

impl Law {
    /// `"paper"`, `"tracking"` or `"pid"`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Law::Paper => "paper",
            Law::Tracking => "tracking",
            Law::Pid => "pid",
        }
    }
}

/// The `[controller]` section: the law and the tracking law's gains (the
/// paper's law takes the scenario's `gains`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct ControllerSpec<T> {
    /// The law (default: the paper's).
    pub law: Law,
    /// The tracking law's gains (default: MODEL.md §6.4).
    pub tracking: TrackingGains<T>,
    /// The PID's gains and limits (default: MODEL.md §7).
    pub pid: PidGains<T>,
    /// Where the tracking law's and the PID's gains come from (default:
    /// [`GainRule::Auto`]).
    pub gain_rule: GainRule,
}

impl<T: Real> Default for ControllerSpec<T> {
    fn default() -> Self {
        Self {
            law: Law::Paper,
            tracking: TrackingGains::default(),
            pid: PidGains::default(),
            gain_rule: GainRule::Auto,
        }
    }
}

/// Where a scenario's tracking and PID gains come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum GainRule {
    /// The `tracking` and `pid` fields on the paper's plant; on a rigid
    /// body, MODEL.md §9.4's rule of the nominal airframe for each of them
    /// left at its default (gains given are used as given).
    #[default]
    Auto,
    /// The `tracking` and `pid` fields, always.
    Given,
    /// §9.4's rule of the nominal airframe, always (on the paper plant too).
    Airframe,
}

impl<T: Real> ControllerSpec<T> {
    /// The tracking law's and the PID's gains for a scenario on `model`
    /// whose nominal vehicle is `airframe`.
    pub fn resolved(
        &self,
        model: crate::PlantModel,
        airframe: &crate::Airframe<T>,
    ) -> Result<(TrackingGains<T>, PidGains<T>), Error> {
        let derive = match self.gain_rule {
            GainRule::Given => (false, false),
            GainRule::Airframe => (true, true),
            GainRule::Auto => match model {
                crate::PlantModel::Paper => (false, false),
                crate::PlantModel::RigidBody => {
                    (self.tracking == TrackingGains::default(), self.pid == PidGains::default())
                }
            },
        };
        let tracking = if derive.0 { TrackingGains::for_airframe(airframe)? } else { self.tracking };
        let pid = if derive.1 { PidGains::for_airframe(airframe)? } else { self.pid };
        Ok((tracking, pid))
    }
}

/// The `[plant]` section: the true vehicle where it differs from the
/// nominal `params` the controller believes. Every field is optional.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct PlantSpec<T> {
    /// m \[kg\].
    pub mass: Option<T>,
    /// L \[m\].
    pub arm_length: Option<T>,
    /// Ix \[kg·m²\].
    pub inertia_x: Option<T>,
    /// Iy \[kg·m²\].
    pub inertia_y: Option<T>,
    /// Iz \[kg·m²\].
    pub inertia_z: Option<T>,
    /// Jr \[kg·m²\].
    pub rotor_inertia: Option<T>,
    /// b \[N·s²\].
    pub thrust_factor: Option<T>,
    /// d \[N·m·s²\].
    pub drag_factor: Option<T>,
    /// The rotor limit as the maximum total thrust over the *nominal*
    /// weight (> 1; at or below 1 the vehicle cannot hover). None: the
    /// nominal `params.max_rotor_speed`.
    pub thrust_to_weight: Option<T>,
    /// τ of first-order motor lag \[s\] (0: none; on a rigid body, 0
    /// keeps the airframe's own τ_m).
    pub motor_time_constant: T,
    /// Which plant (default: the paper's, MODEL.md §2).
    pub model: crate::PlantModel,
    /// How the true vehicle changes in flight (rigid body only; default: not at all).
    pub schedule: crate::ParameterSchedule<T>,
}

impl<T: Real> Default for PlantSpec<T> {
    fn default() -> Self {
        Self {
            mass: None,
            arm_length: None,
            inertia_x: None,
            inertia_y: None,
            inertia_z: None,
            rotor_inertia: None,
            thrust_factor: None,
            drag_factor: None,
            thrust_to_weight: None,
            motor_time_constant: T::zero(),
            model: crate::PlantModel::Paper,
            schedule: crate::ParameterSchedule::none(),
        }
    }
}

/// A field given (finite, > 0, with a finite reciprocal), or the nominal value.
fn pick<T: Real>(name: &'static str, value: Option<T>, default: T) -> Result<T, Error> {
    match value {
        Some(v) => invertible(name, v),
        None => Ok(default),
    }
}

impl<T: Real> PlantSpec<T> {
    /// `thrust_to_weight`, where given, finite and > 1.
    fn thrust_to_weight_checked(&self) -> Result<Option<T>, Error> {
        match self.thrust_to_weight {
            Some(ratio) if !(ratio.is_finite() && ratio > T::one()) => Err(Error::InvalidParameter {
                name: "plant.thrust_to_weight",
                value: to_f64(ratio),
                requirement: "finite and > 1 (at or below 1 the vehicle cannot hover)",
            }),
            other => Ok(other),
        }
    }

    /// The true airframe of a rigid-body scenario: `nominal` with this
    /// section's fields laid over it (m, Ix, Iy, Iz, Jr, k_f as
    /// `thrust_factor`, k_m as `drag_factor`; `arm_length` scales every
    /// rotor's position; `thrust_to_weight` sets Ωmax against the nominal
    /// weight; a `motor_time_constant` > 0 replaces the airframe's τ_m),
    /// validated.
    pub fn airframe(&self, nominal: &crate::Airframe<T>) -> Result<crate::Airframe<T>, Error> {
        let n = nominal;
        let mut a = crate::Airframe {
            mass: pick("plant.mass", self.mass, n.mass)?,
            inertia: nalgebra::Vector3::new(
                pick("plant.inertia_x", self.inertia_x, n.inertia.x)?,
                pick("plant.inertia_y", self.inertia_y, n.inertia.y)?,
                pick("plant.inertia_z", self.inertia_z, n.inertia.z)?,
            ),
            rotor_inertia: match self.rotor_inertia {
                Some(v) => crate::error::non_negative("plant.rotor_inertia", v)?,
                None => n.rotor_inertia,
            },
            thrust_coefficient: pick("plant.thrust_factor", self.thrust_factor, n.thrust_coefficient)?,
            moment_coefficient: pick("plant.drag_factor", self.drag_factor, n.moment_coefficient)?,
            ..*n
        };
        if let Some(arm) = self.arm_length {
            let scale = invertible("plant.arm_length", arm)? / invertible("airframe arm", n.roll_lever())?;
            for rotor in &mut a.rotors {
                rotor.position *= scale;
            }
        }
        if let Some(ratio) = self.thrust_to_weight_checked()? {
            a.max_rotor_speed = (ratio * n.mass * n.gravity / (lit::<T>(4.0) * a.thrust_coefficient)).sqrt();
        }
        crate::error::non_negative("plant.motor_time_constant", self.motor_time_constant)?;
        if self.motor_time_constant > T::zero() {
            a.motor_time_constant = self.motor_time_constant;
        }
        self.schedule.validate()?;
        a.validate()?;
        Ok(a)
    }

    /// The true vehicle's parameters: `nominal` with this section's fields
    /// laid over it, validated; the error names the field (`"plant.mass"`).
    pub fn params(&self, nominal: &Params<T>) -> Result<Params<T>, Error> {
        // The nominal vehicle first, so that a bad nominal field is named as
        // itself, not by what it made of the plant's (Ωmax from a zero mass).
        nominal.validate()?;
        let n = nominal;
        let mut p = Params {
            mass: pick("plant.mass", self.mass, n.mass)?,
            arm_length: pick("plant.arm_length", self.arm_length, n.arm_length)?,
            inertia_x: pick("plant.inertia_x", self.inertia_x, n.inertia_x)?,
            inertia_y: pick("plant.inertia_y", self.inertia_y, n.inertia_y)?,
            inertia_z: pick("plant.inertia_z", self.inertia_z, n.inertia_z)?,
            rotor_inertia: pick("plant.rotor_inertia", self.rotor_inertia, n.rotor_inertia)?,
            thrust_factor: pick("plant.thrust_factor", self.thrust_factor, n.thrust_factor)?,
            drag_factor: pick("plant.drag_factor", self.drag_factor, n.drag_factor)?,
            ..*n
        };
        if let Some(ratio) = self.thrust_to_weight_checked()? {
            // 4 b Ωmax² = T/W · m_nominal g.
            let max_squared = ratio * n.mass * n.gravity / (lit::<T>(4.0) * p.thrust_factor);
            p.max_rotor_speed = Some(max_squared.sqrt());
        }
        crate::error::non_negative("plant.motor_time_constant", self.motor_time_constant)?;
        p.validate()?;
        Ok(p)
    }
}

/// The `[reference]` section: what the tracking law follows
/// (`kind = "setpoint" | "waypoints" | "circle" | "figure8" | "lissajous" | "samples"`).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        tag = "kind",
        rename_all = "lowercase",
        deny_unknown_fields,
        bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"
    )
)]
pub enum ReferenceSpec<T: Real> {
    /// A constant set-point, shaped; `position` None: the initial position.
    Setpoint {
        /// \[m\].
        position: Option<[T; 3]>,
        /// ψ_d \[rad\].
        yaw: T,
        /// The pre-filter.
        shaping: Shaping<T>,
    },
    /// Timed set-points, shaped.
    #[cfg(feature = "std")]
    Waypoints {
        /// The waypoints, times strictly increasing.
        points: std::vec::Vec<crate::reference::Waypoint<T>>,
        /// The pre-filter.
        shaping: Shaping<T>,
    },
    /// x = cx + r cos ωt, y = cy + r sin ωt, z = cz.
    Circle {
        /// The centre \[m\] (its z is the altitude).
        centre: [T; 3],
        /// r \[m\].
        radius: T,
        /// ω \[rad/s\] (sign: direction).
        omega: T,
        /// ψ_d \[rad\].
        yaw: T,
    },
    /// x = A sin ωt, y = (A/2) sin 2ωt, z = altitude.
    Figure8 {
        /// A \[m\].
        amplitude: T,
        /// ω \[rad/s\].
        omega: T,
        /// \[m\].
        altitude: T,
    },
    /// x = cx + ax sin(ωx t + δx), y = cy + ay sin(ωy t + δy), z = cz.
    Lissajous {
        /// \[m\].
        centre: [T; 3],
        /// (ax, ay) \[m\].
        amplitude: [T; 2],
        /// (ωx, ωy) \[rad/s\].
        omega: [T; 2],
        /// (δx, δy) \[rad\].
        phase: [T; 2],
        /// ψ_d \[rad\].
        yaw: T,
    },
    /// A user-sampled trajectory, linearly interpolated.
    #[cfg(feature = "std")]
    Samples {
        /// The samples, times strictly increasing.
        samples: std::vec::Vec<crate::reference::Sample<T>>,
    },
}

impl<T: Real> Default for ReferenceSpec<T> {
    /// Hold the initial position (shaped set-point there, yaw 0).
    fn default() -> Self {
        ReferenceSpec::Setpoint { position: None, yaw: T::zero(), shaping: Shaping::default() }
    }
}

impl<T: Real> ReferenceSpec<T> {
    /// The kinds, as spelled in files.
    pub const KINDS: [&'static str; 6] = ["setpoint", "waypoints", "circle", "figure8", "lissajous", "samples"];

    /// The default section of a kind (for filling a partial file section).
    #[must_use]
    pub fn default_of(kind: &str) -> Option<Self> {
        let zero = T::zero();
        Some(match kind {
            "setpoint" => Self::default(),
            #[cfg(feature = "std")]
            "waypoints" => ReferenceSpec::Waypoints { points: std::vec::Vec::new(), shaping: Shaping::default() },
            "circle" => {
                ReferenceSpec::Circle { centre: [zero, zero, T::one()], radius: T::one(), omega: lit(0.5), yaw: zero }
            }
            "figure8" => ReferenceSpec::Figure8 {
                amplitude: T::one(),
                omega: lit(core::f64::consts::FRAC_1_SQRT_2),
                altitude: T::one(),
            },
            "lissajous" => ReferenceSpec::Lissajous {
                centre: [zero, zero, T::one()],
                amplitude: [T::one(), lit(0.5)],
                omega: [lit(0.5), T::one()],
                phase: [zero, zero],
                yaw: zero,
            },
            #[cfg(feature = "std")]
            "samples" => ReferenceSpec::Samples { samples: std::vec::Vec::new() },
            _ => return None,
        })
    }

    /// The reference, validated, for a vehicle starting at `initial` \[m\].
    #[cfg(feature = "std")]
    pub fn build(&self, initial: &nalgebra::Vector3<T>) -> Result<crate::reference::AnyReference<T>, Error> {
        use crate::error::finite;
        use crate::reference::{Circle, Lissajous, Samples, ShapedSetpoint, Waypoints};
        use nalgebra::{Vector2, Vector3};
        Ok(match self {
            ReferenceSpec::Setpoint { position, yaw, shaping } => {
                let p = position.map_or(*initial, Vector3::from);
                ShapedSetpoint::new(p, *yaw, *shaping)?.into()
            }
            ReferenceSpec::Waypoints { points, shaping } => Waypoints::new(points.clone(), *shaping)?.into(),
            ReferenceSpec::Circle { centre, radius, omega, yaw } => {
                Circle::new(Vector3::from(*centre), *radius, *omega, *yaw)?.into()
            }
            ReferenceSpec::Figure8 { amplitude, omega, altitude } => {
                finite("reference.altitude", *altitude)?;
                Lissajous::figure8(*amplitude, *omega, *altitude)?.into()
            }
            ReferenceSpec::Lissajous { centre, amplitude, omega, phase, yaw } => Lissajous::new(
                Vector3::from(*centre),
                Vector2::from(*amplitude),
                Vector2::from(*omega),
                Vector2::from(*phase),
                *yaw,
            )?
            .into(),
            ReferenceSpec::Samples { samples } => Samples::new(samples.clone())?.into(),
        })
    }

    /// The kind, as spelled in files.
    pub fn kind(&self) -> &'static str {
        match self {
            ReferenceSpec::Setpoint { .. } => "setpoint",
            #[cfg(feature = "std")]
            ReferenceSpec::Waypoints { .. } => "waypoints",
            ReferenceSpec::Circle { .. } => "circle",
            ReferenceSpec::Figure8 { .. } => "figure8",
            ReferenceSpec::Lissajous { .. } => "lissajous",
            #[cfg(feature = "std")]
            ReferenceSpec::Samples { .. } => "samples",
        }
    }
}
