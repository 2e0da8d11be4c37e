//! The baseline of MODEL.md §7: a PX4-style cascaded PID, with nominal
//! parameters only and no model cancellation.

use nalgebra::Vector3;

use super::filters::LowPass;
use super::{ChannelStatus, Controller, Diagnostics, Saturation};
use crate::error::{non_negative, positive, Error};
use crate::kinematics::{AttitudeKinematics, EulerKinematics};
use crate::params::Params;
use crate::real::{all_finite, lit, to_f64};
use crate::reference::{Reference, ReferencePoint};
use crate::state::{Input, State};
use crate::Real;

/// Everything the cascade is tuned by; [`Default`] is MODEL.md §7 (PX4's
/// defaults where §7 quotes them). Per-axis arrays are (x, y, z) for the
/// position and velocity loops and (roll, pitch, yaw) for the attitude and
/// rate loops.
///
/// ```
/// let g = safb_core::PidGains::<f64>::default();
/// assert_eq!(g.attitude_p, [6.5, 6.5, 2.8]);
/// assert!((g.tilt_max.to_degrees() - 45.0).abs() < 1e-12);
/// assert!(g.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct PidGains<T> {
    /// Position P per axis \[1/s\]: 1, 1, 1.
    pub position_p: [T; 3],
    /// Horizontal speed limit of the velocity set-point \[m/s\]: 5.
    pub speed_limit_horizontal: T,
    /// Upward speed limit \[m/s\]: 3.
    pub speed_limit_up: T,
    /// Downward speed limit \[m/s\]: 1.5.
    pub speed_limit_down: T,
    /// Velocity P per axis \[1/s\]: 2.5, 2.5, 4.
    pub velocity_p: [T; 3],
    /// Velocity I per axis \[1/s²\]: 0.8, 0.8, 2.
    pub velocity_i: [T; 3],
    /// Velocity D per axis (on the measured acceleration) \[–\]: 0, 0, 0.
    pub velocity_d: [T; 3],
    /// Cut-off of the low-pass on the measured acceleration the velocity D
    /// acts on \[Hz\] (0: none): 5.
    pub velocity_derivative_cutoff: T,
    /// |z velocity integrator| ≤ this × g \[–\]: 1.
    pub vertical_integral_limit: T,
    /// The tilt limit of the thrust vector \[rad\]: 45°.
    pub tilt_max: T,
    /// The vertical thrust F_z ≥ this × m g \[–\]: 0.1.
    pub thrust_min: T,
    /// The thrust |F| ≤ this × m g \[–\]: 2 (thrust-to-weight 2).
    pub thrust_max: T,
    /// Attitude P (roll, pitch, yaw) \[1/s\]: 6.5, 6.5, 2.8.
    pub attitude_p: [T; 3],
    /// Body-rate set-point limits (roll, pitch, yaw) \[rad/s\]: 220, 220, 200 °/s.
    pub rate_limit: [T; 3],
    /// Rate P \[1/s\]: 25, 25, 10.
    pub rate_p: [T; 3],
    /// Rate I \[1/s²\]: 33, 33, 5.
    pub rate_i: [T; 3],
    /// Rate D on the measured rate \[s\]: 0.02, 0.02, 0.
    pub rate_d: [T; 3],
    /// Cut-off of the low-pass on the measured rate the D term
    /// differentiates \[Hz\] (0: none): 30.
    pub rate_derivative_cutoff: T,
    /// |rate integrator| ≤ this \[rad/s²\]: 30, 30, 5.
    pub rate_integral_limit: [T; 3],
}

impl<T: Real> Default for PidGains<T> {
    fn default() -> Self {
        let three = |a: f64, b: f64, c: f64| [lit(a), lit(b), lit(c)];
        Self {
            position_p: three(1.0, 1.0, 1.0),
            speed_limit_horizontal: lit(5.0),
            speed_limit_up: lit(3.0),
            speed_limit_down: lit(1.5),
            velocity_p: three(2.5, 2.5, 4.0),
            velocity_i: three(0.8, 0.8, 2.0),
            velocity_d: three(0.0, 0.0, 0.0),
            velocity_derivative_cutoff: lit(5.0),
            vertical_integral_limit: lit(1.0),
            tilt_max: lit(45f64.to_radians()),
            thrust_min: lit(0.1),
            thrust_max: lit(crate::params::DEFAULT_THRUST_TO_WEIGHT),
            attitude_p: three(6.5, 6.5, 2.8),
            rate_limit: three(220f64.to_radians(), 220f64.to_radians(), 200f64.to_radians()),
            rate_p: three(25.0, 25.0, 10.0),
            rate_i: three(33.0, 33.0, 5.0),
            rate_d: three(0.02, 0.02, 0.0),
            rate_derivative_cutoff: lit(30.0),
            rate_integral_limit: three(30.0, 30.0, 5.0),
        }
    }
}

