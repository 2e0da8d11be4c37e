//! Reference trajectories for the position loop and yaw: what the vehicle
//! is asked to follow, tick by tick.
//!
//! | type | kind | shaped |
//! |---|---|---|
//! | [`ShapedSetpoint`] | a constant set-point (changeable mid-flight: [`ShapedSetpoint::set_target`]) | yes, by a [`Shaper`] |
//! | [`TrajectorySetpoint`] | a full [`ReferencePoint`] the caller sets each tick ([`TrajectorySetpoint::set`]) | no: tracked as given |
//! | [`Waypoints`] | timed set-points, the last one due in force | yes, by a [`Shaper`] |
//! | [`Circle`] | a horizontal circle at constant altitude | no: analytic derivatives |
//! | [`Lissajous`] | a Lissajous curve (and the figure-8) | no: analytic derivatives |
//! | [`Samples`] | a user-sampled trajectory, linearly interpolated | no |
//! | `AnyReference` (`std`) | any of the above, by value | delegates |
//!
//! A *shaped* reference passes its raw set-point through a second-order
//! pre-filter with speed and acceleration limits ([`Shaping`]), so a step
//! becomes a smooth, feasible trajectory; [`Reference::target`] still gives
//! the raw set-point, the one tracking errors are scored against.
//!
//! Frame: inertial, z up; positions in metres, yaw in radians (not wrapped).

mod circle;
mod hold;
mod lissajous;
mod samples;
mod setpoint;
mod shaper;
mod trajectory;
mod waypoints;

pub use circle::Circle;
pub use hold::Hold;
pub use lissajous::Lissajous;
pub use samples::{Sample, Samples};
pub use setpoint::ShapedSetpoint;
pub use shaper::{Shaper, Shaping};
pub use trajectory::TrajectorySetpoint;
pub use waypoints::{Waypoint, Waypoints};

use nalgebra::Vector3;

use crate::error::Error;
use crate::real::{all_finite, to_f64};
use crate::Real;

/// The reference at one instant for the position loop and yaw.
///
/// ```text
/// position      p_d   [m]
/// velocity      ṗ_d   [m/s]
/// acceleration  p̈_d   [m/s²]
/// yaw           ψ_d   [rad]
/// yaw_rate      ψ̇_d   [rad/s]
/// yaw_accel     ψ̈_d   [rad/s²]
/// ```
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::ReferencePoint;
/// let hover = ReferencePoint::hold(Vector3::new(0.0, 0.0, 1.5), 0.3);
/// assert_eq!(hover.velocity, Vector3::zeros());
/// assert!(hover.is_finite());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePoint<T: Real> {
    /// Desired position p_d \[m\] (inertial frame, z up).
    pub position: Vector3<T>,
    /// Desired velocity ṗ_d \[m/s\].
    pub velocity: Vector3<T>,
    /// Desired acceleration p̈_d \[m/s²\].
    pub acceleration: Vector3<T>,
    /// Desired yaw ψ_d \[rad\].
    pub yaw: T,
    /// Desired yaw rate ψ̇_d \[rad/s\].
    pub yaw_rate: T,
    /// Desired yaw acceleration ψ̈_d \[rad/s²\].
    pub yaw_accel: T,
}

impl<T: Real> ReferencePoint<T> {
    /// Hold `position` \[m\] and `yaw` \[rad\]: every derivative zero.
    pub fn hold(position: Vector3<T>, yaw: T) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            yaw,
            yaw_rate: T::zero(),
            yaw_accel: T::zero(),
        }
    }

    /// Whether every value is finite (no NaN, no infinity).
    pub fn is_finite(&self) -> bool {
        let (p, v, a) = (&self.position, &self.velocity, &self.acceleration);
        all_finite([p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z, self.yaw, self.yaw_rate, self.yaw_accel])
    }

    /// `Ok` when every value is finite, else the first offender by name:
    /// `"reference.position"`, `"reference.velocity"`,
    /// `"reference.acceleration"`, `"reference.yaw"`, `"reference.yaw_rate"`,
    /// `"reference.yaw_accel"`.
    pub fn validate(&self) -> Result<(), Error> {
        finite_vector("reference.position", &self.position)?;
        finite_vector("reference.velocity", &self.velocity)?;
        finite_vector("reference.acceleration", &self.acceleration)?;
        crate::error::finite("reference.yaw", self.yaw)?;
        crate::error::finite("reference.yaw_rate", self.yaw_rate)?;
        crate::error::finite("reference.yaw_accel", self.yaw_accel)?;
        Ok(())
    }
}

/// A reference an autopilot can implement.
///
/// The caller's loop, at a fixed tick `dt`:
///
/// ```text
/// reference.start(p_measured, ψ_measured)
/// for k = 0, 1, 2, …:   t = k·dt
///     r = reference.next(t, dt)      // what the controller tracks
///     e = reference.target(t)        // what the tracking error is scored against
/// ```
pub trait Reference<T: Real> {
    /// Start (or restart) at the vehicle's measured position \[m\] and yaw
    /// \[rad\], at rest. Shaped references start their filter here
    /// (position = measured, velocity 0). Unshaped trajectories, defined in
    /// absolute time, only rewind their lookup cursor.
    fn start(&mut self, position: Vector3<T>, yaw: T);

    /// The reference for the tick at time `t` \[s\]; successive calls
    /// advance `t` by `dt` \[s\] (> 0). Shaped references return their
    /// filter state *before* advancing it by `dt` (so the first call after
    /// [`start`](Self::start) returns the start point at rest, with the
    /// acceleration about to be applied). Never panics, never allocates.
    fn next(&mut self, t: T, dt: T) -> ReferencePoint<T>;

    /// The *unshaped* reference at `t` \[s\] (the set-point in force itself,
    /// or the trajectory at `t`): what tracking errors are scored against.
    /// Pure.
    fn target(&self, t: T) -> ReferencePoint<T>;

    /// [`next`](Self::next) and the position of [`target`](Self::target)
    /// at the same t, in one call: a reference that is not shaped (its
    /// `next` is its `target`) computes them once. Never panics.
    #[inline]
    fn next_with_target(&mut self, t: T, dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        let point = self.next(t, dt);
        (point, self.target(t).position)
    }
}

/// `Ok(v)` when every component of `v` is finite, else the named error
/// reporting the first offending component.
pub(crate) fn finite_vector<T: Real>(name: &'static str, v: &Vector3<T>) -> Result<(), Error> {
    match v.iter().find(|c| !c.is_finite()) {
        Some(&c) => Err(Error::InvalidParameter { name, value: to_f64(c), requirement: "finite" }),
        None => Ok(()),
    }
}

#[cfg(feature = "std")]
mod any;
#[cfg(feature = "std")]
pub use any::AnyReference;
