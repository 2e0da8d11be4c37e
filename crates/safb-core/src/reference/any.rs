//! Any reference, by value (`std`): what Python and scenario files use.

use std::vec::Vec;

use nalgebra::Vector3;

use super::{Circle, Hold, Lissajous, Reference, ReferencePoint, Sample, Samples, ShapedSetpoint, Waypoint, Waypoints};
use crate::Real;

/// Any of the crate's references, owning its storage; implements
/// [`Reference`] by delegation.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{AnyReference, Circle, Reference};
/// let mut r: AnyReference<f64> = Circle::new(Vector3::new(0.0, 0.0, 1.0), 1.0, 1.0, 0.0)?.into();
/// r.start(Vector3::zeros(), 0.0);
/// assert_eq!(r.next(0.0, 0.01).position, Vector3::new(1.0, 0.0, 1.0));
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum AnyReference<T: Real> {
    /// A constant point, not shaped.
    Hold(Hold<T>),
    /// A shaped constant set-point.
    Setpoint(ShapedSetpoint<T>),
    /// Shaped timed set-points.
    Waypoints(Waypoints<T, Vec<Waypoint<T>>>),
    /// A horizontal circle.
    Circle(Circle<T>),
    /// A Lissajous curve.
    Lissajous(Lissajous<T>),
    /// A sampled trajectory.
    Samples(Samples<T, Vec<Sample<T>>>),
}

macro_rules! delegate {
    ($self:ident, $r:ident => $e:expr) => {
        match $self {
            AnyReference::Hold($r) => $e,
            AnyReference::Setpoint($r) => $e,
            AnyReference::Waypoints($r) => $e,
            AnyReference::Circle($r) => $e,
            AnyReference::Lissajous($r) => $e,
            AnyReference::Samples($r) => $e,
        }
    };
}

impl<T: Real> Reference<T> for AnyReference<T> {
    fn start(&mut self, position: Vector3<T>, yaw: T) {
        delegate!(self, r => r.start(position, yaw));
    }

    fn next(&mut self, t: T, dt: T) -> ReferencePoint<T> {
        delegate!(self, r => r.next(t, dt))
    }

    fn target(&self, t: T) -> ReferencePoint<T> {
        delegate!(self, r => r.target(t))
    }

    fn next_with_target(&mut self, t: T, dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        delegate!(self, r => r.next_with_target(t, dt))
    }
}

impl<T: Real> From<Hold<T>> for AnyReference<T> {
    fn from(r: Hold<T>) -> Self {
        AnyReference::Hold(r)
    }
}

impl<T: Real> From<ShapedSetpoint<T>> for AnyReference<T> {
    fn from(r: ShapedSetpoint<T>) -> Self {
        Self::Setpoint(r)
    }
}

impl<T: Real> From<Waypoints<T, Vec<Waypoint<T>>>> for AnyReference<T> {
    fn from(r: Waypoints<T, Vec<Waypoint<T>>>) -> Self {
        Self::Waypoints(r)
    }
}

impl<T: Real> From<Circle<T>> for AnyReference<T> {
    fn from(r: Circle<T>) -> Self {
        Self::Circle(r)
    }
}

impl<T: Real> From<Lissajous<T>> for AnyReference<T> {
    fn from(r: Lissajous<T>) -> Self {
        Self::Lissajous(r)
    }
}

impl<T: Real> From<Samples<T, Vec<Sample<T>>>> for AnyReference<T> {
    fn from(r: Samples<T, Vec<Sample<T>>>) -> Self {
        Self::Samples(r)
    }
}
