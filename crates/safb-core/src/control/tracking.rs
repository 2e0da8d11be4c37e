//! The tracking law of MODEL.md §6: position and trajectory tracking with
//! integral action, a boundary-layer sliding term and robust, projected
//! adaptation.

use nalgebra::{SVector, UnitQuaternion, Vector1, Vector2, Vector3, Vector4};

use super::channel::{ChannelCommand, ChannelGains, ChannelLaw, Desired, Robust};
use super::filters::{CommandFilter, LowPass};
use super::gains::{ByChannel, Estimates, Gains, Setpoint};
use super::{Controller, Diagnostics, Saturation};
use crate::error::{non_negative, positive, Error};
use crate::kinematics::{AttitudeKinematics, EulerKinematics};
use crate::model::Quadrotor;
use crate::params::Params;
use crate::real::{all_finite, at_least, lit, to_f64};
use crate::reference::{Reference, ReferencePoint};
use crate::state::{Input, State};
use crate::Channel;
use crate::Real;

/// The gains of one channel (MODEL.md §6.1): c1, c2, kI, ks and ε.
///
/// The channel's linear closed loop with exact estimates is
/// `s³ + (c1 + c2)s² + (1 + c1c2 + kI)s + c2·kI`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct ChannelTuning<T> {
    /// c1, the first backstepping step α = q̇_d − c1 e1 − kI ξ \[1/s\].
    pub c1: T,
    /// c2, the sliding-surface gain \[1/s\].
    pub c2: T,
    /// kI, the integral gain \[1/s²\].
    pub k_i: T,
    /// ks, the boundary-layer sliding gain \[units of q̈\].
    pub k_s: T,
    /// ε, the boundary layer's width on e2 (> 0).
    pub epsilon: T,
}

impl<T: Real> ChannelTuning<T> {
    /// (c1, c2, kI, ks, ε).
    #[must_use]
    pub fn new(c1: f64, c2: f64, k_i: f64, k_s: f64, epsilon: f64) -> Self {
        Self { c1: lit(c1), c2: lit(c2), k_i: lit(k_i), k_s: lit(k_s), epsilon: lit(epsilon) }
    }

    fn validate(&self, names: [&'static str; 5]) -> Result<(), Error> {
        let [c1, c2, k_i, k_s, epsilon] = names;
        non_negative(c1, self.c1)?;
        non_negative(c2, self.c2)?;
        non_negative(k_i, self.k_i)?;
        non_negative(k_s, self.k_s)?;
        positive(epsilon, self.epsilon)?;
        Ok(())
    }

    fn channel_gains(&self) -> ChannelGains<T> {
        ChannelGains {
            position: self.c1,
            rate: self.c2,
            integral: self.k_i,
            sliding: self.k_s,
            boundary_layer_inverse: T::one() / self.epsilon,
        }
    }
}

/// Everything the tracking law is tuned by; [`Default`] is MODEL.md §6.4,
/// the values flown in simulation.
///
/// ```
/// let g = safb_core::TrackingGains::<f64>::default();
/// assert_eq!(g.roll.c1, 10.0);
/// assert!((g.tilt_max.to_degrees() - 35.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct TrackingGains<T> {
    /// Roll: c1 10, c2 12, kI 20, ks 1, ε 0.2.
    pub roll: ChannelTuning<T>,
    /// Pitch: as roll.
    pub pitch: ChannelTuning<T>,
    /// Yaw: c1 4, c2 5, kI 4, ks 0.5, ε 0.2.
    pub yaw: ChannelTuning<T>,
    /// Altitude: c1 2, c2 2, kI 1, ks 0.2, ε 0.1.
    pub altitude: ChannelTuning<T>,
    /// x and y, the outer loop (no adaptation, ks unused): c1 1.5, c2 1, kI 0.8.
    pub horizontal: ChannelTuning<T>,
    /// r in γk = r·nk² for φ̂1…φ̂10, nk the nominal |φk| (1 where it is 0):
    /// 0.05 for φ1…φ8, 0.05 for φ9, 0.1 for φ10 (five times MODEL.md
    /// §6.4's altitude rates, so that the estimates carry a payload: §9.5).
    pub adaptation_rate: [T; 10],
    /// γ of d̂φ, d̂θ, d̂ψ: 20, 20, 5.
    pub disturbance_gamma: [T; 3],
    /// σ \[1/s\], the leakage toward the nominal values inside the dead
    /// zone: 0 (MODEL.md §9.5: the low-passed dead zone alone holds at twice
    /// the design noise, and any leakage leaves a payload's error standing).
    pub leakage: T,
    /// The design noise the dead zones are sized for, standard deviations:
    /// angle \[rad\], rate \[rad/s\], position \[m\], velocity \[m/s\]
    /// (0.5°, 0.05, 0.01, 0.05: MODEL.md §8 S5).
    pub design_noise: [T; 4],
    /// e2₀ = factor·√(σ_q̇² + (c1 σ_q)²)·√(a/(2 − a)), a = dt/τ_f: the
    /// design noise of e2's low-pass (of e2 itself with τ_f = 0): 8.
    pub dead_zone_factor: T,
    /// τ_f \[s\], the time constant of the low-pass of e2 that the dead
    /// zone tests (0: e2 itself): 2 (MODEL.md §9.5).
    pub dead_zone_filter: T,
    /// Whether σ leaks outside the dead zone too (`false`: inside only): MODEL.md §9.5.
    pub leakage_outside_dead_zone: bool,
    /// The relative uncertainty of m, Ix, Iy, Iz, Jr the bounds are built from: 0.5.
    pub parameter_uncertainty: T,
    /// The relative uncertainty of g (bounds of φ̂9): 0.5.
    pub gravity_uncertainty: T,
    /// |d̂| ≤ this × the channel's angular-acceleration authority at hover: 0.25.
    pub disturbance_fraction: T,
    /// The tilt cone's half-angle \[rad\]: 35°.
    pub tilt_max: T,
    /// The rotors' thrust-to-weight ratio the law designs for (> 1): 2.
    pub thrust_to_weight: T,
    /// U1 ≤ this × the maximum thrust: 0.8.
    pub thrust_cap: T,
    /// F_z ≥ this × m g: 0.1.
    pub thrust_floor: T,
    /// The outer loop's feedback low-pass cut-off \[Hz\] (0: none): 5.
    pub feedback_cutoff: T,
    /// The command filters' natural frequency ωn \[rad/s\]: 25.
    pub command_filter_omega: T,
    /// The command filters' damping ζ: 0.7 (MODEL.md §6.4 flew 1; 0.7 cuts
    /// the filter's lag 2ζ/ωn from 80 to 56 ms at the same noise gain ωn²:
    /// the S2 figure-8's RMS error falls from 5.3 to 4.8 cm, 2.8 to 1.9 cm
    /// after 10 s, with the other studies unchanged or better).
    pub command_filter_zeta: T,
}

impl<T: Real> Default for TrackingGains<T> {
    fn default() -> Self {
        let attitude = ChannelTuning::new(10.0, 12.0, 20.0, 1.0, 0.2);
        let r = [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.1];
        Self {
            roll: attitude,
            pitch: attitude,
            yaw: ChannelTuning::new(4.0, 5.0, 4.0, 0.5, 0.2),
            altitude: ChannelTuning::new(2.0, 2.0, 1.0, 0.2, 0.1),
            horizontal: ChannelTuning::new(1.5, 1.0, 0.8, 0.0, 1.0),
            adaptation_rate: r.map(lit),
            disturbance_gamma: [lit(20.0), lit(20.0), lit(5.0)],
            leakage: lit(0.0),
            design_noise: [lit(0.5f64.to_radians()), lit(0.05), lit(0.01), lit(0.05)],
            dead_zone_factor: lit(8.0),
            dead_zone_filter: lit(DEAD_ZONE_FILTER),
            leakage_outside_dead_zone: LEAK_OUTSIDE,
            parameter_uncertainty: lit(0.5),
            gravity_uncertainty: lit(0.5),
            disturbance_fraction: lit(0.25),
            tilt_max: lit(35f64.to_radians()),
            thrust_to_weight: lit(crate::params::DEFAULT_THRUST_TO_WEIGHT),
            thrust_cap: lit(0.8),
            thrust_floor: lit(0.1),
            feedback_cutoff: lit(5.0),
            command_filter_omega: lit(25.0),
            command_filter_zeta: lit(0.7),
        }
    }
}

