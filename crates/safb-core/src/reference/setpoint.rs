//! A constant set-point, shaped.

use nalgebra::Vector3;

use super::{finite_vector, Reference, ReferencePoint, Shaper, Shaping};
use crate::error::{finite, Error};
use crate::Real;

/// A constant target position \[m\] and yaw \[rad\], shaped by a [`Shaper`].
///
/// [`next`](Reference::next) returns the filter's state before its tick
/// (see [`Shaper::step`]); [`target`](Reference::target) the raw set-point
/// with zero derivatives. [`set_target`](Self::set_target) changes the
/// set-point mid-flight: the filter continues from where it is, so a jump
/// of the raw set-point becomes a ramp within the speed and acceleration
/// limits, while the tracking error is still scored against the raw point.
/// For a set-point the caller has already shaped (a planner's position,
/// velocity, acceleration and yaw each tick), see
/// [`TrajectorySetpoint`](crate::TrajectorySetpoint): tracked as given.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Reference, ShapedSetpoint, Shaping};
/// let mut r = ShapedSetpoint::new(Vector3::new(0.0, 0.0, 2.0), 0.0, Shaping::<f64>::default())?;
/// r.start(Vector3::zeros(), 0.0);
/// let dt = 0.001;
/// let first = r.next(0.0, dt);
/// assert_eq!(first.position, Vector3::zeros()); // starts at the vehicle, at rest
/// assert_eq!(first.velocity, Vector3::zeros());
/// assert_eq!(r.target(0.0).position.z, 2.0);    // scored against the raw step
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapedSetpoint<T: Real> {
    position: Vector3<T>,
    yaw: T,
    shaper: Shaper<T>,
}

impl<T: Real> ShapedSetpoint<T> {
    /// The set-point `position` \[m\], `yaw` \[rad\] (finite), shaped with
    /// `shaping` (validated). The filter is at rest at the origin until
    /// [`start`](Reference::start).
    pub fn new(position: Vector3<T>, yaw: T, shaping: Shaping<T>) -> Result<Self, Error> {
        check(&position, yaw)?;
        Ok(Self { position, yaw, shaper: Shaper::new(shaping)? })
    }

    /// Change the set-point to `position` \[m\], `yaw` \[rad\] (finite); the
    /// filter continues from its current state. On error nothing changes.
    pub fn set_target(&mut self, position: Vector3<T>, yaw: T) -> Result<(), Error> {
        check(&position, yaw)?;
        self.position = position;
        self.yaw = yaw;
        Ok(())
    }

    /// The filter.
    pub fn shaper(&self) -> &Shaper<T> {
        &self.shaper
    }
}

fn check<T: Real>(position: &Vector3<T>, yaw: T) -> Result<(), Error> {
    finite_vector("reference.setpoint.position", position)?;
    finite("reference.setpoint.yaw", yaw)?;
    Ok(())
}

impl<T: Real> Reference<T> for ShapedSetpoint<T> {
    fn start(&mut self, position: Vector3<T>, yaw: T) {
        self.shaper.reset(position, yaw);
    }

    fn next(&mut self, _t: T, dt: T) -> ReferencePoint<T> {
        self.shaper.step(self.position, self.yaw, dt)
    }

    fn target(&self, _t: T) -> ReferencePoint<T> {
        ReferencePoint::hold(self.position, self.yaw)
    }
}
