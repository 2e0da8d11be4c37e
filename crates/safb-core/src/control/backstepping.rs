//! The four-channel adaptive backstepping controller.

use nalgebra::{Vector1, Vector2};

use super::channel::{ChannelCommand, ChannelLaw, Desired};
use super::gains::{ByChannel, Estimates, Gains, Setpoint};
use crate::error::{positive, Error};
use crate::real::to_f64;
use crate::state::{Input, State};
use crate::Channel;
use crate::Real;

/// The adaptive backstepping attitude-and-altitude controller.
///
/// [`AdaptiveBackstepping::paper`] builds the paper's law, sign-corrected
/// (MODEL.md §4, paper eqs. 9–10, 17–18, 25–26, 33–34):
///
/// ```text
/// U1 = ( φ̂9 − (z − z_d) − c8 ż ) / ( φ̂10 cφ cθ )
/// U2 = ( φ̂2 θ̇ Ωr − φ̂3 θ̇ ψ̇ − (φ − φ_d) − c2 φ̇ ) / φ̂1
/// U3 = ( φ̂5 φ̇ Ωr − φ̂6 φ̇ ψ̇ − (θ − θ_d) − c4 θ̇ ) / φ̂4
/// U4 = ( −φ̂8 φ̇ θ̇ − (ψ − ψ_d) − c6 ψ̇ ) / φ̂7
///
/// φ̂1' =  γ1 φ̇ U2     φ̂2' = −γ2 φ̇ θ̇ Ωr    φ̂3' = γ3 φ̇ θ̇ ψ̇
/// φ̂4' =  γ4 θ̇ U3     φ̂5' = −γ5 φ̇ θ̇ Ωr    φ̂6' = γ6 φ̇ θ̇ ψ̇
/// φ̂7' =  γ7 ψ̇ U4     φ̂8' =  γ8 φ̇ θ̇ ψ̇
/// φ̂9' = −γ9 ż        φ̂10' = γ10 ż cφ cθ U1
/// ```
///
/// i.e. a PD with unit position gain plus adaptive cancellation of the
/// coupling terms. Internally each channel is the general law of MODEL.md
/// §6.1 with c1 = kI = ks = 0.
///
/// # Degenerate input
/// [`command`](Self::command) returns an [`Error`] (and computes nothing)
/// when the state or Ωr is not finite, when an effectiveness estimate
/// φ̂1, φ̂4, φ̂7, φ̂10 is not finite and > 0, when cos φ cos θ is below
/// [`MIN_COS_TILT`](crate::MIN_COS_TILT), or when a
/// command overflows. It never returns NaN or Inf.
///
/// # Example: the controller in a loop, a mixer in between
/// ```
/// use safb_core::{AdaptiveBackstepping, Estimates, Gains, Quadrotor, Setpoint, State};
/// let quad = Quadrotor::<f64>::paper();
/// let dt = 1e-3;
/// let mut ctrl = AdaptiveBackstepping::paper(
///     Estimates::true_values(&quad), &Gains::paper_roll(), Setpoint::default(), dt)?;
/// let mut x = State::zeros();
/// x.attitude.x = 0.1; // φ(0) = 0.1 rad
/// let mut omega_r = 0.0;
/// for _ in 0..5000 {
///     let cmd = ctrl.command(&x, omega_r)?;        // U_k
///     let applied = quad.actuate(&cmd.input);       // clip at the rotors
///     ctrl.adapt(&cmd, &applied.input)?;            // φ̂_{k+1}
///     x = quad.step(&x, &applied.input, applied.omega_r, dt);
///     omega_r = applied.omega_r;
/// }
/// assert!(x.attitude.x.abs() < 0.01);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveBackstepping<T: Real> {
    roll: ChannelLaw<T, 2>,
    pitch: ChannelLaw<T, 2>,
    yaw: ChannelLaw<T, 1>,
    altitude: ChannelLaw<T, 1>,
    gains: Gains<T>,
    dt: T,
}

/// One tick's command, with what the adaptation needs to follow it.
///
/// Produced by [`AdaptiveBackstepping::command`], consumed by
/// [`AdaptiveBackstepping::adapt`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<T: Real> {
    /// U_k, the commanded inputs.
    pub input: Input<T>,
    cos_phi_cos_theta: T,
    roll: ChannelCommand<T, 2>,
    pitch: ChannelCommand<T, 2>,
    yaw: ChannelCommand<T, 1>,
    altitude: ChannelCommand<T, 1>,
}