impl<T: Real> TrackingGains<T> {
    /// Every value finite and in its range; the error names it
    /// (`"roll.c1"`, `"tilt_max"`).
    pub fn validate(&self) -> Result<(), Error> {
        self.roll.validate(["roll.c1", "roll.c2", "roll.k_i", "roll.k_s", "roll.epsilon"])?;
        self.pitch.validate(["pitch.c1", "pitch.c2", "pitch.k_i", "pitch.k_s", "pitch.epsilon"])?;
        self.yaw.validate(["yaw.c1", "yaw.c2", "yaw.k_i", "yaw.k_s", "yaw.epsilon"])?;
        self.altitude.validate(["altitude.c1", "altitude.c2", "altitude.k_i", "altitude.k_s", "altitude.epsilon"])?;
        self.horizontal.validate([
            "horizontal.c1",
            "horizontal.c2",
            "horizontal.k_i",
            "horizontal.k_s",
            "horizontal.epsilon",
        ])?;
        for &r in &self.adaptation_rate {
            non_negative("adaptation_rate", r)?;
        }
        for &g in &self.disturbance_gamma {
            non_negative("disturbance_gamma", g)?;
        }
        non_negative("leakage", self.leakage)?;
        for &s in &self.design_noise {
            non_negative("design_noise", s)?;
        }
        non_negative("dead_zone_factor", self.dead_zone_factor)?;
        non_negative("dead_zone_filter", self.dead_zone_filter)?;
        let fraction = |name: &'static str, x: T, requirement: &'static str, ok: bool| {
            if x.is_finite() && ok {
                Ok(())
            } else {
                Err(Error::InvalidParameter { name, value: to_f64(x), requirement })
            }
        };
        let (zero, one) = (T::zero(), T::one());
        let u = self.parameter_uncertainty;
        fraction("parameter_uncertainty", u, "in [0, 1)", u >= zero && u < one)?;
        let ug = self.gravity_uncertainty;
        fraction("gravity_uncertainty", ug, "in [0, 1)", ug >= zero && ug < one)?;
        non_negative("disturbance_fraction", self.disturbance_fraction)?;
        let tilt = self.tilt_max;
        fraction("tilt_max", tilt, "in (0, pi/2) rad", tilt > zero && tilt < T::frac_pi_2())?;
        let tw = self.thrust_to_weight;
        fraction("thrust_to_weight", tw, "> 1 (at or below 1 the vehicle cannot hover)", tw > one)?;
        let cap = self.thrust_cap;
        fraction("thrust_cap", cap, "in (0, 1]", cap > zero && cap <= one)?;
        let floor = self.thrust_floor;
        fraction("thrust_floor", floor, "in [0, 1)", floor >= zero && floor < one)?;
        non_negative("feedback_cutoff", self.feedback_cutoff)?;
        positive("command_filter_omega", self.command_filter_omega)?;
        positive("command_filter_zeta", self.command_filter_zeta)?;
        Ok(())
    }
}

const DEAD_ZONE_FILTER: f64 = 2.0;
const LEAK_OUTSIDE: bool = false;

/// The tracking law's 13 estimates: φ̂1…φ̂10, d̂φ, d̂θ, d̂ψ.
pub type TrackingEstimates<T> = [T; 13];

const ESTIMATE_NAMES: [&str; 13] =
    ["phi1", "phi2", "phi3", "phi4", "phi5", "phi6", "phi7", "phi8", "phi9", "phi10", "d_phi", "d_theta", "d_psi"];

/// Limits derived once from the gains and the nominal parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Limits<T> {
    /// tan(tilt_max).
    tan_tilt: T,
    /// cos(tilt_max), the floor of cos φ cos θ in the altitude law.
    cos_tilt: T,
    /// The cap of U1 \[N\].
    thrust_cap: T,
    /// The floor of F_z \[N\].
    thrust_floor: T,
}

/// One tick's command of the tracking law, with what its adaptation needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingCommand<T: Real> {
    /// U_k, the commanded inputs.
    pub input: Input<T>,
    /// The thrust vector was cut to the tilt cone.
    pub tilt_limited: bool,
    /// U1 was cut to its cap.
    pub thrust_capped: bool,
    cos_phi_cos_theta: T,
    horizontal_error: [T; 2],
    roll: ChannelCommand<T, 3>,
    pitch: ChannelCommand<T, 3>,
    yaw: ChannelCommand<T, 2>,
    altitude: ChannelCommand<T, 1>,
    /// L \[m\], the nominal roll lever: τx = L·U2, τy = L·U3.
    roll_lever: T,
    /// φ_d, θ_d (the command filters' outputs) and ψ_d, with their first
    /// two derivatives: what the attitude channels tracked this tick.
    attitude: [Desired<T>; 3],
}

/// What an autopilot reads off a tick's command.
///
/// ```text
/// wrench          w = (U1, L·U2, L·U3, U4) = (T [N], τx, τy, τz [N·m])
/// attitude        η_d = (φ_d, θ_d, ψ_d): φ_d, θ_d out of the command filters, ψ_d the reference's
/// body rates      ω_d = W(η_d)⁻¹ η̇_d
/// body accel.     ω̇_d = d/dt(W(η_d)⁻¹) η̇_d + W(η_d)⁻¹ η̈_d
/// ```
///
/// with W⁻¹ and its derivative those of [`EulerKinematics`] (Z-Y-X), L the
/// nominal roll lever ([`Params::arm_length`], the airframe's
/// [`roll_lever`](crate::Airframe::roll_lever)): the wrench is
/// [`Input::wrench`], the one conversion [`RigidBodyLoop`](crate::RigidBodyLoop)
/// hands its mixer. θ_d stays inside the tilt cone (35° by default), far
/// from W's singularity at ±90°; were |cos θ_d| below
/// [`MIN_COS_TILT`](crate::MIN_COS_TILT), the rates and accelerations read 0.
///
/// To use the outer loop alone (position → attitude set-point and collective
/// thrust for someone else's attitude loop): call
/// [`command`](Controller::command) or [`Tracking::command_to`], send
/// [`attitude_setpoint_quaternion`](Self::attitude_setpoint_quaternion)
/// (or the body rates) and [`collective_thrust`](Self::collective_thrust),
/// then [`Tracking::adapt_outer_loop`] with the thrust delivered.
impl<T: Real> TrackingCommand<T> {
    /// (T \[N\], τx, τy, τz \[N·m\]): [`Input::wrench`] with the nominal roll lever.
    #[must_use]
    pub fn wrench(&self) -> Vector4<T> {
        self.input.wrench(self.roll_lever)
    }

    /// U1, the collective thrust along body z \[N\].
    #[must_use]
    pub fn collective_thrust(&self) -> T {
        self.input.thrust
    }

    /// η_d = (φ_d, θ_d, ψ_d) \[rad\], Z-Y-X: the attitude the channels tracked.
    #[must_use]
    pub fn attitude_setpoint(&self) -> Vector3<T> {
        let [r, p, y] = &self.attitude;
        Vector3::new(r.value, p.value, y.value)
    }

    /// η_d as the unit quaternion of R = Rz(ψ_d)·Ry(θ_d)·Rx(φ_d), body →
    /// inertial ([`quaternion_of_euler`](crate::quaternion_of_euler)).
    #[must_use]
    pub fn attitude_setpoint_quaternion(&self) -> UnitQuaternion<T> {
        UnitQuaternion::new_unchecked(crate::kinematics::quaternion_of_euler(&self.attitude_setpoint()))
    }

    /// η̇_d = (φ̇_d, θ̇_d, ψ̇_d) \[rad/s\], the command filters' rates and ψ̇_d.
    #[must_use]
    pub fn euler_rate_setpoint(&self) -> Vector3<T> {
        let [r, p, y] = &self.attitude;
        Vector3::new(r.rate, p.rate, y.rate)
    }

    /// ω_d = W(η_d)⁻¹ η̇_d \[rad/s\], the desired body rates.
    #[must_use]
    pub fn body_rate_setpoint(&self) -> Vector3<T> {
        match EulerKinematics::of(&self.attitude_setpoint()) {
            Ok(k) => k.body_rates(&self.euler_rate_setpoint()),
            Err(_) => Vector3::zeros(),
        }
    }

    /// ω̇_d = d/dt(W(η_d)⁻¹) η̇_d + W(η_d)⁻¹ η̈_d \[rad/s²\], the desired
    /// body angular accelerations.
    #[must_use]
    pub fn body_acceleration_setpoint(&self) -> Vector3<T> {
        let [r, p, y] = &self.attitude;
        let eta_ddot = Vector3::new(r.accel, p.accel, y.accel);
        let eta_dot = self.euler_rate_setpoint();
        match EulerKinematics::of(&self.attitude_setpoint()) {
            Ok(k) => k.body_rates_matrix_rate(&eta_dot) * eta_dot + k.body_rates(&eta_ddot),
            Err(_) => Vector3::zeros(),
        }
    }
}