/// Each of three values ≥ 0 (or > 0 when `strict`), named per axis.
fn axes<T: Real>(values: &[T; 3], names: [&'static str; 3], strict: bool) -> Result<(), Error> {
    for (&v, name) in values.iter().zip(names) {
        if strict {
            positive(name, v)?;
        } else {
            non_negative(name, v)?;
        }
    }
    Ok(())
}

impl<T: Real> PidGains<T> {
    /// Every value finite and in its range; the error names the field (and
    /// axis: `"rate_p.roll"`, `"velocity_i.z"`, `"tilt_max"`).
    pub fn validate(&self) -> Result<(), Error> {
        axes(&self.position_p, ["position_p.x", "position_p.y", "position_p.z"], false)?;
        positive("speed_limit_horizontal", self.speed_limit_horizontal)?;
        positive("speed_limit_up", self.speed_limit_up)?;
        positive("speed_limit_down", self.speed_limit_down)?;
        axes(&self.velocity_p, ["velocity_p.x", "velocity_p.y", "velocity_p.z"], false)?;
        axes(&self.velocity_i, ["velocity_i.x", "velocity_i.y", "velocity_i.z"], false)?;
        axes(&self.velocity_d, ["velocity_d.x", "velocity_d.y", "velocity_d.z"], false)?;
        non_negative("velocity_derivative_cutoff", self.velocity_derivative_cutoff)?;
        non_negative("vertical_integral_limit", self.vertical_integral_limit)?;
        let range = |name: &'static str, x: T, requirement: &'static str, ok: bool| {
            if x.is_finite() && ok {
                Ok(())
            } else {
                Err(Error::InvalidParameter { name, value: to_f64(x), requirement })
            }
        };
        let (zero, one) = (T::zero(), T::one());
        let tilt = self.tilt_max;
        range("tilt_max", tilt, "in (0, pi/2) rad", tilt > zero && tilt < T::frac_pi_2())?;
        let lo = self.thrust_min;
        range("thrust_min", lo, "in [0, 1)", lo >= zero && lo < one)?;
        let hi = self.thrust_max;
        range("thrust_max", hi, "> 1 (at or below 1 the vehicle cannot hover)", hi > one)?;
        axes(&self.attitude_p, ["attitude_p.roll", "attitude_p.pitch", "attitude_p.yaw"], false)?;
        axes(&self.rate_limit, ["rate_limit.roll", "rate_limit.pitch", "rate_limit.yaw"], true)?;
        axes(&self.rate_p, ["rate_p.roll", "rate_p.pitch", "rate_p.yaw"], false)?;
        axes(&self.rate_i, ["rate_i.roll", "rate_i.pitch", "rate_i.yaw"], false)?;
        axes(&self.rate_d, ["rate_d.roll", "rate_d.pitch", "rate_d.yaw"], false)?;
        non_negative("rate_derivative_cutoff", self.rate_derivative_cutoff)?;
        axes(
            &self.rate_integral_limit,
            ["rate_integral_limit.roll", "rate_integral_limit.pitch", "rate_integral_limit.yaw"],
            false,
        )?;
        Ok(())
    }
}

/// One tick's command of the cascade, with what its integrators need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidCommand<T: Real> {
    /// U_k, the commanded inputs.
    pub input: Input<T>,
    /// The horizontal thrust was cut to the tilt limit.
    pub tilt_limited: bool,
    /// The thrust was cut: F_z at one of its bounds, or the horizontal
    /// thrust cut to what the maximum thrust leaves.
    pub thrust_capped: bool,
    /// The rate integrators' increments I·e_ω·dt (roll, pitch, yaw) \[rad/s²\].
    rate_increment: [T; 3],
    /// The velocity integrators' increments (x, y, z) after anti-windup \[m/s²\].
    velocity_increment: [T; 3],
    /// φ − φ_d, θ − θ_d, ψ − ψ_d (wrapped) \[rad\], z − z_d, x − x_d, y − y_d \[m\].
    tracking_error: [T; 6],
    /// ω − ω_sp (roll, pitch, yaw) \[rad/s\], v − v_sp (z, x, y) \[m/s\].
    rate_error: [T; 6],
    /// L \[m\], the nominal roll lever.
    roll_lever: T,
    /// φ_d, θ_d, ψ_d \[rad\].
    attitude_setpoint: [T; 3],
    /// ω_sp \[rad/s\], after the rate limits.
    rate_setpoint: [T; 3],
    /// α, the rate loop's angular-acceleration demand \[rad/s²\].
    angular_acceleration: [T; 3],
}

