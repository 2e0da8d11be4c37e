//! The controllers and the seam they share.
//!
//! Every controller implements [`Controller`]: a tick's command from
//! (t, the measured state, Ωr), then an adaptation step with what the plant
//! really got. [`ClosedLoop`](crate::ClosedLoop) is generic over it (static
//! dispatch, no heap). The implementations:
//!
//! | controller | what |
//! |---|---|
//! | [`AdaptiveBackstepping`] | the paper's law (MODEL.md §4): attitude and altitude to constant set-points |
//! | [`Tracking`] | the tracking law (MODEL.md §6): position and trajectory tracking |
//! | [`Pid`] | the baseline (MODEL.md §7): a PX4-style cascaded PID, nominal parameters only |
//!
//! Each splits a tick in two so a mixer can sit between them (MODEL.md §4.1):
//! `command` computes U from the measured state, `adapt` advances the
//! estimates with the U the plant really got.

mod airframe_gains;
#[cfg(feature = "std")]
mod any;
mod backstepping;
mod channel;
mod filters;
mod gains;
mod pid;
mod tracking;

use nalgebra::Vector3;

use crate::error::Error;
use crate::kinematics::EulerKinematics;
use crate::state::{Finite, Input, State};
use crate::Real;

pub use crate::channel::Saturation;
pub use airframe_gains::design_thrust_to_weight;
#[cfg(feature = "std")]
pub use any::{AnyCommand, AnyController, AnyEstimates};
pub use backstepping::{AdaptiveBackstepping, Command};
pub use channel::ChannelStatus;
pub use gains::{Estimates, Gains, Setpoint};
pub use pid::{Pid, PidCommand, PidGains};
pub use tracking::{ChannelTuning, Tracking, TrackingCommand, TrackingEstimates, TrackingGains};

/// A controller the closed loop can run: the seam between the laws and the
/// simulation (and an autopilot's main loop).
///
/// One tick is [`command`](Self::command), the mixer and rotor clip outside,
/// then [`adapt`](Self::adapt) with the inputs the plant really got.
pub trait Controller<T: Real> {
    /// One tick's command, carrying what [`adapt`](Self::adapt) needs.
    type Command: Copy;
    /// The controller's estimates, in the order of [`estimate_names`](Self::estimate_names).
    type Estimates: Copy + AsRef<[T]>;

