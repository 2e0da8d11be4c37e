//! A constant reference, not shaped.

use nalgebra::Vector3;

use super::{finite_vector, Reference, ReferencePoint};
use crate::error::{finite, Error};
use crate::Real;

/// A constant position \[m\] and yaw \[rad\] with zero derivatives, passed
/// to the loop as it is (not shaped): the constant set-points of the
/// paper's law, or a hover hold whose target is where the vehicle already is.
///
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Hold, Reference};
/// let mut r = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0)?;
/// assert_eq!(r.next(3.0, 1e-3).position.z, 1.0);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hold<T: Real>(ReferencePoint<T>);

impl<T: Real> Hold<T> {
    /// Hold `position` \[m\] and `yaw` \[rad\] (finite).
    pub fn new(position: Vector3<T>, yaw: T) -> Result<Self, Error> {
        finite_vector("reference.hold.position", &position)?;
        finite("reference.hold.yaw", yaw)?;
        Ok(Self(ReferencePoint::hold(position, yaw)))
    }
}

impl<T: Real> Reference<T> for Hold<T> {
    fn start(&mut self, _position: Vector3<T>, _yaw: T) {}

    fn next(&mut self, _t: T, _dt: T) -> ReferencePoint<T> {
        self.0
    }

    fn next_with_target(&mut self, t: T, dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        let point = self.next(t, dt);
        (point, point.position)
    }

    fn target(&self, _t: T) -> ReferencePoint<T> {
        self.0
    }
}