/// What an autopilot reads off a tick's command, as on
/// [`TrackingCommand`](crate::TrackingCommand): the wrench with the nominal
/// roll lever ([`Input::wrench`]), the attitude set-point of the thrust
/// vector, the rate loop's set-point ω_sp and its angular-acceleration
/// demand α. On [`AttitudeKinematics::SmallRate`] (the paper's plant) ω_sp
/// and α are Euler-angle rates and accelerations, on `BodyRates` body ones.
impl<T: Real> PidCommand<T> {
    /// (T \[N\], τx, τy, τz \[N·m\]).
    #[must_use]
    pub fn wrench(&self) -> nalgebra::Vector4<T> {
        self.input.wrench(self.roll_lever)
    }

    /// U1 = |F|, the collective thrust \[N\].
    #[must_use]
    pub fn collective_thrust(&self) -> T {
        self.input.thrust
    }

    /// (φ_d, θ_d, ψ_d) \[rad\], Z-Y-X.
    #[must_use]
    pub fn attitude_setpoint(&self) -> Vector3<T> {
        Vector3::from(self.attitude_setpoint)
    }

    /// The attitude set-point as the unit quaternion of Rz(ψ_d)·Ry(θ_d)·Rx(φ_d).
    #[must_use]
    pub fn attitude_setpoint_quaternion(&self) -> nalgebra::UnitQuaternion<T> {
        nalgebra::UnitQuaternion::new_unchecked(crate::quaternion_of_euler(&self.attitude_setpoint()))
    }

    /// ω_sp \[rad/s\], the limited rate set-point.
    #[must_use]
    pub fn body_rate_setpoint(&self) -> Vector3<T> {
        Vector3::from(self.rate_setpoint)
    }

    /// α \[rad/s²\], the rate loop's demand (U2 = Ix α_x / L, …).
    #[must_use]
    pub fn body_acceleration_setpoint(&self) -> Vector3<T> {
        Vector3::from(self.angular_acceleration)
    }
}