/// The tracking law of MODEL.md §6 on a reference `R`.
///
/// Per channel (roll, pitch, yaw, altitude), `q̈ = b·u + θᵀY`:
///
/// ```text
/// e1 = q − q_d      ξ' = e1      α = q̇_d − c1 e1 − kI ξ      e2 = q̇ − α
/// α' = q̈_d − c1 (q̇ − q̇_d) − kI e1
/// v  = α' − e1 − c2 e2 − ks sat(e2/ε)          u = (v − θ̂ᵀY) / b̂
/// θ̂' = Proj(Γ Y e2 [|e2| ≥ e2₀] − σ(θ̂ − θ̂₀))    b̂' = Proj(γb u e2 [|e2| ≥ e2₀] − σ(b̂ − b̂₀))
/// ```
///
/// ```text
/// roll      u = U2        b = φ1    Y = [−θ̇Ωr, θ̇ψ̇, 1]   θ = [φ2, φ3, dφ]
/// pitch     u = U3        b = φ4    Y = [−φ̇Ωr, φ̇ψ̇, 1]   θ = [φ5, φ6, dθ]
/// yaw       u = U4        b = φ7    Y = [φ̇θ̇, 1]         θ = [φ8, dψ]
/// altitude  u = cφcθ U1   b = φ10   Y = [−1]            θ = [φ9]
/// ```
///
/// The outer loop (MODEL.md §6.3) runs the same backstepping step without
/// adaptation on x and y (their errors fed back through a first-order
/// low-pass) for the
/// desired accelerations a_x, a_y; with F = m̂ (a_x, a_y) and F_z the
/// altitude channel's u (floored), the horizontal force is cut to the tilt
/// cone |F_h| ≤ F_z tan(tilt_max), and
///
/// ```text
/// θ_d = atan2(Fx cψd + Fy sψd, Fz)      φ_d = asin((Fx sψd − Fy cψd) / |F|)
///                                        (as atan2(Fx sψd − Fy cψd, √((Fx cψd + Fy sψd)² + Fz²)))
/// U1  = Fz / max(cφ cθ, cos tilt_max),  capped at thrust_cap × the maximum thrust
/// ```
///
/// φ_d, θ_d pass through second-order command filters that give the
/// attitude channels their q_d, q̇_d, q̈_d. While a channel saturates (a
/// rotor clipped, or U1 capped for altitude) its estimates and integral
/// state are frozen; the x, y integrals freeze while the tilt is limited or
/// roll or pitch saturates.
///
/// # Example: hover at 1 m, the plant 30 % heavier than the controller believes
/// ```
/// use safb_core::{ClosedLoop, Params, Quadrotor, ShapedSetpoint, State, Tracking, TrackingGains};
/// use nalgebra::Vector3;
/// let nominal = Params::<f64>::paper();
/// let plant = Quadrotor::new(Params { mass: 1.3 * nominal.mass, ..nominal }.with_thrust_to_weight(2.0))?;
/// let target = ShapedSetpoint::new(Vector3::new(0.0, 0.0, 1.0), 0.0, Default::default())?;
/// let ctrl = Tracking::new(nominal, TrackingGains::default(), target, 1e-3)?;
/// let mut x0 = State::zeros();
/// x0.position.z = 1.0;
/// let mut sim = ClosedLoop::new(plant, ctrl, x0)?;
/// for _ in 0..20_000 {
///     sim.tick()?;
/// }
/// assert!((sim.state().position.z - 1.0).abs() < 1e-3);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking<T: Real, R> {
    roll: ChannelLaw<T, 3>,
    pitch: ChannelLaw<T, 3>,
    yaw: ChannelLaw<T, 2>,
    altitude: ChannelLaw<T, 1>,
    /// ξx, ξy, the outer loop's integral states \[m·s\].
    horizontal_integral: [T; 2],
    gains: TrackingGains<T>,
    nominal: Params<T>,
    reference: R,
    dt: T,
    lowpass: LowPass<T>,
    /// x − x_d, y − y_d, ẋ − ẋ_d, ẏ − ẏ_d through the low-pass.
    feedback: [T; 4],
    feedback_started: bool,
    roll_filter: CommandFilter<T>,
    pitch_filter: CommandFilter<T>,
    /// ψ_d of the last command and its (sin, cos): a constant yaw is not
    /// recomputed every tick.
    yaw_trig: (T, (T, T)),
    limits: Limits<T>,
    /// The references the channels followed at the last command.
    desired: [Desired<T>; 4],
    /// `false`: the paper's special case (attitude set-points, no outer loop, no filters).
    position_loop: bool,
    attitude_setpoint: [T; 2],
    started: bool,
    /// The unshaped reference position of the last command, and its t.
    last_target: Option<(T, Vector3<T>)>,
    last_errors: LastErrors<T>,
    /// Small-rate (W = I, MODEL.md §6.1) or body-rate (§9.3) attitude channels.
    kinematics: AttitudeKinematics,
}

/// min and max of each lumped parameter over the corners of the box
/// m, Ix, Iy, Iz, Jr ∈ nominal·[1 − u, 1 + u] (each φk is monotone in each
/// physical parameter, so the corners bound it), φ9 = g·[1 − ug, 1 + ug].
fn parameter_bounds<T: Real>(p: &Params<T>, u: T, ug: T) -> Result<([T; 10], [T; 10]), Error> {
    let nominal = Estimates::true_values(&Quadrotor::new(*p)?).values;
    let (mut lower, mut upper) = (nominal, nominal);
    for corner in 0u32..32 {
        let scale = |bit: u32| if corner & (1 << bit) != 0 { T::one() + u } else { T::one() - u };
        let q = Params {
            mass: p.mass * scale(0),
            inertia_x: p.inertia_x * scale(1),
            inertia_y: p.inertia_y * scale(2),
            inertia_z: p.inertia_z * scale(3),
            rotor_inertia: p.rotor_inertia * scale(4),
            ..*p
        };
        let phi = Estimates::true_values(&Quadrotor::new(q)?).values;
        for ((lo, hi), v) in lower.iter_mut().zip(upper.iter_mut()).zip(phi) {
            *lo = lo.min(v);
            *hi = hi.max(v);
        }
    }
    let g = p.gravity;
    let (g_lo, g_hi) = (g * (T::one() - ug), g * (T::one() + ug));
    if let (Some(lo), Some(hi)) = (lower.get_mut(8), upper.get_mut(8)) {
        *lo = g_lo;
        *hi = g_hi;
    }
    Ok((lower, upper))
}

/// One channel of the tracking law with the safeguards of MODEL.md §6.2:
/// its control coefficient b and the parameters θ, each given as
/// (adaptation gain γ, nominal value, lower bound, upper bound).
fn robust_channel<T: Real, const N: usize>(
    channel: Channel,
    tuning: &ChannelTuning<T>,
    (dead_zone, zone_filter, leak_outside_zone): (T, T, bool),
    sigma: T,
    (gamma_b, b_nominal, b_lower, b_upper): (T, T, T, T),
    theta: [(T, T, T, T); N],
) -> ChannelLaw<T, N> {
    let pick = |f: fn(&(T, T, T, T)) -> T| SVector::<T, N>::from(theta.map(|t| f(&t)));
    ChannelLaw::new(
        channel,
        tuning.channel_gains(),
        gamma_b,
        pick(|t| t.0),
        Robust {
            dead_zone,
            sigma,
            b_nominal,
            theta_nominal: pick(|t| t.1),
            b_bounds: (b_lower, b_upper),
            theta_lower: pick(|t| t.2),
            theta_upper: pick(|t| t.3),
            zone_filter,
            leak_outside_zone,
        },
    )
}

/// The paper's parameters of a channel followed by its disturbance term d.
fn extend<T: Copy, const N: usize, const M: usize>(theta: [T; N], d: T) -> [T; M] {
    let mut out = [d; M];
    for (o, v) in out.iter_mut().zip(theta) {
        *o = v;
    }
    out
}

/// Four per-parameter arrays as one array of 4-tuples.
fn zip4<T: Copy, const N: usize>(a: [T; N], b: [T; N], c: [T; N], d: [T; N]) -> [(T, T, T, T); N] {
    let mut out = a.map(|v| (v, v, v, v));
    for (o, (((a, b), c), d)) in out.iter_mut().zip(a.into_iter().zip(b).zip(c).zip(d)) {
        *o = (a, b, c, d);
    }
    out
}