impl<T: Real> AdaptiveBackstepping<T> {
    /// The paper's law with initial estimates, gains, constant set-points
    /// and the control period `dt` \[s\] (> 0). Validates everything once.
    pub fn paper(estimates: Estimates<T>, gains: &Gains<T>, setpoint: Setpoint<T>, dt: T) -> Result<Self, Error> {
        gains.validate()?;
        setpoint.validate()?;
        estimates.validate()?;
        positive("dt", dt)?;
        let (c, g, p) = (&gains.rate, ByChannel::split(gains.adaptation), ByChannel::split(estimates.values));
        Ok(Self {
            roll: ChannelLaw::paper(
                Channel::Roll,
                c.roll,
                g.roll.0,
                g.roll.1.into(),
                p.roll.0,
                p.roll.1.into(),
                setpoint.roll,
            ),
            pitch: ChannelLaw::paper(
                Channel::Pitch,
                c.pitch,
                g.pitch.0,
                g.pitch.1.into(),
                p.pitch.0,
                p.pitch.1.into(),
                setpoint.pitch,
            ),
            yaw: ChannelLaw::paper(Channel::Yaw, c.yaw, g.yaw.0, g.yaw.1.into(), p.yaw.0, p.yaw.1.into(), setpoint.yaw),
            altitude: ChannelLaw::paper(
                Channel::Altitude,
                c.altitude,
                g.altitude.0,
                g.altitude.1.into(),
                p.altitude.0,
                p.altitude.1.into(),
                setpoint.altitude,
            ),
            gains: *gains,
            dt,
        })
    }

    /// The control period dt \[s\].
    pub fn dt(&self) -> T {
        self.dt
    }

    /// The gains the controller was built with.
    pub fn gains(&self) -> &Gains<T> {
        &self.gains
    }

    /// The current estimates φ̂1…φ̂10.
    pub fn estimates(&self) -> Estimates<T> {
        let (r, p, y, a) = (&self.roll, &self.pitch, &self.yaw, &self.altitude);
        let values = ByChannel {
            roll: (r.b_hat, r.theta_hat.into()),
            pitch: (p.b_hat, p.theta_hat.into()),
            yaw: (y.b_hat, y.theta_hat.into()),
            altitude: (a.b_hat, a.theta_hat.into()),
        };
        Estimates { values: values.join() }
    }

    /// Replaces the estimates (validated as in [`Estimates::validate`]).
    pub fn set_estimates(&mut self, estimates: Estimates<T>) -> Result<(), Error> {
        estimates.validate()?;
        let p = ByChannel::split(estimates.values);
        self.roll.set_estimates(p.roll.0, p.roll.1.into());
        self.pitch.set_estimates(p.pitch.0, p.pitch.1.into());
        self.yaw.set_estimates(p.yaw.0, p.yaw.1.into());
        self.altitude.set_estimates(p.altitude.0, p.altitude.1.into());
        Ok(())
    }

    /// The constant set-points.
    pub fn setpoint(&self) -> Setpoint<T> {
        Setpoint {
            roll: self.roll.reference().value,
            pitch: self.pitch.reference().value,
            yaw: self.yaw.reference().value,
            altitude: self.altitude.reference().value,
        }
    }

    /// Replaces the set-points (each finite).
    pub fn set_setpoint(&mut self, setpoint: Setpoint<T>) -> Result<(), Error> {
        setpoint.validate()?;
        self.roll.set_reference(Desired::constant(setpoint.roll));
        self.pitch.set_reference(Desired::constant(setpoint.pitch));
        self.yaw.set_reference(Desired::constant(setpoint.yaw));
        self.altitude.set_reference(Desired::constant(setpoint.altitude));
        Ok(())
    }

    /// Step (2) of the tick (MODEL.md §4.1): U_k from the measured state
    /// x_k, the current estimates and the residual rotor speed Ωr_k \[rad/s\].
    /// Changes nothing; see [`adapt`](Self::adapt).
    #[inline(always)]
    pub fn command(&self, x: &State<T>, omega_r: T) -> Result<Command<T>, Error> {
        self.command_with(x, omega_r, crate::AttitudeTrig::cos_tilt_of(&x.attitude))
    }

    /// [`command`](Self::command) with cos φ · cos θ of x_k already computed
    /// (the closed loop shares the trigonometry with the first RK4 stage).
    ///
    /// The arithmetic runs unchecked and every guard is folded into one flag
    /// (one branch on the hot path); only when it fails does
    /// [`diagnose`](Self::diagnose) name the first guard that failed.
    #[inline(always)]
    pub(crate) fn command_with(&self, x: &State<T>, omega_r: T, cos_phi_cos_theta: T) -> Result<Command<T>, Error> {
        self.command_checking(x, omega_r, cos_phi_cos_theta, true)
    }