/// The PX4-style cascade of MODEL.md §7 on a reference `R`: nominal
/// parameters only, no adaptation, no model cancellation.
///
/// ```text
/// position    v_sp = Kp_p (p_d − p) + ṗ_d, then |v_sp,xy| ≤ 5, v_sp,z ∈ [−1.5, 3] m/s
/// velocity    e_v = v_sp − v
///             a_sp = Kp_v e_v + i_v − Kd_v · LP₅Hz(v̇) + p̈_d
/// thrust      F = m (a_sp + g ẑ)      (nominal m; vertical first:)
///             F_z ∈ [thrust_min, thrust_max]·m g
///             |F_xy| ≤ min(F_z tan(tilt_max), √((thrust_max m g)² − F_z²))
///             θ_d = atan2(Fx cψd + Fy sψd, Fz)      φ_d = asin((Fx sψd − Fy cψd) / |F|)
///             U1 = |F|                                (PX4: collective thrust along body z)
/// attitude    ω_sp = K_att (η_d − η) (+ ψ̇_d on yaw), ψ error wrapped to (−π, π],
///             |ω_sp| ≤ (220, 220, 200) °/s
/// rates       e_ω = ω_sp − ω
///             α = P e_ω + i_ω − D · d/dt LP₃₀Hz(ω)
/// torques     U2 = Ix α_x / L      U3 = Iy α_y / L      U4 = Iz α_z        (nominal Ix, Iy, Iz, L)
/// ```
///
/// Integrators (advanced in [`adapt`](Controller::adapt)):
///
/// ```text
/// x, y   i_v += Ki (e_v − (2/Kp_v)(a_sp − a_produced)) dt    back-calculation, only while
///        |a_sp,xy| > |a_produced,xy|, a_produced = F_xy(limited)/m      (PX4's rule)
/// z      i_z += Ki e_z dt unless F_z sits on its upper bound with e_z ≥ 0 or on its lower bound
///        with e_z ≤ 0 (conditional integration); |i_z| ≤ vertical_integral_limit·g
/// rates  i_ω += I e_ω dt, |i_ω| ≤ (30, 30, 5) rad/s², frozen in the direction of saturation
/// ```
///
/// **Saturation rule.** A rate integrator's increment is dropped when the
/// mixer saturated that axis (rotors 2 or 4 clipped for roll, 1 or 3 for
/// pitch, any rotor for yaw: [`Saturation`]) *and* the increment points the
/// way the mixer fell short: `increment · (U_commanded − Ū_applied) > 0`
/// on that axis's input (U2, U3, U4). Increments that unwind the integrator
/// (or an axis whose input was delivered in full) still integrate.
///
/// The body rates are the Euler-angle rates in this model (MODEL.md §1),
/// so the attitude P acts on Euler-angle errors.
///
/// # Example: hover at 1 m
/// ```
/// use safb_core::{ClosedLoop, Hold, Params, Pid, PidGains, Quadrotor, State};
/// use nalgebra::Vector3;
/// let nominal = Params::<f64>::paper();
/// let plant = Quadrotor::new(nominal.with_thrust_to_weight(2.0))?;
/// let target = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0)?;
/// let ctrl = Pid::new(nominal, PidGains::default(), target, 1e-3)?;
/// let mut x0 = State::zeros();
/// x0.position.z = 1.0;
/// let mut sim = ClosedLoop::new(plant, ctrl, x0)?;
/// for _ in 0..2_000 {
///     sim.tick()?;
/// }
/// assert!((sim.state().position - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-6);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pid<T: Real, R> {
    gains: PidGains<T>,
    nominal: Params<T>,
    reference: R,
    dt: T,
    /// tan(tilt_max).
    tan_tilt: T,
    /// m g \[N\] (nominal).
    weight: T,
    velocity_lowpass: LowPass<T>,
    rate_lowpass: LowPass<T>,
    /// i_v (x, y, z) \[m/s²\].
    velocity_integral: [T; 3],
    /// i_ω (roll, pitch, yaw) \[rad/s²\].
    rate_integral: [T; 3],
    /// The last measured velocity and the low-passed acceleration.
    last_velocity: Vector3<T>,
    acceleration_filtered: Vector3<T>,
    /// The low-passed measured rate.
    rate_filtered: Vector3<T>,
    started: bool,
    /// The unshaped reference position of the last command, and its t.
    last_target: Option<(T, Vector3<T>)>,
    diagnostics: Diagnostics<T>,
    /// Small-rate (the paper's plant) or body-rate (a rigid body) measurement.
    kinematics: AttitudeKinematics,
}

/// x wrapped to (−π, π].
#[inline]
fn wrap_angle<T: Real>(x: T) -> T {
    let (s, c) = x.sin_and_cos();
    s.atan2(c)
}

/// x clamped to [−limit, limit] (limit ≥ 0).
#[inline]
fn symmetric_clamp<T: Real>(x: T, limit: T) -> T {
    x.max(-limit).min(limit)
}

impl<T: Real, R: Reference<T>> Pid<T, R> {
    /// The cascade for a vehicle with `nominal` parameters (what the
    /// controller believes), tuned by `gains`, following `reference`, at
    /// period `dt` \[s\]. Validates everything once.
    pub fn new(nominal: Params<T>, gains: PidGains<T>, reference: R, dt: T) -> Result<Self, Error> {
        nominal.validate()?;
        gains.validate()?;
        positive("dt", dt)?;
        let (sin_tilt, cos_tilt) = gains.tilt_max.sin_and_cos();
        Ok(Self {
            gains,
            nominal,
            reference,
            dt,
            tan_tilt: sin_tilt / cos_tilt,
            weight: nominal.mass * nominal.gravity,
            velocity_lowpass: LowPass::new(gains.velocity_derivative_cutoff, dt),
            rate_lowpass: LowPass::new(gains.rate_derivative_cutoff, dt),
            velocity_integral: [T::zero(); 3],
            rate_integral: [T::zero(); 3],
            last_velocity: Vector3::zeros(),
            acceleration_filtered: Vector3::zeros(),
            rate_filtered: Vector3::zeros(),
            started: false,
            last_target: None,
            diagnostics: Diagnostics::default(),
            kinematics: AttitudeKinematics::SmallRate,
        })
    }