impl<T: Real, R: Reference<T>> Tracking<T, R> {
    /// The tracking law for a vehicle with `nominal` parameters (what the
    /// controller believes; its estimates start there, the disturbance
    /// estimates at 0), tuned by `gains`, following `reference`, at period
    /// `dt` \[s\]. Validates everything once.
    pub fn new(nominal: Params<T>, gains: TrackingGains<T>, reference: R, dt: T) -> Result<Self, Error> {
        gains.validate()?;
        positive("dt", dt)?;
        let quad = Quadrotor::new(nominal)?;
        let phi0 = Estimates::true_values(&quad).values;
        let (lower, upper) = parameter_bounds(&nominal, gains.parameter_uncertainty, gains.gravity_uncertainty)?;
        let gamma: [T; 10] = core::array::from_fn(|k| {
            let rate = gains.adaptation_rate.get(k).copied().unwrap_or_else(T::zero);
            let n = phi0.get(k).copied().unwrap_or_else(T::zero).abs();
            // A nominal value of 0 (the yaw coupling of a symmetric frame)
            // takes its scale from its bounds, not 1 (MODEL.md §9.5).
            let half_width = match (lower.get(k), upper.get(k)) {
                (Some(&lo), Some(&hi)) => (hi - lo) * lit::<T>(0.5),
                _ => T::zero(),
            };
            let n = if n > T::zero() {
                n
            } else if half_width > T::zero() {
                half_width
            } else {
                T::one()
            };
            rate * n * n
        });
        // Each parameter's (adaptation gain γ, nominal value, lower bound, upper bound), by channel.
        let q = ByChannel::split(zip4(gamma, phi0, lower, upper));
        let [gd_roll, gd_pitch, gd_yaw] = gains.disturbance_gamma;
        let k = quad.coefficients();
        let mg = nominal.mass * nominal.gravity;
        // Differential squared speed at hover: δ = Ωh²·min(T/W − 1, 1).
        let hover_sq = mg / (lit::<T>(4.0) * nominal.thrust_factor);
        let delta = hover_sq * (gains.thrust_to_weight - T::one()).min(T::one());
        let frac = gains.disturbance_fraction;
        let d_roll = frac * k.b1 * lit::<T>(2.0) * nominal.thrust_factor * delta;
        let d_pitch = frac * k.b2 * lit::<T>(2.0) * nominal.thrust_factor * delta;
        let d_yaw = frac * k.b3 * lit::<T>(4.0) * nominal.drag_factor * delta;
        let [s_angle, s_rate, s_position, s_velocity] = gains.design_noise;
        // The low-pass of e2 (time constant τ_f) keeps √(dt/2τ_f) of its white noise.
        let tau_f = gains.dead_zone_filter;
        let (zone_filter, averaging) = if tau_f > T::zero() {
            let a = (dt / tau_f).min(T::one());
            (a, (a / (lit::<T>(2.0) - a)).sqrt())
        } else {
            (T::zero(), T::one())
        };
        let leak_outside = gains.leakage_outside_dead_zone;
        let zone = |c1: T, s_q: T, s_qdot: T| {
            let width = gains.dead_zone_factor * (s_qdot * s_qdot + c1 * c1 * s_q * s_q).sqrt() * averaging;
            (width, zone_filter, leak_outside)
        };
        let sigma = gains.leakage;
        let zero = T::zero();
        let roll = robust_channel(
            Channel::Roll,
            &gains.roll,
            zone(gains.roll.c1, s_angle, s_rate),
            sigma,
            q.roll.0,
            extend(q.roll.1, (gd_roll, zero, -d_roll, d_roll)),
        );
        let pitch = robust_channel(
            Channel::Pitch,
            &gains.pitch,
            zone(gains.pitch.c1, s_angle, s_rate),
            sigma,
            q.pitch.0,
            extend(q.pitch.1, (gd_pitch, zero, -d_pitch, d_pitch)),
        );
        let yaw = robust_channel(
            Channel::Yaw,
            &gains.yaw,
            zone(gains.yaw.c1, s_angle, s_rate),
            sigma,
            q.yaw.0,
            extend(q.yaw.1, (gd_yaw, zero, -d_yaw, d_yaw)),
        );
        let altitude = robust_channel(
            Channel::Altitude,
            &gains.altitude,
            zone(gains.altitude.c1, s_position, s_velocity),
            sigma,
            q.altitude.0,
            q.altitude.1,
        );
        let max_thrust = mg * gains.thrust_to_weight;
        let (sin_tilt, cos_tilt) = gains.tilt_max.sin_and_cos();
        let limits = Limits {
            tan_tilt: sin_tilt / cos_tilt,
            cos_tilt,
            thrust_cap: gains.thrust_cap * max_thrust,
            thrust_floor: gains.thrust_floor * mg,
        };
        Ok(Self::assemble(roll, pitch, yaw, altitude, gains, nominal, reference, dt, limits, true, [T::zero(); 2]))
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        roll: ChannelLaw<T, 3>,
        pitch: ChannelLaw<T, 3>,
        yaw: ChannelLaw<T, 2>,
        altitude: ChannelLaw<T, 1>,
        gains: TrackingGains<T>,
        nominal: Params<T>,
        reference: R,
        dt: T,
        limits: Limits<T>,
        position_loop: bool,
        attitude_setpoint: [T; 2],
    ) -> Self {
        let zero = Desired::constant(T::zero());
        Self {
            roll,
            pitch,
            yaw,
            altitude,
            horizontal_integral: [T::zero(); 2],
            lowpass: LowPass::new(gains.feedback_cutoff, dt),
            gains,
            nominal,
            reference,
            dt,
            feedback: [T::zero(); 4],
            feedback_started: false,
            roll_filter: CommandFilter::at_rest(T::zero()),
            pitch_filter: CommandFilter::at_rest(T::zero()),
            yaw_trig: (lit(f64::NAN), (T::zero(), T::one())),
            limits,
            desired: [zero; 4],
            position_loop,
            attitude_setpoint,
            started: false,
            last_target: None,
            last_errors: LastErrors {
                e1: [T::zero(); 4],
                e2: [T::zero(); 4],
                horizontal: [T::zero(); 2],
                tilt_limited: false,
                thrust_capped: false,
            },
            kinematics: AttitudeKinematics::SmallRate,
        }
    }

    /// The law with its attitude channels on `kinematics`:
    /// [`AttitudeKinematics::SmallRate`] (the default, MODEL.md §6.1, for
    /// the paper's plant) or [`AttitudeKinematics::BodyRates`] (§9.3, for
    /// a rigid body whose gyro measures ω). The measurement stays the
    /// paper's 12-state, its rates the Euler-angle rates η̇, converted
    /// exactly (ω = W(η)⁻¹ η̇).
    #[must_use]
    pub fn with_kinematics(mut self, kinematics: AttitudeKinematics) -> Self {
        self.kinematics = kinematics;
        self
    }

    /// The attitude kinematics the law runs on.
    pub fn kinematics(&self) -> AttitudeKinematics {
        self.kinematics
    }

    /// The gains.
    pub fn gains(&self) -> &TrackingGains<T> {
        &self.gains
    }

    /// The nominal parameters the controller believes.
    pub fn nominal(&self) -> &Params<T> {
        &self.nominal
    }

    /// The reference.
    pub fn reference(&self) -> &R {
        &self.reference
    }

    /// The reference, mutable (to change a set-point in flight).
    pub fn reference_mut(&mut self) -> &mut R {
        &mut self.reference
    }

    /// The current estimates φ̂1…φ̂10, d̂φ, d̂θ, d̂ψ.
    pub fn estimates(&self) -> TrackingEstimates<T> {
        let (r, p, y, a) = (&self.roll, &self.pitch, &self.yaw, &self.altitude);
        let [t2, t3, d_roll] = r.theta_hat.into();
        let [t5, t6, d_pitch] = p.theta_hat.into();
        let [t8, d_yaw] = y.theta_hat.into();
        let phi = ByChannel {
            roll: (r.b_hat, [t2, t3]),
            pitch: (p.b_hat, [t5, t6]),
            yaw: (y.b_hat, [t8]),
            altitude: (a.b_hat, a.theta_hat.into()),
        }
        .join();
        let [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10] = phi;
        [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, d_roll, d_pitch, d_yaw]
    }

    /// Replaces the estimates (each finite; φ̂1, φ̂4, φ̂7, φ̂10 > 0), clamped
    /// into their projection bounds.
    pub fn set_estimates(&mut self, estimates: &TrackingEstimates<T>) -> Result<(), Error> {
        fn clamp<T: Real, const N: usize>(law: &mut ChannelLaw<T, N>, b: T, theta: SVector<T, N>) {
            let r = law.robust;
            let (lo, hi) = r.b_bounds;
            let theta = theta.zip_zip_map(&r.theta_lower, &r.theta_upper, |v, lo, hi| v.max(lo).min(hi));
            law.set_estimates(b.max(lo).min(hi), theta);
        }
        let [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, d_roll, d_pitch, d_yaw] = *estimates;
        let values = [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10];
        Estimates { values }.validate()?;
        crate::error::finite("d_phi", d_roll)?;
        crate::error::finite("d_theta", d_pitch)?;
        crate::error::finite("d_psi", d_yaw)?;
        let p = ByChannel::split(values);
        clamp(&mut self.roll, p.roll.0, extend(p.roll.1, d_roll).into());
        clamp(&mut self.pitch, p.pitch.0, extend(p.pitch.1, d_pitch).into());
        clamp(&mut self.yaw, p.yaw.0, extend(p.yaw.1, d_yaw).into());
        clamp(&mut self.altitude, p.altitude.0, p.altitude.1.into());
        Ok(())
    }

