//! A user-sampled trajectory, linearly interpolated.

use nalgebra::Vector3;

use super::{finite_vector, Reference, ReferencePoint};
use crate::error::{finite, Error};
use crate::real::to_f64;
use crate::Real;

/// One sample of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Sample<T: Real> {
    /// Time \[s\].
    pub time: T,
    /// Position p_d \[m\].
    pub position: Vector3<T>,
    /// Velocity ṗ_d \[m/s\].
    pub velocity: Vector3<T>,
    /// Acceleration p̈_d \[m/s²\].
    pub acceleration: Vector3<T>,
    /// Yaw ψ_d \[rad\].
    pub yaw: T,
}

/// A user-sampled trajectory, not shaped: every field interpolated
/// piecewise-linearly between the samples (the velocity and acceleration
/// are the samples' own, not the position's slope), the yaw rate the yaw's
/// slope on the segment:
///
/// ```text
/// t < t_0:             sample 0 as given, ψ̇ = 0
/// t_i ≤ t ≤ t_{i+1}:   s = (t − t_i)/(t_{i+1} − t_i)
///                      f = (1 − s)·f_i + s·f_{i+1}     for f = p, ṗ, p̈, ψ
///                      ψ̇ = (ψ_{i+1} − ψ_i)/(t_{i+1} − t_i)
/// t > t_last:          hold(p_last, ψ_last): zero velocity and acceleration
/// ψ̈ = 0 throughout
/// ```
///
/// Storage `S` as for [`Waypoints`](super::Waypoints). [`next`](Reference::next)
/// is [`target`](Reference::target) found through a cursor, O(1) amortised
/// per tick; `target` itself searches, O(log n); [`start`](Reference::start)
/// only rewinds the cursor.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Reference, Sample, Samples};
/// let climb = |time: f64, z: f64| Sample {
///     time,
///     position: Vector3::new(0.0, 0.0, z),
///     velocity: Vector3::new(0.0, 0.0, 0.5),
///     acceleration: Vector3::zeros(),
///     yaw: 0.0,
/// };
/// let r = Samples::new([climb(0.0, 0.0), climb(2.0, 1.0)])?;
/// assert_eq!(r.target(1.0).position.z, 0.5);
/// assert_eq!(r.target(3.0).position.z, 1.0);   // holds after the end…
/// assert_eq!(r.target(3.0).velocity.z, 0.0);  // …at rest
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Samples<T: Real, S: AsRef<[Sample<T>]>> {
    points: S,
    /// The segment [i, i+1] the last t seen by `next` fell in (0 ≤ i ≤ n − 2).
    cursor: usize,
    _scalar: core::marker::PhantomData<T>,
}

impl<T: Real, S: AsRef<[Sample<T>]>> Samples<T, S> {
    /// Validated `samples`: at least two, every value finite, times strictly
    /// increasing. The error names the field (`"reference.samples.time"`,
    /// `"reference.samples.velocity"`, …) and the offending value.
    pub fn new(samples: S) -> Result<Self, Error> {
        validate(samples.as_ref())?;
        Ok(Self { points: samples, cursor: 0, _scalar: core::marker::PhantomData })
    }

    /// The samples.
    pub fn samples(&self) -> &[Sample<T>] {
        self.points.as_ref()
    }

    /// The reference at `t` on segment `i` (the clamping of the type's docs).
    fn at(&self, i: usize, t: T) -> ReferencePoint<T> {
        let s = self.points.as_ref();
        let (Some(first), Some(last)) = (s.first(), s.last()) else {
            return ReferencePoint::hold(Vector3::zeros(), T::zero()); // unreachable: validated
        };
        if t < first.time {
            return ReferencePoint {
                position: first.position,
                velocity: first.velocity,
                acceleration: first.acceleration,
                yaw: first.yaw,
                yaw_rate: T::zero(),
                yaw_accel: T::zero(),
            };
        }
        if t > last.time {
            return ReferencePoint::hold(last.position, last.yaw);
        }
        let (Some(a), Some(b)) = (s.get(i), s.get(i + 1)) else {
            return ReferencePoint::hold(last.position, last.yaw); // unreachable: i ≤ n − 2
        };
        let span = b.time - a.time; // > 0: strictly increasing
        let u = (t - a.time) / span;
        let v = T::one() - u;
        ReferencePoint {
            position: a.position * v + b.position * u,
            velocity: a.velocity * v + b.velocity * u,
            acceleration: a.acceleration * v + b.acceleration * u,
            yaw: a.yaw * v + b.yaw * u,
            yaw_rate: (b.yaw - a.yaw) / span,
            yaw_accel: T::zero(),
        }
    }
}

fn validate<T: Real>(samples: &[Sample<T>]) -> Result<(), Error> {
    if samples.len() < 2 {
        return Err(Error::InvalidParameter {
            name: "reference.samples",
            value: samples.len() as f64,
            requirement: "at least two samples",
        });
    }
    let mut previous: Option<T> = None;
    for s in samples {
        finite("reference.samples.time", s.time)?;
        if previous.is_some_and(|p| s.time <= p) {
            return Err(Error::InvalidParameter {
                name: "reference.samples.time",
                value: to_f64(s.time),
                requirement: "strictly increasing",
            });
        }
        previous = Some(s.time);
        finite_vector("reference.samples.position", &s.position)?;
        finite_vector("reference.samples.velocity", &s.velocity)?;
        finite_vector("reference.samples.acceleration", &s.acceleration)?;
        finite("reference.samples.yaw", s.yaw)?;
    }
    Ok(())
}

impl<T: Real, S: AsRef<[Sample<T>]>> Reference<T> for Samples<T, S> {
    fn start(&mut self, _position: Vector3<T>, _yaw: T) {
        self.cursor = 0;
    }

    fn next(&mut self, t: T, _dt: T) -> ReferencePoint<T> {
        let s = self.points.as_ref();
        let last_segment = s.len().saturating_sub(2);
        while self.cursor < last_segment && s.get(self.cursor + 1).is_some_and(|x| x.time <= t) {
            self.cursor += 1;
        }
        while self.cursor > 0 && s.get(self.cursor).is_some_and(|x| x.time > t) {
            self.cursor -= 1;
        }
        self.at(self.cursor, t)
    }

    fn target(&self, t: T) -> ReferencePoint<T> {
        let s = self.points.as_ref();
        let count = s.partition_point(|x| x.time <= t);
        self.at(count.saturating_sub(1).min(s.len().saturating_sub(2)), t)
    }

    /// The cursor's point is the target's (the same segment, min(i, n − 2),
    /// for every t): one lookup, O(1) amortised, not a binary search per tick.
    fn next_with_target(&mut self, t: T, dt: T) -> (ReferencePoint<T>, Vector3<T>) {
        let point = self.next(t, dt);
        (point, point.position)
    }
}