    /// The cascade on `kinematics`: [`AttitudeKinematics::SmallRate`]
    /// (the default: the measured rates are the body rates, as on the
    /// paper's plant) or [`AttitudeKinematics::BodyRates`] (a rigid body:
    /// the 12-state's Euler-angle rates become body rates ω = W(η)⁻¹ η̇ and
    /// the attitude P's Euler-rate demand a body-rate demand, MODEL.md §9.3).
    #[must_use]
    pub fn with_kinematics(mut self, kinematics: AttitudeKinematics) -> Self {
        self.kinematics = kinematics;
        self
    }

    /// The attitude kinematics the cascade runs on.
    pub fn kinematics(&self) -> AttitudeKinematics {
        self.kinematics
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains<T> {
        &self.gains
    }

    /// The nominal parameters the cascade was built for.
    pub fn nominal(&self) -> &Params<T> {
        &self.nominal
    }

    /// The reference.
    pub fn reference(&self) -> &R {
        &self.reference
    }

    /// The velocity integrators i_v (x, y, z) \[m/s²\].
    pub fn velocity_integral(&self) -> [T; 3] {
        self.velocity_integral
    }

    /// The rate integrators i_ω (roll, pitch, yaw) \[rad/s²\].
    pub fn rate_integral(&self) -> [T; 3] {
        self.rate_integral
    }

    /// [`Tracking::command_to`](crate::Tracking::command_to) for the
    /// cascade, as documented there: U_k tracking `point` for this tick in
    /// place of the cascade's own reference (Ωr unused; a jump of the point
    /// bounded by the speed and tilt limits).
    pub fn command_to(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        point: &ReferencePoint<T>,
    ) -> Result<PidCommand<T>, Error> {
        self.command_with(t, x, omega_r, Some(point), None)
    }

    fn tick_command(&mut self, t: T, x: &State<T>, omega_r: T) -> Result<PidCommand<T>, Error> {
        self.command_with(t, x, omega_r, None, None)
    }

    /// The cascade's tick on `point` (else the reference). Atomic: the
    /// inputs are checked first, the filters computed into locals and
    /// committed with the command (only the reference's own `next` runs
    /// before an overflow could be found), with W(η) of x's attitude if
    /// built already.
    #[inline(always)]
    fn command_with(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        point: Option<&ReferencePoint<T>>,
        kinematics: Option<&EulerKinematics<T>>,
    ) -> Result<PidCommand<T>, Error> {
        let (a, p, v) = (&x.attitude, &x.position, &x.velocity);
        if !crate::Finite::holds(x, omega_r) {
            return Err(crate::Finite::check(x, omega_r)
                .err()
                .unwrap_or(Error::NonFiniteMeasurement { name: "omega_r" }));
        }
        if let Some(point) = point {
            point.validate()?;
        }
        let (cos_phi, cos_theta) = if let Some(k) = kinematics {
            (k.trig.cos_phi, k.trig.cos_theta)
        } else {
            let (_, [cos_phi, cos_theta]) = T::sin_and_cos_lanes([a.x, a.y]);
            (cos_phi, cos_theta)
        };
        if !crate::error::tilt_ok(cos_phi * cos_theta) {
            return Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta: crate::real::to_f64(cos_phi * cos_theta) });
        }
        // The gyro's body rates ω: the Euler-angle rates themselves on the
        // paper's plant, ω = W(η)⁻¹ η̇ on a rigid body (MODEL.md §9.3).
        let body = match self.kinematics {
            AttitudeKinematics::SmallRate => None,
            AttitudeKinematics::BodyRates => Some(match kinematics {
                Some(k) => *k,
                None => EulerKinematics::of(a)?,
            }),
        };
        let measured_rates = match &body {
            Some(k) => k.body_rates(&x.rates),
            None => x.rates,
        };
        let w = &measured_rates;
        let dt = self.dt;
        let (last_velocity, acceleration_filtered, rate_filtered) = if self.started {
            (self.last_velocity, self.acceleration_filtered, self.rate_filtered)
        } else {
            (*v, Vector3::zeros(), *w)
        };
        let (r, target): (ReferencePoint<T>, _) = if let Some(point) = point {
            (*point, point.position)
        } else {
            if !self.started {
                self.reference.start(x.position, x.attitude.z);
            }
            self.reference.next_with_target(t, dt)
        };
        let g = &self.gains;
        let (zero, one) = (T::zero(), T::one());