    /// The lower and upper projection bounds of the 13 estimates.
    pub fn bounds(&self) -> (TrackingEstimates<T>, TrackingEstimates<T>) {
        let (r, p, y, a) = (&self.roll.robust, &self.pitch.robust, &self.yaw.robust, &self.altitude.robust);
        let lower = [
            r.b_bounds.0,
            r.theta_lower.x,
            r.theta_lower.y,
            p.b_bounds.0,
            p.theta_lower.x,
            p.theta_lower.y,
            y.b_bounds.0,
            y.theta_lower.x,
            a.theta_lower.x,
            a.b_bounds.0,
            r.theta_lower.z,
            p.theta_lower.z,
            y.theta_lower.y,
        ];
        let upper = [
            r.b_bounds.1,
            r.theta_upper.x,
            r.theta_upper.y,
            p.b_bounds.1,
            p.theta_upper.x,
            p.theta_upper.y,
            y.b_bounds.1,
            y.theta_upper.x,
            a.theta_upper.x,
            a.b_bounds.1,
            r.theta_upper.z,
            p.theta_upper.z,
            y.theta_upper.y,
        ];
        (lower, upper)
    }

    /// The dead zones e2₀ of roll, pitch, yaw and altitude.
    pub fn dead_zones(&self) -> [T; 4] {
        [
            self.roll.robust.dead_zone,
            self.pitch.robust.dead_zone,
            self.yaw.robust.dead_zone,
            self.altitude.robust.dead_zone,
        ]
    }

    /// Each channel's V of MODEL.md §6.1 (roll, pitch, yaw, altitude) at the
    /// state x against the references of the last command, with the
    /// estimates' errors against `truth` (φ1…φ10, dφ, dθ, dψ):
    /// `V = ½e1² + ½kI ξ² + ½e2² + ½θ̃ᵀΓ⁻¹θ̃ + b̃²/(2γb)`.
    pub fn lyapunov(&self, x: &State<T>, truth: &TrackingEstimates<T>) -> [T; 4] {
        let [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, d_roll, d_pitch, d_yaw] = *truth;
        let [roll, pitch, yaw, altitude] = self.desired;
        [
            self.roll.lyapunov_to(&roll, x.attitude.x, x.rates.x, p1, &SVector::from([p2, p3, d_roll])),
            self.pitch.lyapunov_to(&pitch, x.attitude.y, x.rates.y, p4, &SVector::from([p5, p6, d_pitch])),
            self.yaw.lyapunov_to(&yaw, x.attitude.z, x.rates.z, p7, &Vector2::new(p8, d_yaw)),
            self.altitude.lyapunov_to(&altitude, x.position.z, x.velocity.z, p10, &Vector1::new(p9)),
        ]
    }

    /// The first non-finite measurement, if any.
    #[cold]
    fn measurement_error(x: &State<T>, omega_r: T) -> Error {
        crate::Finite::check(x, omega_r).err().unwrap_or(Error::NonFiniteMeasurement { name: "state" })
    }