    /// [`command_with`](Self::command_with), checking the measurement only
    /// when `check_measurement` (a [`Finite`](crate::Finite) one is known good).
    #[inline(always)]
    fn command_checking(
        &self,
        x: &State<T>,
        omega_r: T,
        cos_phi_cos_theta: T,
        check_measurement: bool,
    ) -> Result<Command<T>, Error> {
        let (phi, theta, psi) = (x.attitude.x, x.attitude.y, x.attitude.z);
        let (phi_dot, theta_dot, psi_dot) = (x.rates.x, x.rates.y, x.rates.z);
        let one = T::one();
        let roll = self.roll.law(phi, phi_dot, Vector2::new(-theta_dot * omega_r, theta_dot * psi_dot), one);
        let pitch = self.pitch.law(theta, theta_dot, Vector2::new(-phi_dot * omega_r, phi_dot * psi_dot), one);
        let yaw = self.yaw.law(psi, psi_dot, Vector1::new(phi_dot * theta_dot), one);
        let altitude = self.altitude.law(x.position.z, x.velocity.z, Vector1::new(-one), cos_phi_cos_theta);
        let u = [roll.u, pitch.u, yaw.u, altitude.u];
        let measured = !check_measurement || crate::Finite::holds(x, omega_r);
        let ok = measured
            & crate::error::tilt_ok(cos_phi_cos_theta)
            & self.roll.usable(roll.u)
            & self.pitch.usable(pitch.u)
            & self.yaw.usable(yaw.u)
            & self.altitude.usable(altitude.u);
        if !ok {
            return Err(self.diagnose(x, omega_r, cos_phi_cos_theta, u));
        }
        Ok(Command {
            input: Input { thrust: altitude.u, roll_force: roll.u, pitch_force: pitch.u, yaw_moment: yaw.u },
            cos_phi_cos_theta,
            roll,
            pitch,
            yaw,
            altitude,
        })
    }

    /// The first failed guard of a command, in the order the law meets them:
    /// the measurement, Ωr, the thrust axis, then each channel's
    /// effectiveness estimate and command `u` (roll, pitch, yaw, altitude:
    /// the thrust).
    #[cold]
    #[inline(never)]
    fn diagnose(&self, x: &State<T>, omega_r: T, cos_phi_cos_theta: T, u: [T; 4]) -> Error {
        let first_failure = || -> Result<(), Error> {
            crate::Finite::check(x, omega_r)?;
            if !crate::error::tilt_ok(cos_phi_cos_theta) {
                return Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta: to_f64(cos_phi_cos_theta) });
            }
            let [roll, pitch, yaw, altitude] = u;
            self.roll.check(roll)?;
            self.pitch.check(pitch)?;
            self.yaw.check(yaw)?;
            self.altitude.check(altitude)
        };
        // Called only when a guard failed; the fallback is never reached.
        first_failure().err().unwrap_or(Error::NonFiniteCommand { channel: Channel::Altitude })
    }

    /// Step (4) of the tick: advances φ̂ (and the integral states) by forward
    /// Euler over dt (compensated sums, so that steps below an ulp of the
    /// estimate still count in f32), with the errors and regressors of `cmd` and the inputs
    /// `applied` that the plant really gets (Ū_k; pass `cmd.input` when
    /// nothing clips). Refuses a non-finite `applied`, changing nothing.
    #[inline(always)]
    pub fn adapt(&mut self, cmd: &Command<T>, applied: &Input<T>) -> Result<(), Error> {
        if !applied.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "applied input" });
        }
        self.adapt_finite(cmd, applied)
    }

    /// The four channels' steps, committed together only when every value
    /// they leave is finite; otherwise nothing changes and the first
    /// channel that overflowed is named.
    #[inline(always)]
    fn adapt_finite(&mut self, cmd: &Command<T>, applied: &Input<T>) -> Result<(), Error> {
        let dt = self.dt;
        let next = (
            self.roll.stepped(&cmd.roll, applied.roll_force, dt, false),
            self.pitch.stepped(&cmd.pitch, applied.pitch_force, dt, false),
            self.yaw.stepped(&cmd.yaw, applied.yaw_moment, dt, false),
            self.altitude.stepped(&cmd.altitude, cmd.cos_phi_cos_theta * applied.thrust, dt, false),
        );
        let sum = next.0.sum() + next.1.sum() + next.2.sum() + next.3.sum();
        if !sum.is_finite() {
            let finite = [next.0.is_finite(), next.1.is_finite(), next.2.is_finite(), next.3.is_finite()];
            if finite != [true; 4] {
                return Err(Error::NonFiniteEstimate { channel: Channel::first_without(finite) });
            }
        }
        self.roll.commit(&next.0);
        self.pitch.commit(&next.1);
        self.yaw.commit(&next.2);
        self.altitude.commit(&next.3);
        Ok(())
    }

    /// [`command`](Self::command) then [`adapt`](Self::adapt) on the
    /// commanded U (no mixer in between). Returns U_k.
    #[inline]
    pub fn update(&mut self, x: &State<T>, omega_r: T) -> Result<Input<T>, Error> {
        let cmd = self.command(x, omega_r)?;
        // A command is finite by construction: no second check of it.
        self.adapt_finite(&cmd, &cmd.input)?;
        Ok(cmd.input)
    }

    /// Each channel's Lyapunov value (roll, pitch, yaw, altitude), MODEL.md §4:
    /// `V = ½e² + ½q̇² + Σ φ̃k²/(2γk)` with φ̃ = φ − φ̂ against the `truth`
    /// (a term with γk = 0 is constant and left out). Along the closed loop
    /// with constant set-points, V̇ = −c q̇² ≤ 0.
    pub fn lyapunov(&self, x: &State<T>, truth: &Estimates<T>) -> [T; 4] {
        let p = ByChannel::split(truth.values);
        [
            self.roll.lyapunov(x.attitude.x, x.rates.x, p.roll.0, &p.roll.1.into()),
            self.pitch.lyapunov(x.attitude.y, x.rates.y, p.pitch.0, &p.pitch.1.into()),
            self.yaw.lyapunov(x.attitude.z, x.rates.z, p.yaw.0, &p.yaw.1.into()),
            self.altitude.lyapunov(x.position.z, x.velocity.z, p.altitude.0, &p.altitude.1.into()),
        ]
    }
}

