//! A step's reward and why an episode ends.

use nalgebra::Vector3;

use crate::error::tilt_ok;
use crate::{AttitudeTrig, ReferencePoint, State};

use super::RewardWeights;

/// Why an episode ended, or that it runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum EpisodeStatus {
    /// Not ended (or ended by truncation alone).
    #[default]
    Running,
    /// cos φ · cos θ below [`MIN_COS_TILT`](crate::MIN_COS_TILT), the floor
    /// below which every law refuses (or not a number).
    Tilt,
    /// z ≤ 0.
    Ground,
    /// |x| > bx, |y| > by or z > bz for the box (bx, by, bz).
    OutOfBounds,
    /// The core refused a tick: a non-finite state, or a law that cannot
    /// command. The refused tick applied nothing.
    Refused,
}

impl EpisodeStatus {
    /// `"running"`, `"tilt"`, `"ground"`, `"out_of_bounds"` or `"refused"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            EpisodeStatus::Running => "running",
            EpisodeStatus::Tilt => "tilt",
            EpisodeStatus::Ground => "ground",
            EpisodeStatus::OutOfBounds => "out_of_bounds",
            EpisodeStatus::Refused => "refused",
        }
    }

    /// The termination of a true state in the box `bounds` (bx, by, bz)
    /// \[m\]: the tilt floor first, then the ground, then the box; else
    /// [`Running`](Self::Running).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use safb_core::{env::EpisodeStatus, State};
    /// let bounds = Vector3::new(5.0, 5.0, 5.0);
    /// let mut x = State::<f64>::default();
    /// assert_eq!(EpisodeStatus::of(&x, &bounds), EpisodeStatus::Ground); // z = 0
    /// x.position.z = 1.0;
    /// assert_eq!(EpisodeStatus::of(&x, &bounds), EpisodeStatus::Running);
    /// ```
    #[must_use]
    pub fn of(x: &State<f64>, bounds: &Vector3<f64>) -> Self {
        let p = &x.position;
        if !tilt_ok(AttitudeTrig::cos_tilt_of(&x.attitude)) {
            EpisodeStatus::Tilt
        } else if p.z <= 0.0 {
            EpisodeStatus::Ground
        } else if p.x.abs() > bounds.x || p.y.abs() > bounds.y || p.z > bounds.z {
            EpisodeStatus::OutOfBounds
        } else {
            EpisodeStatus::Running
        }
    }
}

impl RewardWeights {
    /// The reward of a step (see [`RewardWeights`]) that ended at the true
    /// state `x` against `target`, for the clipped action `a`; a reward
    /// that is not finite (an overflowing error) is −crash_penalty.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use safb_core::{env::RewardWeights, ReferencePoint, State};
    /// let mut x = State::<f64>::default();
    /// x.position.z = 1.0;
    /// let target = ReferencePoint::hold(Vector3::zeros(), 0.0);
    /// let r = RewardWeights::default().reward(&x, &target, &[0.0; 4], false);
    /// assert!((r - (1.0 - 1.0 * 1.0)).abs() < 1e-15); // alive bonus − 1 m of error
    /// ```
    #[must_use]
    pub fn reward(&self, x: &State<f64>, target: &ReferencePoint<f64>, a: &[f64; 4], terminated: bool) -> f64 {
        let effort: f64 = a.iter().map(|ai| ai * ai).sum::<f64>() * 0.25;
        let mut reward = self.alive_bonus
            - self.position_weight * (x.position - target.position).norm()
            - self.velocity_weight * (x.velocity - target.velocity).norm()
            - self.effort_weight * effort;
        if terminated {
            reward -= self.crash_penalty;
        }
        if !reward.is_finite() {
            reward = -self.crash_penalty;
        }
        reward
    }
}