    /// The first unusable channel command, in the order roll, pitch, yaw, altitude.
    #[cold]
    fn command_error(&self, u: [T; 4]) -> Error {
        let [roll, pitch, yaw, altitude] = u;
        let first = || -> Result<(), Error> {
            self.roll.check(roll)?;
            self.pitch.check(pitch)?;
            self.yaw.check(yaw)?;
            self.altitude.check(altitude)?;
            Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta: f64::NAN })
        };
        first().err().unwrap_or(Error::NonFiniteCommand { channel: Channel::Altitude })
    }

    fn tick_command(&mut self, t: T, x: &State<T>, omega_r: T) -> Result<TrackingCommand<T>, Error> {
        self.tick_command_with(t, x, omega_r, crate::AttitudeTrig::cos_tilt_of(&x.attitude), true, None, None)
    }

    /// U_k at t \[s\] from the measured state x and Ωr \[rad/s\] (0 when
    /// the vehicle does not sense its rotors' speeds), tracking `point` for
    /// this tick in place of the law's own reference: what an autopilot's
    /// planner hands over each tick. The point is scored as the tick's
    /// target ([`reference_position`](Controller::reference_position));
    /// the law's own reference is neither started nor advanced.
    ///
    /// The law tracks the point as given: a jump of the position is a step
    /// of the outer loop's error (the tilt cone and the thrust cap bound
    /// the response, the command filters smooth the attitude set-point);
    /// shaping it is the caller's choice ([`ShapedSetpoint`](crate::ShapedSetpoint)).
    ///
    /// Refused, changing nothing: a non-finite measurement or point (named,
    /// `"reference.position"`, …), a tilt past the floor. An overflow of
    /// the law's numerics is refused too, with nothing committed.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use safb_core::{Hold, Params, ReferencePoint, State, Tracking, TrackingGains};
    /// let hold = Hold::new(Vector3::zeros(), 0.0)?;
    /// let mut law = Tracking::new(Params::<f64>::paper(), TrackingGains::default(), hold, 1e-3)?;
    /// let point = ReferencePoint::hold(Vector3::new(0.0, 0.0, 1.0), 0.0);
    /// let cmd = law.command_to(0.0, &State::zeros(), 0.0, &point)?;
    /// assert!(cmd.collective_thrust() > 0.0);
    /// let bad = ReferencePoint { yaw: f64::NAN, ..point };
    /// assert!(law.command_to(1e-3, &State::zeros(), 0.0, &bad).is_err());
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    pub fn command_to(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        point: &ReferencePoint<T>,
    ) -> Result<TrackingCommand<T>, Error> {
        self.tick_command_with(t, x, omega_r, crate::AttitudeTrig::cos_tilt_of(&x.attitude), true, Some(point), None)
    }

    /// [`tick_command`](Self::tick_command) with cos φ cos θ of `x` given,
    /// checking the measurement only when `check_measurement` (a
    /// [`Finite`](crate::Finite) one is known good), tracking `point` when
    /// given (else the reference), with W(η) of x's attitude if built
    /// already.
    ///
    /// Atomic: the inputs are checked first and everything the tick
    /// changes (filters, feedback, the last target) is computed into
    /// locals and committed only once the command is known good. The one
    /// exception is the law's own reference, advanced by its `next` before
    /// the channels run: a shaped reference's filter has moved when an
    /// overflow is refused after it (finite inputs; never a NaN).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // what the tick was given, each optional piece apart
    fn tick_command_with(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        cos_phi_cos_theta: T,
        check_measurement: bool,
        point: Option<&ReferencePoint<T>>,
        kinematics: Option<&EulerKinematics<T>>,
    ) -> Result<TrackingCommand<T>, Error> {
        let (a, w, p, v) = (&x.attitude, &x.rates, &x.position, &x.velocity);
        if check_measurement && !crate::Finite::holds(x, omega_r) {
            return Err(Self::measurement_error(x, omega_r));
        }
        if let Some(point) = point {
            if !point.is_finite() {
                return Err(point.validate().err().unwrap_or(Error::NonFiniteMeasurement { name: "reference" }));
            }
        }
        if !crate::error::tilt_ok(cos_phi_cos_theta) {
            return Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta: to_f64(cos_phi_cos_theta) });
        }
        let body_kinematics = match (self.kinematics, kinematics) {
            (AttitudeKinematics::SmallRate, _) => None,
            (AttitudeKinematics::BodyRates, Some(k)) => Some(*k),
            (AttitudeKinematics::BodyRates, None) => Some(EulerKinematics::of(a)?),
        };
        let dt = self.dt;
        let (roll_filter, pitch_filter) = if self.started {
            (self.roll_filter, self.pitch_filter)
        } else {
            (CommandFilter::at_rest(a.x), CommandFilter::at_rest(a.y))
        };
        let (r, target): (ReferencePoint<T>, _) = if let Some(point) = point {
            (*point, point.position)
        } else {
            if !self.started {
                self.reference.start(x.position, x.attitude.z);
            }
            self.reference.next_with_target(t, dt)
        };
        let (phi, theta) = (a.x, a.y);
        let (phi_dot, theta_dot, psi_dot) = (w.x, w.y, w.z);
        let one = T::one();

        // Altitude: u = cφcθ U1, the vertical thrust the law asks for.
        let z_desired = Desired { value: r.position.z, rate: r.velocity.z, accel: r.acceleration.z };
        let altitude = self.altitude.law_to(&z_desired, p.z, v.z, Vector1::new(-one), one);

        let mut tilt_limited = false;
        let mut horizontal_error = [T::zero(); 2];
        let mut feedback_next = None;
        let (phi_raw, theta_raw, vertical) = if self.position_loop {
            // The low-pass acts on the errors (x − x_d, ẋ − ẋ_d): it smooths
            // the feedback without displacing the point the loop tracks.
            let lp = self.lowpass;
            let raw = [p.x - r.position.x, p.y - r.position.y, v.x - r.velocity.x, v.y - r.velocity.y];
            let [fx, fy, fvx, fvy] = if self.feedback_started { self.feedback } else { raw };
            let [rx, ry, rvx, rvy] = raw;
            let feedback = [lp.step(fx, rx), lp.step(fy, ry), lp.step(fvx, rvx), lp.step(fvy, rvy)];
            feedback_next = Some(feedback);
            let [ex, ey, evx, evy] = feedback;
            let h = &self.gains.horizontal;
            let [xi_x, xi_y] = self.horizontal_integral;
            // α = q̇_d − c1 e1 − kI ξ, e2 = q̇ − α, α' = q̈_d − c1 ė1 − kI e1.
            let outer = |e1: T, e1_dot: T, q_ddot_d: T, xi: T| {
                let e2 = e1_dot + h.c1 * e1 + h.k_i * xi;
                let alpha_dot = q_ddot_d - h.c1 * e1_dot - h.k_i * e1;
                alpha_dot - e1 - h.c2 * e2
            };
            let ax = outer(ex, evx, r.acceleration.x, xi_x);
            let ay = outer(ey, evy, r.acceleration.y, xi_y);
            horizontal_error = [ex, ey];
            // Thrust vector with the mass estimate m̂ = 1/φ̂10 (φ̂10 > 0 by projection).
            let mass = one / self.altitude.b_hat;
            let fz = at_least(altitude.u, self.limits.thrust_floor);
            let (mut f_x, mut f_y) = (mass * ax, mass * ay);
            // The cone, compared squared: the square root only when it cuts.
            let horizontal_squared = f_x * f_x + f_y * f_y;
            let allowed = fz * self.limits.tan_tilt;
            if horizontal_squared > allowed * allowed {
                let scale = allowed / horizontal_squared.fsqrt();
                f_x *= scale;
                f_y *= scale;
                tilt_limited = true;
            }
            // A memo of sin ψ_d, cos ψ_d keyed by ψ_d: the same bits whatever it holds.
            if r.yaw != self.yaw_trig.0 {
                self.yaw_trig = (r.yaw, r.yaw.sin_and_cos());
            }
            let (sin_psi, cos_psi) = self.yaw_trig.1;
            let forward = f_x * cos_psi + f_y * sin_psi;
            let lateral = f_x * sin_psi - f_y * cos_psi;
            let (theta_d, phi_d) = T::direction_angles(forward, lateral, fz);
            (phi_d, theta_d, fz)
        } else {
            let [roll, pitch] = self.attitude_setpoint;
            (roll, pitch, altitude.u)
        };

        // Command filters: φ_c, φ̇_c, φ̈_c (raw set-points in the special case).
        let (roll_desired, pitch_desired, filters_next) = if self.position_loop {
            let (omega, zeta) = (self.gains.command_filter_omega, self.gains.command_filter_zeta);
            let (roll_accel, roll_next) = roll_filter.step(phi_raw, omega, zeta, dt);
            let (pitch_accel, pitch_next) = pitch_filter.step(theta_raw, omega, zeta, dt);
            let rd = Desired { value: roll_filter.value, rate: roll_filter.rate, accel: roll_accel };
            let pd = Desired { value: pitch_filter.value, rate: pitch_filter.rate, accel: pitch_accel };
            (rd, pd, (roll_next, pitch_next))
        } else {
            (Desired::constant(phi_raw), Desired::constant(theta_raw), (roll_filter, pitch_filter))
        };
        let yaw_desired = Desired { value: r.yaw, rate: r.yaw_rate, accel: r.yaw_accel };
        let (roll, pitch, yaw) = match &body_kinematics {
            None => (
                self.roll.law_to(
                    &roll_desired,
                    phi,
                    phi_dot,
                    SVector::from([-theta_dot * omega_r, theta_dot * psi_dot, one]),
                    one,
                ),
                self.pitch.law_to(
                    &pitch_desired,
                    theta,
                    theta_dot,
                    SVector::from([-phi_dot * omega_r, phi_dot * psi_dot, one]),
                    one,
                ),
                self.yaw.law_to(&yaw_desired, a.z, psi_dot, Vector2::new(phi_dot * theta_dot, one), one),
            ),
            Some(kinematics) => {
                self.body_axes(kinematics, [&roll_desired, &pitch_desired, &yaw_desired], a, w, omega_r)
            }
        };

        let axis =
            if self.position_loop { at_least(cos_phi_cos_theta, self.limits.cos_tilt) } else { cos_phi_cos_theta };
        let mut thrust = vertical / axis;
        let mut thrust_capped = false;
        if self.position_loop && thrust > self.limits.thrust_cap {
            thrust = self.limits.thrust_cap;
            thrust_capped = true;
        }
        let ok = (axis > T::zero())
            & self.roll.usable(roll.u)
            & self.pitch.usable(pitch.u)
            & self.yaw.usable(yaw.u)
            & self.altitude.usable(altitude.u)
            & all_finite([thrust]);
        if !ok {
            if axis <= T::zero() {
                return Err(Error::ThrustAxisDegenerate { cos_phi_cos_theta: to_f64(cos_phi_cos_theta) });
            }
            return Err(self.command_error([roll.u, pitch.u, yaw.u, altitude.u]));
        }
        // Known good: commit.
        self.started = true;
        (self.roll_filter, self.pitch_filter) = filters_next;
        if let Some(feedback) = feedback_next {
            self.feedback = feedback;
            self.feedback_started = true;
        }
        self.last_target = Some((t, target));
        self.desired = [roll_desired, pitch_desired, yaw_desired, z_desired];
        Ok(TrackingCommand {
            input: Input { thrust, roll_force: roll.u, pitch_force: pitch.u, yaw_moment: yaw.u },
            tilt_limited,
            thrust_capped,
            cos_phi_cos_theta,
            horizontal_error,
            roll,
            pitch,
            yaw,
            altitude,
            roll_lever: self.nominal.arm_length,
            attitude: [roll_desired, pitch_desired, yaw_desired],
        })
    }

    /// The attitude channels on body axes (MODEL.md §9.3): e1, ξ, C1, KI per
    /// Euler angle, e2, C2, ks, ε and the estimates per body axis,
    ///
    /// ```text
    /// α  = η̇_d − C1 e1 − KI ξ           α' = η̈_d − C1 (W ω − η̇_d) − KI e1
    /// ω_d = W⁻¹ α     ω̇_d = Ẇ⁻¹ α + W⁻¹ α'     e2 = ω − ω_d
    /// v  = ω̇_d − Wᵀ e1 − C2 e2 − ks sat(e2/ε)    u = (v − θ̂ᵀY) / b̂
    /// ```
    ///
    /// with u per N of U2, U3 (τx/L, τy/L) and U4, b̂ = φ̂1, φ̂4, φ̂7 and the
    /// regressors of §9.3 (x: [ωy Ωr, ωy ωz, 1], y: [ωx Ωr, ωx ωz, 1] against
    /// φ5 = −Jr/Iy, z: [ωx ωy, 1]). The yaw error is wrapped into [−π, π].
    #[inline(always)]
    fn body_axes(
        &self,
        k: &EulerKinematics<T>,
        [roll_d, pitch_d, yaw_d]: [&Desired<T>; 3],
        eta: &Vector3<T>,
        eta_dot: &Vector3<T>,
        omega_r: T,
    ) -> (ChannelCommand<T, 3>, ChannelCommand<T, 3>, ChannelCommand<T, 2>) {
        let (gr, gp, gy) = (self.roll.gains(), self.pitch.gains(), self.yaw.gains());
        let c1 = Vector3::new(gr.position, gp.position, gy.position);
        let k_i = Vector3::new(gr.integral, gp.integral, gy.integral);
        let xi = Vector3::new(self.roll.xi, self.pitch.xi, self.yaw.xi);
        let e1 = Vector3::new(eta.x - roll_d.value, eta.y - pitch_d.value, wrap_angle(eta.z - yaw_d.value));
        let eta_dot_d = Vector3::new(roll_d.rate, pitch_d.rate, yaw_d.rate);
        let eta_ddot_d = Vector3::new(roll_d.accel, pitch_d.accel, yaw_d.accel);
        let alpha = eta_dot_d - c1.component_mul(&e1) - k_i.component_mul(&xi);
        let alpha_dot = eta_ddot_d - c1.component_mul(&(eta_dot - eta_dot_d)) - k_i.component_mul(&e1);
        let to_body = k.body_rates_matrix();
        let omega = to_body * eta_dot;
        let omega_d = to_body * alpha;
        let omega_d_dot = k.body_rates_matrix_rate(eta_dot) * alpha + to_body * alpha_dot;
        let e2 = omega - omega_d;
        let feedforward = omega_d_dot - k.euler_rates_matrix().tr_mul(&e1);
        let one = T::one();
        let roll = self.roll.law_from_errors(
            e1.x,
            e2.x,
            feedforward.x,
            SVector::from([omega.y * omega_r, omega.y * omega.z, one]),
        );
        let pitch = self.pitch.law_from_errors(
            e1.y,
            e2.y,
            feedforward.y,
            SVector::from([omega.x * omega_r, omega.x * omega.z, one]),
        );
        let yaw = self.yaw.law_from_errors(e1.z, e2.z, feedforward.z, Vector2::new(omega.x * omega.y, one));
        (roll, pitch, yaw)
    }

    /// The outer loop's adaptation alone, for a law whose attitude
    /// set-point and collective thrust fly someone else's attitude loop
    /// (see [`TrackingCommand`]): the altitude channel's estimates and
    /// integral with the thrust delivered, `applied_thrust` \[N\], and the x,
    /// y integrals; the attitude channels are left as they are (their
    /// torques are not this law's). `saturation.thrust` freezes the
    /// altitude channel, `roll`/`pitch` the x, y integrals, as in
    /// [`adapt`](Controller::adapt). Refused, changing nothing: a
    /// non-finite thrust, an overflow.
    pub fn adapt_outer_loop(
        &mut self,
        cmd: &TrackingCommand<T>,
        applied_thrust: T,
        saturation: &Saturation,
    ) -> Result<(), Error> {
        if !applied_thrust.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "applied thrust" });
        }
        let applied = Input { thrust: applied_thrust, ..cmd.input };
        self.adapt_checked(cmd, &applied, *saturation, false)
    }

    /// The tick's adaptation: every channel's step (the attitude channels'
    /// only with `attitude`) and the x, y integrals, committed together
    /// only when every value they leave is finite; otherwise nothing
    /// changes and the first channel that overflowed is named.
    #[inline(always)]
    fn adapt_checked(
        &mut self,
        cmd: &TrackingCommand<T>,
        applied: &Input<T>,
        saturation: Saturation,
        attitude: bool,
    ) -> Result<(), Error> {
        let dt = self.dt;
        let altitude_frozen = saturation.thrust | cmd.thrust_capped;
        let altitude = self.altitude.stepped(&cmd.altitude, cmd.cos_phi_cos_theta * applied.thrust, dt, altitude_frozen);
        let mut horizontal = self.horizontal_integral;
        let horizontal_frozen = cmd.tilt_limited | saturation.roll | saturation.pitch;
        if self.position_loop && !horizontal_frozen {
            for (xi, &e) in horizontal.iter_mut().zip(cmd.horizontal_error.iter()) {
                *xi += dt * e;
            }
        }
        let outer_sum = horizontal.iter().fold(altitude.sum(), |a, &b| a + b);
        let outer_finite = || altitude.is_finite() & all_finite(horizontal);
        if attitude {
            let roll = self.roll.stepped(&cmd.roll, applied.roll_force, dt, saturation.roll);
            let pitch = self.pitch.stepped(&cmd.pitch, applied.pitch_force, dt, saturation.pitch);
            let yaw = self.yaw.stepped(&cmd.yaw, applied.yaw_moment, dt, saturation.yaw);
            if !(roll.sum() + pitch.sum() + yaw.sum() + outer_sum).is_finite() {
                let finite = [roll.is_finite(), pitch.is_finite(), yaw.is_finite(), outer_finite()];
                if finite != [true; 4] {
                    return Err(Error::NonFiniteEstimate { channel: Channel::first_without(finite) });
                }
            }
            self.roll.commit(&roll);
            self.pitch.commit(&pitch);
            self.yaw.commit(&yaw);
        } else if !outer_sum.is_finite() && !outer_finite() {
            return Err(Error::NonFiniteEstimate { channel: Channel::Altitude });
        }
        self.altitude.commit(&altitude);
        self.horizontal_integral = horizontal;
        // What `diagnostics` reads, kept as it is (assembled on demand).
        self.last_errors = LastErrors {
            e1: [cmd.roll.e1, cmd.pitch.e1, cmd.yaw.e1, cmd.altitude.e1],
            e2: [cmd.roll.e2, cmd.pitch.e2, cmd.yaw.e2, cmd.altitude.e2],
            horizontal: cmd.horizontal_error,
            tilt_limited: cmd.tilt_limited,
            thrust_capped: cmd.thrust_capped,
        };
        Ok(())
    }
}