    /// The estimates' names (CSV columns, Python fields): `phi1`…
    fn estimate_names(&self) -> &'static [&'static str];

    /// The control period dt \[s\].
    fn dt(&self) -> T;

    /// U_k at time t \[s\] from the measured state x_k and the residual rotor
    /// speed Ωr_k \[rad/s\]. Advances the controller's own filters and
    /// reference by one tick (not its estimates). On error the estimates
    /// are unchanged.
    fn command(&mut self, t: T, x: &State<T>, omega_r: T) -> Result<Self::Command, Error>;

    /// [`command`](Self::command) given cos φ · cos θ of `x` already
    /// computed ([`AttitudeTrig`](crate::AttitudeTrig)): the closed loop
    /// shares its trigonometry with the first RK4 stage, and flight code
    /// may share its own. The law trusts the value; the same bits as
    /// `command` when it is cos φ · cos θ of `x`. The default ignores it.
    #[inline(always)]
    fn command_with_cos_tilt(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        cos_phi_cos_theta: T,
    ) -> Result<Self::Command, Error> {
        let _ = cos_phi_cos_theta;
        self.command(t, x, omega_r)
    }

    /// [`command_with_cos_tilt`](Self::command_with_cos_tilt) of a
    /// measurement known finite, which the law need not check again: what
    /// the closed loop calls with its own state. The same result; the
    /// default is `command_with_cos_tilt`.
    #[inline(always)]
    fn command_finite(&mut self, t: T, x: Finite<'_, T>, cos_phi_cos_theta: T) -> Result<Self::Command, Error> {
        self.command_with_cos_tilt(t, x.state(), x.omega_r(), cos_phi_cos_theta)
    }

    /// [`command_with_cos_tilt`](Self::command_with_cos_tilt) given W(η)
    /// at x's attitude already built ([`EulerKinematics`], whose sines and
    /// cosines give cos φ · cos θ): a rigid body's read-out builds it to turn
    /// body rates into η̇, and a law on body rates needs it again. The law
    /// trusts it; the same bits as `command` when it is
    /// `EulerKinematics::of(&x.attitude)`. The default passes its cos φ · cos θ on.
    #[inline(always)]
    fn command_with_kinematics(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        kinematics: &EulerKinematics<T>,
    ) -> Result<Self::Command, Error> {
        self.command_with_cos_tilt(t, x, omega_r, kinematics.trig.cos_tilt())
    }

    /// The inputs U1…U4 a command asks for.
    fn input(cmd: &Self::Command) -> Input<T>;

    /// η_d = (φ_d, θ_d, ψ_d) \[rad\], the attitude the command's attitude
    /// channels tracked, for a law that has one (`None` by default). Called
    /// on the controller that computed `cmd`, before its adaptation.
    fn attitude_setpoint(&self, cmd: &Self::Command) -> Option<Vector3<T>> {
        let _ = cmd;
        None
    }

    /// Advances the estimates (and integral states) with the inputs the
    /// plant really got, Ū_k, and which channels' actuators saturated.
    /// Refuses a non-finite `applied`, changing nothing.
    fn adapt(&mut self, cmd: &Self::Command, applied: &Input<T>, saturation: &Saturation) -> Result<(), Error>;

    /// The current estimates.
    fn estimates(&self) -> Self::Estimates;

    /// The flags and internal states after the last tick.
    fn diagnostics(&self) -> Diagnostics<T>;

    /// Whether an estimate sits on a projection bound after the last tick
    /// ([`Diagnostics::on_bound`], without assembling the rest).
    fn on_bound(&self) -> bool {
        self.diagnostics().on_bound()
    }

    /// The unshaped reference position at t \[m\], for a controller that
    /// tracks one (`None` for attitude-only laws).
    fn reference_position(&self, t: T) -> Option<Vector3<T>> {
        let _ = t;
        None
    }
}

/// A controller's view of itself after a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct Diagnostics<T> {
    /// e1 = q − q_d per channel: roll, pitch, yaw \[rad\], altitude, x, y \[m\].
    pub tracking_error: [T; 6],
    /// e2, the sliding surface per channel (same order) \[rad/s or m/s\].
    pub sliding_surface: [T; 6],
    /// ξ, the integral states (same order) \[rad·s or m·s\].
    pub integral: [T; 6],
    /// The tracking part of V (MODEL.md §6.1) summed over the attitude and
    /// altitude channels: Σ ½e1² + ½kI ξ² + ½e2² (the estimate terms need
    /// the truth; see the controller's `lyapunov`).
    pub lyapunov_tracking: T,
    /// What each of roll, pitch, yaw, altitude's last adaptation step did.
    pub channels: [ChannelStatus; 4],
    /// The thrust vector was cut to the tilt cone.
    pub tilt_limited: bool,
    /// U1 was cut to its cap (counts as altitude saturation).
    pub thrust_capped: bool,
}

impl<T: Real> Default for Diagnostics<T> {
    fn default() -> Self {
        let zero = [T::zero(); 6];
        Self {
            tracking_error: zero,
            sliding_surface: zero,
            integral: zero,
            lyapunov_tracking: T::zero(),
            channels: [ChannelStatus::default(); 4],
            tilt_limited: false,
            thrust_capped: false,
        }
    }
}

impl<T: Real> Diagnostics<T> {
    /// Any channel's estimates and integral states frozen by saturation.
    pub fn frozen(&self) -> bool {
        self.channels.iter().any(|c| c.frozen)
    }
    /// Any estimate on a projection bound.
    pub fn on_bound(&self) -> bool {
        self.channels.iter().any(|c| c.on_bound)
    }
    /// Any channel inside its dead zone.
    pub fn in_dead_zone(&self) -> bool {
        self.channels.iter().any(|c| c.in_dead_zone)
    }
}