        // Position P with velocity feed-forward, then the speed limits.
        let mut v_sp = Vector3::new(
            g.position_p[0] * (r.position.x - p.x) + r.velocity.x,
            g.position_p[1] * (r.position.y - p.y) + r.velocity.y,
            g.position_p[2] * (r.position.z - p.z) + r.velocity.z,
        );
        let speed_xy = (v_sp.x * v_sp.x + v_sp.y * v_sp.y).sqrt();
        if speed_xy > g.speed_limit_horizontal {
            let scale = g.speed_limit_horizontal / speed_xy;
            v_sp.x *= scale;
            v_sp.y *= scale;
        }
        v_sp.z = v_sp.z.max(-g.speed_limit_down).min(g.speed_limit_up);

        // Velocity PID with acceleration feed-forward; D on the measured
        // acceleration (finite difference of v, low-passed).
        let acceleration_raw = (v - last_velocity) / dt;
        let lp = self.velocity_lowpass;
        let af = &acceleration_filtered;
        let accel_filtered = Vector3::new(
            lp.step(af.x, acceleration_raw.x),
            lp.step(af.y, acceleration_raw.y),
            lp.step(af.z, acceleration_raw.z),
        );
        let e_v = v_sp - v;
        let [ix, iy, iz] = self.velocity_integral;
        let a_sp = Vector3::new(
            g.velocity_p[0] * e_v.x + ix - g.velocity_d[0] * accel_filtered.x + r.acceleration.x,
            g.velocity_p[1] * e_v.y + iy - g.velocity_d[1] * accel_filtered.y + r.acceleration.y,
            g.velocity_p[2] * e_v.z + iz - g.velocity_d[2] * accel_filtered.z + r.acceleration.z,
        );

        // Thrust vector, vertical first (nominal mass).
        let m = self.nominal.mass;
        let (f_min, f_max) = (g.thrust_min * self.weight, g.thrust_max * self.weight);
        let fz_wanted = m * (a_sp.z + self.nominal.gravity);
        let fz = fz_wanted.max(f_min).min(f_max);
        let (fz_at_max, fz_at_min) = (fz_wanted >= f_max, fz_wanted <= f_min);
        let mut thrust_capped = fz_at_max | fz_at_min;
        let (mut f_x, mut f_y) = (m * a_sp.x, m * a_sp.y);
        let horizontal = (f_x * f_x + f_y * f_y).sqrt();
        let by_tilt = fz * self.tan_tilt;
        let by_thrust = (f_max * f_max - fz * fz).max(zero).sqrt();
        let allowed = by_tilt.min(by_thrust);
        let mut tilt_limited = false;
        if horizontal > allowed {
            let scale = if horizontal > zero { allowed / horizontal } else { zero };
            f_x *= scale;
            f_y *= scale;
            tilt_limited = by_tilt <= by_thrust;
            thrust_capped |= by_thrust < by_tilt;
        }
        let norm = (f_x * f_x + f_y * f_y + fz * fz).sqrt();
        let (sin_psi, cos_psi) = r.yaw.sin_and_cos();
        let theta_d = (f_x * cos_psi + f_y * sin_psi).atan2(fz);
        let phi_d = if norm > zero { ((f_x * sin_psi - f_y * cos_psi) / norm).max(-one).min(one).asin() } else { zero };

        // Velocity integrators' increments: back-calculation in x, y
        // (PX4's tracking anti-windup, gain 2/Kp), conditional in z.
        let (a_prod_x, a_prod_y) = (f_x / m, f_y / m);
        let mut e_int = e_v;
        if a_sp.x * a_sp.x + a_sp.y * a_sp.y > a_prod_x * a_prod_x + a_prod_y * a_prod_y {
            let arw = |kp: T| if kp > zero { lit::<T>(2.0) / kp } else { zero };
            e_int.x -= arw(g.velocity_p[0]) * (a_sp.x - a_prod_x);
            e_int.y -= arw(g.velocity_p[1]) * (a_sp.y - a_prod_y);
        }
        if (fz_at_max && e_v.z >= zero) || (fz_at_min && e_v.z <= zero) {
            e_int.z = zero;
        }
        let velocity_increment =
            [g.velocity_i[0] * e_int.x * dt, g.velocity_i[1] * e_int.y * dt, g.velocity_i[2] * e_int.z * dt];