/// The last tick's errors and flags, from which `diagnostics` is assembled.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LastErrors<T> {
    /// e1 of roll, pitch, yaw, altitude.
    e1: [T; 4],
    /// e2 of roll, pitch, yaw, altitude.
    e2: [T; 4],
    /// x − x_d, y − y_d (low-passed).
    horizontal: [T; 2],
    tilt_limited: bool,
    thrust_capped: bool,
}

impl<T: Real> Tracking<T, crate::reference::Hold<T>> {
    /// The paper's law as the special case of the tracking law (MODEL.md
    /// §6.1): c1 = kI = ks = 0 and the rate gains c2, c4, c6, c8 of `gains`,
    /// no disturbance terms, no dead zone, no leakage, unbounded estimates,
    /// constant set-points and no outer loop. Reproduces
    /// [`AdaptiveBackstepping::paper`](crate::AdaptiveBackstepping::paper)
    /// to rounding.
    pub fn paper_special_case(
        estimates: Estimates<T>,
        gains: &Gains<T>,
        setpoint: Setpoint<T>,
        dt: T,
    ) -> Result<Self, Error> {
        fn off<T: Real, const N: usize>(b: T, theta: SVector<T, N>) -> Robust<T, N> {
            Robust { b_nominal: b, theta_nominal: theta, ..Robust::off() }
        }
        gains.validate()?;
        setpoint.validate()?;
        estimates.validate()?;
        positive("dt", dt)?;
        let (c, g, p) = (&gains.rate, ByChannel::split(gains.adaptation), ByChannel::split(estimates.values));
        let zero = T::zero();
        let tuning = |rate: T| ChannelGains {
            position: T::zero(),
            rate,
            integral: T::zero(),
            sliding: T::zero(),
            boundary_layer_inverse: T::one(),
        };
        let roll = ChannelLaw::new(
            Channel::Roll,
            tuning(c.roll),
            g.roll.0,
            extend(g.roll.1, zero).into(),
            off(p.roll.0, extend(p.roll.1, zero).into()),
        );
        let pitch = ChannelLaw::new(
            Channel::Pitch,
            tuning(c.pitch),
            g.pitch.0,
            extend(g.pitch.1, zero).into(),
            off(p.pitch.0, extend(p.pitch.1, zero).into()),
        );
        let yaw = ChannelLaw::new(
            Channel::Yaw,
            tuning(c.yaw),
            g.yaw.0,
            extend(g.yaw.1, zero).into(),
            off(p.yaw.0, extend(p.yaw.1, zero).into()),
        );
        let altitude = ChannelLaw::new(
            Channel::Altitude,
            tuning(c.altitude),
            g.altitude.0,
            g.altitude.1.into(),
            off(p.altitude.0, p.altitude.1.into()),
        );
        let hold = crate::reference::Hold::new(Vector3::new(T::zero(), T::zero(), setpoint.altitude), setpoint.yaw)?;
        let nominal = Params::paper();
        let limits =
            Limits { tan_tilt: T::zero(), cos_tilt: T::zero(), thrust_cap: T::zero(), thrust_floor: T::zero() };
        Ok(Self::assemble(
            roll,
            pitch,
            yaw,
            altitude,
            TrackingGains::default(),
            nominal,
            hold,
            dt,
            limits,
            false,
            [setpoint.roll, setpoint.pitch],
        ))
    }
}

impl<T: Real, R: Reference<T>> Controller<T> for Tracking<T, R> {
    type Command = TrackingCommand<T>;
    type Estimates = TrackingEstimates<T>;

