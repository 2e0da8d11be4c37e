//! A Lissajous curve at constant altitude (and the figure-8).

use nalgebra::{Vector2, Vector3};

use super::{finite_vector, Reference, ReferencePoint};
use crate::error::{finite, positive, Error};
use crate::real::lit;
use crate::Real;

/// A horizontal Lissajous curve at constant altitude, analytic, not shaped:
///
/// ```text
/// x = cx + ax sin(ωx t + δx)     ẋ = ax ωx cos(ωx t + δx)     ẍ = −ax ωx² sin(ωx t + δx)
/// y = cy + ay sin(ωy t + δy)     ẏ = ay ωy cos(ωy t + δy)     ÿ = −ay ωy² sin(ωy t + δy)
/// z = cz                         ż = 0                        z̈ = 0
/// ψ = yaw (constant)
/// ```
///
/// [`figure8`](Self::figure8)`(A, ω, h)`: x = A sin ωt, y = (A/2) sin 2ωt,
/// z = h. [`next`](Reference::next) is [`target`](Reference::target);
/// [`start`](Reference::start) does nothing (defined in absolute time).
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Lissajous, Reference};
/// let f8 = Lissajous::figure8(2.0, 0.5, 1.0)?;
/// let p = f8.target(0.0);
/// assert_eq!(p.position, Vector3::new(0.0, 0.0, 1.0));
/// assert_eq!(p.velocity, Vector3::new(1.0, 1.0, 0.0)); // (Aω, Aω, 0)
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Lissajous<T: Real> {
    /// Centre (cx, cy, cz) \[m\]; cz is the altitude.
    pub centre: Vector3<T>,
    /// Amplitudes (ax, ay) \[m\].
    pub amplitude: Vector2<T>,
    /// Angular rates (ωx, ωy) \[rad/s\].
    pub omega: Vector2<T>,
    /// Phases (δx, δy) \[rad\].
    pub phase: Vector2<T>,
    /// Constant yaw ψ \[rad\].
    pub yaw: T,
}

impl<T: Real> Lissajous<T> {
    /// A validated curve (see [`validate`](Self::validate)).
    pub fn new(
        centre: Vector3<T>,
        amplitude: Vector2<T>,
        omega: Vector2<T>,
        phase: Vector2<T>,
        yaw: T,
    ) -> Result<Self, Error> {
        let l = Self { centre, amplitude, omega, phase, yaw };
        l.validate()?;
        Ok(l)
    }

    /// The figure-8 of `amplitude` A \[m\] (> 0) and `omega` ω \[rad/s\]
    /// (finite, nonzero) at `altitude` \[m\], centred on the z axis, yaw 0:
    ///
    /// ```text
    /// x = A sin ωt,   y = (A/2) sin 2ωt,   z = altitude
    /// ```
    pub fn figure8(amplitude: T, omega: T, altitude: T) -> Result<Self, Error> {
        positive("reference.lissajous.amplitude", amplitude)?;
        finite("reference.lissajous.omega", omega)?;
        if omega == T::zero() {
            return Err(Error::InvalidParameter {
                name: "reference.lissajous.omega",
                value: 0.0,
                requirement: "finite and nonzero",
            });
        }
        let two = lit::<T>(2.0);
        Self::new(
            Vector3::new(T::zero(), T::zero(), altitude),
            Vector2::new(amplitude, amplitude / two),
            Vector2::new(omega, two * omega),
            Vector2::zeros(),
            T::zero(),
        )
    }

    /// Every value finite; the error names the field
    /// (`"reference.lissajous.amplitude"`, …).
    pub fn validate(&self) -> Result<(), Error> {
        finite_vector("reference.lissajous.centre", &self.centre)?;
        for (name, v) in [
            ("reference.lissajous.amplitude", &self.amplitude),
            ("reference.lissajous.omega", &self.omega),
            ("reference.lissajous.phase", &self.phase),
        ] {
            for &c in v.iter() {
                finite(name, c)?;
            }
        }
        finite("reference.lissajous.yaw", self.yaw)?;
        Ok(())
    }
}

impl<T: Real> Reference<T> for Lissajous<T> {
    fn start(&mut self, _position: Vector3<T>, _yaw: T) {}

    #[inline(always)]
    fn next(&mut self, t: T, _dt: T) -> ReferencePoint<T> {
        self.target(t)
    }

    #[inline(always)]
    fn next_with_target(&mut self, t: T, dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        let point = self.next(t, dt);
        (point, point.position)
    }

    // Inlined into the tracking tick: returned through memory, the point's
    // fields would be reloaded before their stores retire, a stall on the
    // tick's path.
    #[inline(always)]
    fn target(&self, t: T) -> ReferencePoint<T> {
        let (a, w, d) = (&self.amplitude, &self.omega, &self.phase);
        let ([sx, sy], [cx, cy]) = T::sin_and_cos_lanes([w.x * t + d.x, w.y * t + d.y]);
        let z = T::zero();
        ReferencePoint {
            position: Vector3::new(self.centre.x + a.x * sx, self.centre.y + a.y * sy, self.centre.z),
            velocity: Vector3::new(a.x * w.x * cx, a.y * w.y * cy, z),
            acceleration: Vector3::new(-a.x * w.x * w.x * sx, -a.y * w.y * w.y * sy, z),
            yaw: self.yaw,
            yaw_rate: z,
            yaw_accel: z,
        }
    }
}