        // Attitude P → limited body-rate set-points.
        let e_att = [phi_d - a.x, theta_d - a.y, wrap_angle(r.yaw - a.z)];
        let [lr, lp_, ly] = g.rate_limit;
        let euler_rate_sp = Vector3::new(
            g.attitude_p[0] * e_att[0],
            g.attitude_p[1] * e_att[1],
            g.attitude_p[2] * e_att[2] + r.yaw_rate,
        );
        // On a rigid body the Euler-rate demand becomes a body-rate demand through W⁻¹.
        let body_rate_sp = match &body {
            Some(k) => k.body_rates(&euler_rate_sp),
            None => euler_rate_sp,
        };
        let rate_sp = [
            symmetric_clamp(body_rate_sp.x, lr),
            symmetric_clamp(body_rate_sp.y, lp_),
            symmetric_clamp(body_rate_sp.z, ly),
        ];

        // Rate PID; D on the derivative of the low-passed measured rate.
        let rl = self.rate_lowpass;
        let rf = rate_filtered;
        let rate_filtered = Vector3::new(rl.step(rf.x, w.x), rl.step(rf.y, w.y), rl.step(rf.z, w.z));
        let rate_dot = (rate_filtered - rf) / dt;
        let e_w = [rate_sp[0] - w.x, rate_sp[1] - w.y, rate_sp[2] - w.z];
        let [i_roll, i_pitch, i_yaw] = self.rate_integral;
        let alpha = [
            g.rate_p[0] * e_w[0] + i_roll - g.rate_d[0] * rate_dot.x,
            g.rate_p[1] * e_w[1] + i_pitch - g.rate_d[1] * rate_dot.y,
            g.rate_p[2] * e_w[2] + i_yaw - g.rate_d[2] * rate_dot.z,
        ];
        let rate_increment = [g.rate_i[0] * e_w[0] * dt, g.rate_i[1] * e_w[1] * dt, g.rate_i[2] * e_w[2] * dt];

        // Angular accelerations × nominal inertia (L > 0 validated).
        let n = &self.nominal;
        let input = Input {
            thrust: norm,
            roll_force: n.inertia_x * alpha[0] / n.arm_length,
            pitch_force: n.inertia_y * alpha[1] / n.arm_length,
            yaw_moment: n.inertia_z * alpha[2],
        };
        if !input.is_finite() {
            return Err(Error::NonFiniteCommand { channel: crate::Channel::Altitude });
        }
        // Known good: commit.
        self.started = true;
        self.last_velocity = *v;
        self.acceleration_filtered = accel_filtered;
        self.rate_filtered = rate_filtered;
        self.last_target = Some((t, target));
        Ok(PidCommand {
            input,
            tilt_limited,
            thrust_capped,
            roll_lever: n.arm_length,
            attitude_setpoint: [phi_d, theta_d, r.yaw],
            rate_setpoint: rate_sp,
            angular_acceleration: alpha,
            rate_increment,
            velocity_increment,
            tracking_error: [
                -e_att[0],
                -e_att[1],
                -e_att[2],
                p.z - r.position.z,
                p.x - r.position.x,
                p.y - r.position.y,
            ],
            rate_error: [-e_w[0], -e_w[1], -e_w[2], -e_v.z, -e_v.x, -e_v.y],
        })
    }

    fn tick_adapt(&mut self, cmd: &PidCommand<T>, applied: &Input<T>, saturation: Saturation) {
        let zero = T::zero();
        let c = &cmd.input;
        let shortfall = [c.roll_force - applied.roll_force, c.pitch_force - applied.pitch_force, {
            c.yaw_moment - applied.yaw_moment
        }];
        let saturated = [saturation.roll, saturation.pitch, saturation.yaw];
        let mut frozen = [false; 3];
        for ((((i, &inc), &short), &sat), (&limit, fr)) in self
            .rate_integral
            .iter_mut()
            .zip(cmd.rate_increment.iter())
            .zip(shortfall.iter())
            .zip(saturated.iter())
            .zip(self.gains.rate_integral_limit.iter().zip(frozen.iter_mut()))
        {
            if sat && inc * short > zero {
                *fr = true;
            } else {
                *i = symmetric_clamp(*i + inc, limit);
            }
        }
        let g_limit = self.gains.vertical_integral_limit * self.nominal.gravity;
        for (i, &inc) in self.velocity_integral.iter_mut().zip(cmd.velocity_increment.iter()) {
            *i += inc;
        }
        if let Some(iz) = self.velocity_integral.get_mut(2) {
            *iz = symmetric_clamp(*iz, g_limit);
        }
        let [ix, iy, iz] = self.velocity_integral;
        let [ir, ip, iyaw] = self.rate_integral;
        let status = |frozen: bool| ChannelStatus { frozen, on_bound: false, in_dead_zone: false };
        let [fr, fp, fy] = frozen;
        self.diagnostics = Diagnostics {
            tracking_error: cmd.tracking_error,
            sliding_surface: cmd.rate_error,
            integral: [ir, ip, iyaw, iz, ix, iy],
            lyapunov_tracking: zero,
            channels: [status(fr), status(fp), status(fy), status(false)],
            tilt_limited: cmd.tilt_limited,
            thrust_capped: cmd.thrust_capped,
        };
    }
}