    fn estimate_names(&self) -> &'static [&'static str] {
        &ESTIMATE_NAMES
    }

    fn dt(&self) -> T {
        self.dt
    }

    #[inline]
    fn command(&mut self, t: T, x: &State<T>, omega_r: T) -> Result<TrackingCommand<T>, Error> {
        self.tick_command(t, x, omega_r)
    }

    #[inline(always)]
    fn command_with_cos_tilt(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        cos_phi_cos_theta: T,
    ) -> Result<TrackingCommand<T>, Error> {
        self.tick_command_with(t, x, omega_r, cos_phi_cos_theta, true, None, None)
    }

    #[inline(always)]
    fn command_with_kinematics(
        &mut self,
        t: T,
        x: &State<T>,
        omega_r: T,
        kinematics: &EulerKinematics<T>,
    ) -> Result<TrackingCommand<T>, Error> {
        self.tick_command_with(t, x, omega_r, kinematics.trig.cos_tilt(), true, None, Some(kinematics))
    }

    #[inline(always)]
    fn command_finite(
        &mut self,
        t: T,
        x: crate::Finite<'_, T>,
        cos_phi_cos_theta: T,
    ) -> Result<TrackingCommand<T>, Error> {
        self.tick_command_with(t, x.state(), x.omega_r(), cos_phi_cos_theta, false, None, None)
    }

    fn input(cmd: &TrackingCommand<T>) -> Input<T> {
        cmd.input
    }

    /// [`TrackingCommand::attitude_setpoint`].
    fn attitude_setpoint(&self, cmd: &TrackingCommand<T>) -> Option<Vector3<T>> {
        Some(cmd.attitude_setpoint())
    }

    #[inline]
    fn adapt(&mut self, cmd: &TrackingCommand<T>, applied: &Input<T>, saturation: &Saturation) -> Result<(), Error> {
        if !applied.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "applied input" });
        }
        self.adapt_checked(cmd, applied, *saturation, true)
    }

    fn estimates(&self) -> TrackingEstimates<T> {
        Tracking::estimates(self)
    }

    fn diagnostics(&self) -> Diagnostics<T> {
        let l = &self.last_errors;
        let xi = [self.roll.xi, self.pitch.xi, self.yaw.xi, self.altitude.xi];
        let k_i = [self.gains.roll.k_i, self.gains.pitch.k_i, self.gains.yaw.k_i, self.gains.altitude.k_i];
        let half = lit::<T>(0.5);
        let mut lyapunov_tracking = T::zero();
        for (((&e1, &e2), &xi), &k_i) in l.e1.iter().zip(l.e2.iter()).zip(xi.iter()).zip(k_i.iter()) {
            lyapunov_tracking += half * (e1 * e1 + k_i * xi * xi + e2 * e2);
        }
        let ([r1, p1, y1, a1], [r2, p2, y2, a2], [ex, ey]) = (l.e1, l.e2, l.horizontal);
        let [xi_x, xi_y] = self.horizontal_integral;
        let [xr, xp, xy, xa] = xi;
        Diagnostics {
            tracking_error: [r1, p1, y1, a1, ex, ey],
            sliding_surface: [r2, p2, y2, a2, T::zero(), T::zero()],
            integral: [xr, xp, xy, xa, xi_x, xi_y],
            lyapunov_tracking,
            channels: [self.roll.status(), self.pitch.status(), self.yaw.status(), self.altitude.status()],
            tilt_limited: l.tilt_limited,
            thrust_capped: l.thrust_capped,
        }
    }

    fn on_bound(&self) -> bool {
        self.roll.status().on_bound
            | self.pitch.status().on_bound
            | self.yaw.status().on_bound
            | self.altitude.status().on_bound
    }

    fn reference_position(&self, t: T) -> Option<Vector3<T>> {
        match self.last_target {
            Some((at, position)) if at == t => Some(position),
            _ => Some(self.reference.target(t).position),
        }
    }
}

/// x wrapped into [−π, π].
#[inline(always)]
fn wrap_angle<T: Real>(x: T) -> T {
    let (pi, two_pi) = (T::pi(), T::two_pi());
    if x > pi || x < -pi {
        x - two_pi * ((x + pi) / two_pi).floor()
    } else {
        x
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::{Desired, Tracking, TrackingGains};
    use crate::kinematics::{AttitudeKinematics, EulerKinematics};
    use crate::reference::Hold;
    use crate::Params;

    /// MODEL.md §9.3's V̇ identity on the exact rigid body: with exact
    /// estimates, V = ½|e1|² + ½ξᵀKIξ + ½|e2|² has V̇ = −e1ᵀC1e1 − e2ᵀC2e2 −
    /// ks e2ᵀsat(e2/ε). V̇ is taken here by a central difference along the
    /// plant's own J ω̇ = τ − ω × Jω + Jr ω × (Ωr e3) (written from J, L and
    /// Jr, not from the law's regressors) and the references' motion, at
    /// tilts of 30°–40° where W(η) is far from I; §6.1's −e1 in place of
    /// −Wᵀe1 leaves e2ᵀ(Wᵀ − I)e1 in it.
    #[test]
    fn body_rate_law_makes_v_fall_at_its_rate() {
        let p = Params::<f64>::paper();
        let gains = TrackingGains::<f64>::default();
        let hold = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap();
        let mut law = Tracking::new(p, gains, hold, 1e-3).unwrap().with_kinematics(AttitudeKinematics::BodyRates);
        law.roll.xi = 0.02;
        law.pitch.xi = -0.01;
        law.yaw.xi = 0.03;
        let j = Vector3::new(p.inertia_x, p.inertia_y, p.inertia_z);
        let omega_r = 35.0;
        // η_d(t) = a + b t + c t²/2 per angle.
        let desired = |t: f64| {
            let d = |a: f64, b: f64, c: f64| Desired { value: a + b * t + 0.5 * c * t * t, rate: b + c * t, accel: c };
            [d(0.55, 0.3, -0.4), d(-0.6, -0.2, 0.5), d(1.0, 0.4, 0.1)]
        };
        let c1 = Vector3::new(gains.roll.c1, gains.pitch.c1, gains.yaw.c1);
        let c2 = Vector3::new(gains.roll.c2, gains.pitch.c2, gains.yaw.c2);
        let k_s = Vector3::new(gains.roll.k_s, gains.pitch.k_s, gains.yaw.k_s);
        let eps = Vector3::new(gains.roll.epsilon, gains.pitch.epsilon, gains.yaw.epsilon);
        let k_i = Matrix3::from_diagonal(&Vector3::new(gains.roll.k_i, gains.pitch.k_i, gains.yaw.k_i));
        for (eta, omega) in [
            (Vector3::new(0.52, -0.55, 0.9), Vector3::new(0.4, -0.3, 0.2)),
            (Vector3::new(0.7, -0.45, 1.2), Vector3::new(-0.8, 0.6, 0.5)),
            (Vector3::new(0.6, -0.7, 0.8), Vector3::new(0.1, 0.9, -0.7)),
        ] {
            // V and the plant's derivative at (t, η, ω, ξ).
            let v_and_rates = |t: f64, eta: &Vector3<f64>, omega: &Vector3<f64>, xi: &Vector3<f64>| {
                let mut l = law.clone();
                (l.roll.xi, l.pitch.xi, l.yaw.xi) = (xi.x, xi.y, xi.z);
                let k = EulerKinematics::of(eta).unwrap();
                let eta_dot = k.euler_rates(omega);
                let [r, q, y] = desired(t);
                let (cr, cp, cy) = l.body_axes(&k, [&r, &q, &y], eta, &eta_dot, omega_r);
                let e1 = Vector3::new(cr.e1, cp.e1, cy.e1);
                let e2 = Vector3::new(cr.e2, cp.e2, cy.e2);
                let torque = Vector3::new(p.arm_length * cr.u, p.arm_length * cp.u, cy.u);
                let jw = j.component_mul(omega);
                let gyro = omega.cross(&Vector3::new(0.0, 0.0, p.rotor_inertia * omega_r));
                let omega_dot = (torque - omega.cross(&jw) + gyro).component_div(&j);
                let v = 0.5 * (e1.norm_squared() + xi.dot(&(k_i * xi)) + e2.norm_squared());
                let sat = e2.component_div(&eps).map(|s| s.clamp(-1.0, 1.0));
                let rate =
                    -e1.dot(&c1.component_mul(&e1)) - e2.dot(&c2.component_mul(&e2)) - e2.dot(&k_s.component_mul(&sat));
                (v, eta_dot, omega_dot, e1, rate)
            };
            let xi = Vector3::new(0.02, -0.01, 0.03);
            let (_, eta_dot, omega_dot, e1, expected) = v_and_rates(0.3, &eta, &omega, &xi);
            let h = 1e-6;
            let at = |s: f64| {
                v_and_rates(0.3 + s * h, &(eta + eta_dot * s * h), &(omega + omega_dot * s * h), &(xi + e1 * s * h)).0
            };
            let numeric = (at(1.0) - at(-1.0)) / (2.0 * h);
            assert!((numeric - expected).abs() < 1e-5 * expected.abs().max(1.0), "V̇ {numeric} against {expected}");
            assert!(expected < 0.0);
        }
    }
}
