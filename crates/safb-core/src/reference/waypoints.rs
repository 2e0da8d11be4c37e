//! Timed set-points, shaped.

use nalgebra::Vector3;

use super::{finite_vector, Reference, ReferencePoint, Shaper, Shaping};
use crate::error::{finite, non_negative, Error};
use crate::real::to_f64;
use crate::Real;

/// A set-point that comes into force at `time`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Waypoint<T: Real> {
    /// When it comes into force \[s\] (finite, ≥ 0).
    pub time: T,
    /// Target position \[m\].
    pub position: Vector3<T>,
    /// Target yaw \[rad\].
    pub yaw: T,
}

/// Timed set-points, shaped by a [`Shaper`].
///
/// The set-point in force at t is the last waypoint with time ≤ t; before
/// the first waypoint's time, the position and yaw given to
/// [`start`](Reference::start) (hold where the vehicle was):
///
/// ```text
/// target(t) = hold(p_start, ψ_start)          t < t_0
///           = hold(p_k, ψ_k)                  t_k ≤ t < t_{k+1}   (t_n = ∞)
/// next(t, dt) = Shaper::step(target(t), dt)   (the filter state before its tick)
/// ```
///
/// Storage `S` is anything that derefs as a slice: `[Waypoint<f32>; 4]` or
/// `&'static [Waypoint<f32>]` on firmware, `Vec<Waypoint<f64>>` with `std`.
/// [`next`](Reference::next) keeps a cursor, O(1) amortised per tick
/// whatever the direction t moves; [`target`](Reference::target) (pure)
/// searches, O(log n).
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Reference, Shaping, Waypoint, Waypoints};
/// let wps = [
///     Waypoint { time: 1.0, position: Vector3::new(0.0, 0.0, 1.0), yaw: 0.0 },
///     Waypoint { time: 5.0, position: Vector3::new(2.0, 0.0, 1.0), yaw: 0.5 },
/// ];
/// let mut r = Waypoints::new(wps, Shaping::<f64>::default())?;
/// r.start(Vector3::zeros(), 0.0);
/// assert_eq!(r.target(0.5).position, Vector3::zeros());          // before t_0: hold
/// assert_eq!(r.target(1.0).position, Vector3::new(0.0, 0.0, 1.0));
/// assert_eq!(r.target(9.0).yaw, 0.5);
/// let p = r.next(0.0, 0.01);
/// assert_eq!(p.position, Vector3::zeros());
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoints<T: Real, S: AsRef<[Waypoint<T>]>> {
    points: S,
    shaper: Shaper<T>,
    hold_position: Vector3<T>,
    hold_yaw: T,
    /// How many waypoints have time ≤ the last t seen by `next`.
    cursor: usize,
}

impl<T: Real, S: AsRef<[Waypoint<T>]>> Waypoints<T, S> {
    /// Validated `waypoints` (at least one; times finite, ≥ 0 and strictly
    /// increasing; positions and yaws finite), shaped with `shaping`. Until
    /// [`start`](Reference::start) the vehicle is taken at rest at the origin,
    /// yaw 0. The error names the field (`"reference.waypoints.time"`, …).
    pub fn new(waypoints: S, shaping: Shaping<T>) -> Result<Self, Error> {
        validate(waypoints.as_ref())?;
        Ok(Self {
            points: waypoints,
            shaper: Shaper::new(shaping)?,
            hold_position: Vector3::zeros(),
            hold_yaw: T::zero(),
            cursor: 0,
        })
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[Waypoint<T>] {
        self.points.as_ref()
    }

    /// The filter.
    pub fn shaper(&self) -> &Shaper<T> {
        &self.shaper
    }

    /// The set-point in force when `count` waypoints have time ≤ t.
    fn in_force(&self, count: usize) -> ReferencePoint<T> {
        match count.checked_sub(1).and_then(|i| self.points.as_ref().get(i)) {
            Some(w) => ReferencePoint::hold(w.position, w.yaw),
            None => ReferencePoint::hold(self.hold_position, self.hold_yaw),
        }
    }
}

fn validate<T: Real>(waypoints: &[Waypoint<T>]) -> Result<(), Error> {
    if waypoints.is_empty() {
        return Err(Error::InvalidParameter {
            name: "reference.waypoints",
            value: 0.0,
            requirement: "at least one waypoint",
        });
    }
    let mut previous: Option<T> = None;
    for w in waypoints {
        non_negative("reference.waypoints.time", w.time)?;
        if previous.is_some_and(|p| w.time <= p) {
            return Err(Error::InvalidParameter {
                name: "reference.waypoints.time",
                value: to_f64(w.time),
                requirement: "strictly increasing",
            });
        }
        previous = Some(w.time);
        finite_vector("reference.waypoints.position", &w.position)?;
        finite("reference.waypoints.yaw", w.yaw)?;
    }
    Ok(())
}

impl<T: Real, S: AsRef<[Waypoint<T>]>> Reference<T> for Waypoints<T, S> {
    fn start(&mut self, position: Vector3<T>, yaw: T) {
        self.hold_position = position;
        self.hold_yaw = yaw;
        self.cursor = 0;
        self.shaper.reset(position, yaw);
    }

    fn next(&mut self, t: T, dt: T) -> ReferencePoint<T> {
        let w = self.points.as_ref();
        while w.get(self.cursor).is_some_and(|w| w.time <= t) {
            self.cursor += 1;
        }
        while let Some(i) = self.cursor.checked_sub(1).filter(|&i| w.get(i).is_some_and(|w| w.time > t)) {
            self.cursor = i;
        }
        let set = self.in_force(self.cursor);
        self.shaper.step(set.position, set.yaw, dt)
    }

    fn target(&self, t: T) -> ReferencePoint<T> {
        self.in_force(self.points.as_ref().partition_point(|w| w.time <= t))
    }
}