impl<T: Real> super::Controller<T> for AdaptiveBackstepping<T> {
    type Command = Command<T>;
    type Estimates = Estimates<T>;

    fn estimate_names(&self) -> &'static [&'static str] {
        &Estimates::<T>::NAMES
    }

    fn dt(&self) -> T {
        self.dt
    }

    /// The paper's law has no time-varying part: t is not used.
    #[inline(always)]
    fn command(&mut self, _t: T, x: &State<T>, omega_r: T) -> Result<Command<T>, Error> {
        AdaptiveBackstepping::command(self, x, omega_r)
    }

    #[inline(always)]
    fn command_with_cos_tilt(
        &mut self,
        _t: T,
        x: &State<T>,
        omega_r: T,
        cos_phi_cos_theta: T,
    ) -> Result<Command<T>, Error> {
        self.command_with(x, omega_r, cos_phi_cos_theta)
    }

    #[inline(always)]
    fn command_finite(&mut self, _t: T, x: crate::Finite<'_, T>, cos_phi_cos_theta: T) -> Result<Command<T>, Error> {
        self.command_checking(x.state(), x.omega_r(), cos_phi_cos_theta, false)
    }

    fn input(cmd: &Command<T>) -> Input<T> {
        cmd.input
    }

    /// The constant set-points (φ_d, θ_d, ψ_d) ([`setpoint`](Self::setpoint)).
    fn attitude_setpoint(&self, _cmd: &Command<T>) -> Option<nalgebra::Vector3<T>> {
        let s = self.setpoint();
        Some(nalgebra::Vector3::new(s.roll, s.pitch, s.yaw))
    }

    /// The paper's law adapts through saturation (on the applied input):
    /// `saturation` is not used.
    #[inline(always)]
    fn adapt(&mut self, cmd: &Command<T>, applied: &Input<T>, _saturation: &super::Saturation) -> Result<(), Error> {
        AdaptiveBackstepping::adapt(self, cmd, applied)
    }

    fn estimates(&self) -> Estimates<T> {
        AdaptiveBackstepping::estimates(self)
    }

    fn diagnostics(&self) -> super::Diagnostics<T> {
        let chans = [self.roll.status(), self.pitch.status(), self.yaw.status(), self.altitude.status()];
        let xi = [self.roll.xi, self.pitch.xi, self.yaw.xi, self.altitude.xi, T::zero(), T::zero()];
        super::Diagnostics { integral: xi, channels: chans, ..Default::default() }
    }
}
