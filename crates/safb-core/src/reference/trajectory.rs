//! A full set-point, set by an autopilot each tick.

use nalgebra::Vector3;

use super::{Reference, ReferencePoint};
use crate::error::Error;
use crate::Real;

/// A [`ReferencePoint`] (position, velocity, acceleration, yaw, yaw rate,
/// yaw acceleration) that the caller sets each tick, tracked as given:
/// what a planner or an autopilot's trajectory generator hands over.
///
/// [`next`](Reference::next) and [`target`](Reference::target) both return
/// the point last [`set`](Self::set) (the law tracks it and is scored
/// against it); [`start`](Reference::start) leaves it alone. Unlike
/// [`ShapedSetpoint::set_target`](crate::ShapedSetpoint::set_target), which
/// takes a raw position and shapes it into a feasible trajectory, nothing
/// is smoothed here: a jump of the position is a step of the law's
/// position error, its response bounded by the tilt cone and the thrust
/// cap, and the velocity and acceleration are feed-forward the caller
/// vouches for. Shaping is the caller's choice.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Reference, ReferencePoint, TrajectorySetpoint};
/// let mut r = TrajectorySetpoint::new(ReferencePoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.0))?;
/// let along = ReferencePoint { velocity: Vector3::new(0.5, 0.0, 0.0), ..ReferencePoint::hold(Vector3::new(0.1, 0.0, 1.0), 0.0) };
/// r.set(along)?;
/// assert_eq!(r.next(0.2, 1e-3), along);
/// let bad = ReferencePoint { yaw_rate: f64::NAN, ..along };
/// assert!(r.set(bad).is_err());
/// assert_eq!(r.point(), &along); // refused: nothing changed
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySetpoint<T: Real> {
    point: ReferencePoint<T>,
}

impl<T: Real> TrajectorySetpoint<T> {
    /// Starting at `point` (every value finite, else the first by name:
    /// `"reference.position"`, … [`ReferencePoint::validate`]).
    pub fn new(point: ReferencePoint<T>) -> Result<Self, Error> {
        point.validate()?;
        Ok(Self { point })
    }

    /// Replaces the point (every value finite); on error nothing changes.
    pub fn set(&mut self, point: ReferencePoint<T>) -> Result<(), Error> {
        point.validate()?;
        self.point = point;
        Ok(())
    }

    /// The point in force.
    pub fn point(&self) -> &ReferencePoint<T> {
        &self.point
    }
}

impl<T: Real> Reference<T> for TrajectorySetpoint<T> {
    fn start(&mut self, _position: Vector3<T>, _yaw: T) {}

    #[inline]
    fn next(&mut self, _t: T, _dt: T) -> ReferencePoint<T> {
        self.point
    }

    #[inline]
    fn target(&self, _t: T) -> ReferencePoint<T> {
        self.point
    }

    #[inline]
    fn next_with_target(&mut self, _t: T, _dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        (self.point, self.point.position)
    }
}