impl<T: Real, R: Reference<T>> Controller<T> for Pid<T, R> {
    type Command = PidCommand<T>;
    type Estimates = [T; 0];

    /// The PID adapts nothing: no estimates.
    fn estimate_names(&self) -> &'static [&'static str] {
        &[]
    }

    fn dt(&self) -> T {
        self.dt
    }

    /// U_k from the cascade. The first call starts the reference at the
    /// measured position and yaw.
    #[inline]
    fn command(&mut self, t: T, x: &State<T>, omega_r: T) -> Result<PidCommand<T>, Error> {
        self.tick_command(t, x, omega_r)
    }

    #[inline]
    fn command_with_kinematics(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        kinematics: &EulerKinematics<T>,
    ) -> Result<PidCommand<T>, Error> {
        self.command_with(t, x, omega_r, None, Some(kinematics))
    }

    fn input(cmd: &PidCommand<T>) -> Input<T> {
        cmd.input
    }

    /// [`PidCommand::attitude_setpoint`].
    fn attitude_setpoint(&self, cmd: &PidCommand<T>) -> Option<Vector3<T>> {
        Some(cmd.attitude_setpoint())
    }

    /// Advances the integrators (no estimates): the rate integrators with
    /// the saturation rule of [`Pid`], the velocity integrators with their
    /// anti-windup.
    #[inline]
    fn adapt(&mut self, cmd: &PidCommand<T>, applied: &Input<T>, saturation: &Saturation) -> Result<(), Error> {
        if !applied.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "applied input" });
        }
        let before = (self.velocity_integral, self.rate_integral, self.diagnostics);
        self.tick_adapt(cmd, applied, *saturation);
        let rates_finite = all_finite(self.rate_integral);
        if all_finite(self.velocity_integral) & rates_finite {
            return Ok(());
        }
        (self.velocity_integral, self.rate_integral, self.diagnostics) = before;
        let channel = if rates_finite { crate::Channel::Altitude } else { crate::Channel::Roll };
        Err(Error::NonFiniteEstimate { channel })
    }

    fn estimates(&self) -> [T; 0] {
        []
    }

    /// `tracking_error`: φ − φ_d, θ − θ_d, ψ − ψ_d, z − z_d, x − x_d, y − y_d;
    /// `sliding_surface`: the inner-loop errors ω − ω_sp (roll, pitch, yaw)
    /// and v − v_sp (z, x, y); `integral`: i_ω (roll, pitch, yaw) in slots
    /// 0–2 \[rad/s²\], i_v z, x, y in slots 3–5 \[m/s²\]; `channels[k].frozen`:
    /// the rate integrator k (roll, pitch, yaw) was frozen by saturation.
    fn diagnostics(&self) -> Diagnostics<T> {
        self.diagnostics
    }

    fn reference_position(&self, t: T) -> Option<Vector3<T>> {
        match self.last_target {
            Some((at, position)) if at == t => Some(position),
            _ => Some(self.reference.target(t).position),
        }
    }
}
