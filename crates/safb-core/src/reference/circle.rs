//! A horizontal circle at constant altitude.

use nalgebra::Vector3;

use super::{finite_vector, Reference, ReferencePoint};
use crate::error::{finite, positive, Error};
use crate::Real;

/// A horizontal circle at constant altitude, analytic, not shaped:
///
/// ```text
/// x = cx + r cos ωt        ẋ = −rω sin ωt        ẍ = −rω² cos ωt
/// y = cy + r sin ωt        ẏ =  rω cos ωt        ÿ = −rω² sin ωt
/// z = cz                   ż = 0                 z̈ = 0
/// ψ = yaw                  ψ̇ = 0                 ψ̈ = 0
/// ```
///
/// [`next`](Reference::next) is [`target`](Reference::target) (its own
/// derivatives pass through unfiltered); [`start`](Reference::start) does
/// nothing (the circle is defined in absolute time: at t = 0 it is at
/// (cx + r, cy, cz), moving at speed |rω|).
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Circle, Reference};
/// let c = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.5, 0.5, 0.0)?;
/// let p = c.target(0.0);
/// assert_eq!(p.position, Vector3::new(1.5, 0.0, 2.0));
/// assert_eq!(p.velocity, Vector3::new(0.0, 0.75, 0.0)); // rω, counter-clockwise
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Circle<T: Real> {
    /// Centre (cx, cy, cz) \[m\]; cz is the altitude.
    pub centre: Vector3<T>,
    /// Radius r \[m\] (> 0).
    pub radius: T,
    /// Angular rate ω \[rad/s\] (nonzero; > 0 counter-clockwise seen from above).
    pub omega: T,
    /// Constant yaw ψ \[rad\].
    pub yaw: T,
}

impl<T: Real> Circle<T> {
    /// A validated circle (see [`validate`](Self::validate)).
    pub fn new(centre: Vector3<T>, radius: T, omega: T, yaw: T) -> Result<Self, Error> {
        let c = Self { centre, radius, omega, yaw };
        c.validate()?;
        Ok(c)
    }

    /// Centre and yaw finite, radius finite and > 0, ω finite and nonzero;
    /// the error names the field (`"reference.circle.radius"`, …).
    pub fn validate(&self) -> Result<(), Error> {
        finite_vector("reference.circle.centre", &self.centre)?;
        positive("reference.circle.radius", self.radius)?;
        finite("reference.circle.omega", self.omega)?;
        if self.omega == T::zero() {
            return Err(Error::InvalidParameter {
                name: "reference.circle.omega",
                value: 0.0,
                requirement: "finite and nonzero",
            });
        }
        finite("reference.circle.yaw", self.yaw)?;
        Ok(())
    }
}

impl<T: Real> Reference<T> for Circle<T> {
    fn start(&mut self, _position: Vector3<T>, _yaw: T) {}

    fn next(&mut self, t: T, _dt: T) -> ReferencePoint<T> {
        self.target(t)
    }

    fn next_with_target(&mut self, t: T, dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        let point = self.next(t, dt);
        (point, point.position)
    }

    fn target(&self, t: T) -> ReferencePoint<T> {
        let (r, w) = (self.radius, self.omega);
        let ([s], [c]) = T::sin_and_cos_lanes([w * t]);
        let z = T::zero();
        ReferencePoint {
            position: Vector3::new(self.centre.x + r * c, self.centre.y + r * s, self.centre.z),
            velocity: Vector3::new(-r * w * s, r * w * c, z),
            acceleration: Vector3::new(-r * w * w * c, -r * w * w * s, z),
            yaw: self.yaw,
            yaw_rate: z,
            yaw_accel: z,
        }
    }
}
