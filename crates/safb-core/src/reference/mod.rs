//! TEMPORARY stand-in for the reference module (replaced at merge).
#![allow(missing_docs)]
use nalgebra::Vector3;

use crate::Real;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePoint<T: Real> {
    pub position: Vector3<T>,
    pub velocity: Vector3<T>,
    pub acceleration: Vector3<T>,
    pub yaw: T,
    pub yaw_rate: T,
    pub yaw_accel: T,
}

impl<T: Real> ReferencePoint<T> {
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
}

pub trait Reference<T: Real> {
    fn start(&mut self, position: Vector3<T>, yaw: T);
    fn next(&mut self, t: T, dt: T) -> ReferencePoint<T>;
    fn target(&self, t: T) -> ReferencePoint<T>;
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hold<T: Real>(pub ReferencePoint<T>);
impl<T: Real> Reference<T> for Hold<T> {
    fn start(&mut self, _: Vector3<T>, _: T) {}
    fn next(&mut self, _: T, _: T) -> ReferencePoint<T> {
        self.0
    }
    fn target(&self, _: T) -> ReferencePoint<T> {
        self.0
    }
}
