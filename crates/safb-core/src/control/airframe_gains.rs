//! Defaults from the airframe (MODEL.md §9.4): the tracking law's and the
//! baseline's gains as one documented rule of an airframe's inertia, lever
//! arms, thrust limit and motor time constant
//! ([`TrackingGains::for_airframe`], [`PidGains::for_airframe`]).

use super::pid::PidGains;
use super::tracking::{ChannelTuning, TrackingGains};
use crate::airframe::Airframe;
use crate::error::{non_negative, positive, Error};
use crate::params::{Params, DEFAULT_THRUST_TO_WEIGHT};
use crate::real::{lit, to_f64};
use crate::Real;

/// U1 ≤ this × the maximum thrust.
const THRUST_CAP: f64 = 0.9;
/// The weight, as a multiple of the nominal, the capped thrust still holds at the cone's edge.
const HELD_WEIGHT: f64 = 1.5;
/// The cone's ceiling \[deg\].
const TILT_CEILING_DEG: f64 = 35.0;
/// ω_att ≤ this / τ_m \[rad\].
const MOTOR_PHASE: f64 = 0.72;
/// ω_att ≤ this \[rad/s\].
const ATTITUDE_CEILING: f64 = 25.0;
/// The command filter's ωn over ω_att.
const FILTER_RATIO: f64 = 2.5;
/// ωn ≤ this × the motor bound 0.72/τ_m.
const FILTER_MOTOR: f64 = 1.5;
/// ω_att at which §6.4's attitude gains hold (s = 1) \[rad/s\].
const REFERENCE_ATTITUDE: f64 = 10.0;
/// ω_out over ω_att.
const OUTER_RATIO: f64 = 0.25;
/// ω_out ≤ this \[rad/s\].
const OUTER_CEILING: f64 = 3.0;
/// The horizontal kI over ω_out².
const OUTER_INTEGRAL: f64 = 0.16;
/// a ≤ this × (0.72/τ_m) / 10: the altitude poles (≈ 2a rad/s) stay below 0.4 of the motor bound 0.72/τ_m.
const ALTITUDE_MOTOR: f64 = 2.0;
/// a ≤ this × √(T/W − 1).
const ALTITUDE_CEILING: f64 = 2.0;
/// The indices of b̂ of roll, pitch and yaw (φ1, φ4, φ7) in the adaptation rates.
const ATTITUDE_B: [usize; 3] = [0, 3, 6];
/// The index of φ10 = 1/m in the adaptation rates.
const MASS: usize = 9;
/// The baseline's tilt ceiling \[deg\] (PX4's, §7).
const PID_TILT_CEILING_DEG: f64 = 45.0;

/// The thrust-to-weight ratio T/W the laws' thrust and torque limits are
/// designed for, by one rule: the airframe's 4 k_f Ωmax²/(m g) when there is
/// one ([`Airframe::thrust_to_weight`]), else that of the rotor limit of
/// `params` (4 b Ωmax²/(m g)), else [`DEFAULT_THRUST_TO_WEIGHT`]. §9.4's
/// rule reads it ([`TrackingGains::for_airframe`]: `thrust_to_weight`,
/// the thrust cap and the disturbance bounds; [`PidGains::for_airframe`]:
/// `thrust_max`); the gains' defaults are the default ratio.
///
/// ```
/// use safb_core::{design_thrust_to_weight, Airframe, Params, DEFAULT_THRUST_TO_WEIGHT};
/// let cf = Airframe::<f64>::crazyflie();
/// assert_eq!(design_thrust_to_weight(Some(&cf), &Params::paper()), cf.thrust_to_weight());
/// let limited = Params::<f64>::paper().with_thrust_to_weight(3.0);
/// assert!((design_thrust_to_weight(None, &limited) - 3.0).abs() < 1e-12);
/// assert_eq!(design_thrust_to_weight(None, &Params::<f64>::paper()), DEFAULT_THRUST_TO_WEIGHT);
/// ```
pub fn design_thrust_to_weight<T: Real>(airframe: Option<&Airframe<T>>, params: &Params<T>) -> T {
    match (airframe, params.max_rotor_speed) {
        (Some(a), _) => a.thrust_to_weight(),
        (None, Some(w)) => lit::<T>(4.0) * params.thrust_factor * w * w / (params.mass * params.gravity),
        (None, None) => lit(DEFAULT_THRUST_TO_WEIGHT),
    }
}

/// Every intermediate value of the rule.
#[derive(Debug, Clone, Copy)]
struct Bandwidths<T> {
    /// T/W.
    thrust_to_weight: T,
    /// The tracking law's cone \[rad\].
    tilt_max: T,
    /// ω_att \[rad/s\].
    attitude: T,
    /// s = ω_att / 10.
    scale: T,
    /// ω_out \[rad/s\].
    outer: T,
    /// ω_out / 2.5, the outer loop's ratio to the reference vehicle's.
    outer_scale: T,
    /// a, the altitude channel's scale.
    altitude_scale: T,
    /// a_PID = min(1, (0.72/τ_m)/10), the baseline's altitude scale (§7's z loop, slowed only by slow motors).
    pid_altitude_scale: T,
    /// ωn, the command filters' natural frequency \[rad/s\].
    filter: T,
    /// κ = 1 − ω_att τ_m/0.72, the scale of the attitude channels' b̂ rates.
    lag_margin: T,
}

fn bandwidths<T: Real>(airframe: &Airframe<T>) -> Result<Bandwidths<T>, Error> {
    let one = T::one();
    positive("gravity", airframe.gravity)?;
    positive("mass", airframe.mass)?;
    let ix = positive("inertia.x", airframe.inertia.x)?;
    let iy = positive("inertia.y", airframe.inertia.y)?;
    let kf = positive("thrust_coefficient", airframe.thrust_coefficient)?;
    let w_max = positive("max_rotor_speed", airframe.max_rotor_speed)?;
    let tau = non_negative("motor_time_constant", airframe.motor_time_constant)?;
    let (roll_lever, pitch_lever) = (airframe.roll_lever(), airframe.pitch_lever());
    let lever = roll_lever.min(pitch_lever);
    if !(lever.is_finite() && lever > T::zero()) {
        return Err(Error::InvalidParameter {
            name: "rotors",
            value: to_f64(lever),
            requirement: "a roll and a pitch lever, finite and > 0 (rotors off both body axes)",
        });
    }

    let rotor_thrust = kf * w_max * w_max;
    let thrust_to_weight = design_thrust_to_weight(Some(airframe), &airframe.params());
    let held = lit::<T>(HELD_WEIGHT) / (lit::<T>(THRUST_CAP) * thrust_to_weight);
    if !(thrust_to_weight.is_finite() && held < one) {
        return Err(Error::InvalidParameter {
            name: "thrust_to_weight",
            value: to_f64(thrust_to_weight),
            requirement: "finite and > 5/3: at 0.9 of the maximum thrust the cone must still hold 1.5 x the weight (MODEL.md 9.4)",
        });
    }
    let tilt_max = lit::<T>(TILT_CEILING_DEG.to_radians()).min(held.acos());

    let authority = lit::<T>(2.0) * rotor_thrust * (roll_lever / ix).min(pitch_lever / iy);
    let by_authority = (lit::<T>(2.0) * authority / tilt_max).sqrt() / lit::<T>(FILTER_RATIO);
    let (inertia, value) = if roll_lever / ix <= pitch_lever / iy { ("inertia.x", ix) } else { ("inertia.y", iy) };
    usable(inertia, value, by_authority)?;
    let mut attitude = lit::<T>(ATTITUDE_CEILING).min(by_authority);
    let mut altitude_scale = lit::<T>(ALTITUDE_CEILING) * (thrust_to_weight - one).sqrt();
    let mut pid_altitude_scale = one;
    let mut filter = lit::<T>(FILTER_RATIO) * attitude;
    let mut lag_margin = one;
    if tau > T::zero() {
        let motor = usable("motor_time_constant", tau, lit::<T>(MOTOR_PHASE) / tau)?;
        attitude = attitude.min(motor);
        altitude_scale = altitude_scale.min(lit::<T>(ALTITUDE_MOTOR) * motor / lit::<T>(REFERENCE_ATTITUDE));
        pid_altitude_scale = pid_altitude_scale.min(motor / lit::<T>(REFERENCE_ATTITUDE));
        filter = (lit::<T>(FILTER_RATIO) * attitude).min(lit::<T>(FILTER_MOTOR) * motor);
        lag_margin = (one - attitude / motor).max(T::zero());
    }
    let scale = attitude / lit::<T>(REFERENCE_ATTITUDE);
    let outer = (lit::<T>(OUTER_RATIO) * attitude).min(lit(OUTER_CEILING));
    let outer_scale = outer / lit::<T>(OUTER_RATIO * REFERENCE_ATTITUDE);
    Ok(Bandwidths {
        thrust_to_weight,
        tilt_max,
        attitude,
        scale,
        outer,
        outer_scale,
        altitude_scale,
        pid_altitude_scale,
        filter,
        lag_margin,
    })
}

/// A bandwidth ω \[rad/s\] the gains can be built from: > 0 with ω³ a
/// normal float or +∞ (so kI ∝ ω² and the closed loop's c2·kI ∝ ω³ do not
/// underflow to 0), else the named airframe field that made it so.
fn usable<T: Real>(name: &'static str, value: T, omega: T) -> Result<T, Error> {
    let cube = omega * omega * omega;
    if cube > T::zero() && (cube.is_zero_or_normal() || !cube.is_finite()) {
        Ok(omega)
    } else {
        Err(Error::InvalidParameter {
            name,
            value: to_f64(value),
            requirement: "small enough that the attitude bandwidth it allows has a normal cube in rad^3/s^3",
        })
    }
}

/// A channel's tuning time-scaled by `s`: c1, c2 (1/s) and ks × s, kI
/// (1/s²) × s², ε as given.
fn time_scaled<T: Real>(tuning: ChannelTuning<T>, s: T) -> ChannelTuning<T> {
    ChannelTuning { c1: tuning.c1 * s, c2: tuning.c2 * s, k_i: tuning.k_i * s * s, k_s: tuning.k_s * s, ..tuning }
}

impl<T: Real> TrackingGains<T> {
    /// The tracking law's defaults for an airframe (MODEL.md §9.4): §6.4's
    /// gains, flown on the paper's vehicle without motor lag, carried to
    /// another vehicle by one rule of its inertia, lever arms, thrust limit
    /// and motor time constant.
    ///
    /// # The rule
    ///
    /// ```text
    /// T/W      = 4 k_f Ωmax² / (m g)                         thrust cap 0.9 of the maximum
    /// tilt_max = min(35°, acos(1.5 / (0.9 T/W)))             the cap still holds 1.5 × the weight
    /// α        = 2 k_f Ωmax² min(|r_y|/Ix, |r_x|/Iy)         full-range angular acceleration, weaker axis
    /// ω_att    = min(0.72/τ_m, 25 rad/s, √(2α/tilt_max)/2.5)  (τ_m = 0: no motor term)
    /// s        = ω_att / 10
    /// ω_out    = min(0.25 ω_att, 3 rad/s)
    /// a        = min(2 √(T/W − 1), 2 (0.72/τ_m) / 10)         (τ_m = 0: the first term)
    ///
    /// roll, pitch   c1 10s, c2 12s, kI 20s², ks 1.0s      (§6.4 time-scaled by s)
    /// yaw           c1 4s,  c2 5s,  kI 4s²,  ks 0.5s
    /// altitude      c1 2a,  c2 2a,  kI 1a²,  ks 0.2a
    /// x, y          c1 = c2 = ω_out, kI 0.16 ω_out²
    /// command filters ωn = min(2.5 ω_att, 1.5 · 0.72/τ_m), ζ = 1   (τ_m = 0: 2.5 ω_att)
    /// adaptation    r of φ1, φ4, φ7 × κ,  κ = 1 − ω_att τ_m/0.72;  r of φ10 × a²
    /// tilt_max as above, thrust_to_weight the airframe's, thrust_cap 0.9
    /// ```
    ///
    /// (r_x, r_y: the largest |x|, |y| of a rotor hub,
    /// [`Airframe::pitch_lever`], [`Airframe::roll_lever`].)
    ///
    /// # Why
    ///
    /// - **Motor lag bounds the attitude bandwidth.** A first-order motor
    ///   lags by atan(0.72) ≈ 36° at 0.72/τ_m; the attitude loop stays
    ///   below that, and below 25 rad/s, where the command filter's noise
    ///   gain ωn² (MODEL.md §6.3) is 6 × §6.4's.
    /// - **The authority term keeps the command filter's first kick inside
    ///   what the rotors can give.** A tilt step through the filter asks at
    ///   once for about ωn²·tilt_max; with ωn = 2.5 ω_att the term keeps
    ///   that at most 2α. α is 2 k_f Ωmax² times the lever over the
    ///   inertia (one side's rotors at Ωmax against the other's at rest on
    ///   an X frame), on both body axes, the weaker ruling.
    /// - **On slow motors the command filter sits at 1.5 × the motor bound**
    ///   (below 2.5 ω_att once the motor bounds ω_att): a tilt step asks at
    ///   once for ωn²·tilt, which the motors deliver τ_m late, and the
    ///   attitude loop overshoots in proportion; a slower filter keeps the
    ///   cone without a slower attitude loop.
    /// - **Behind a motor lag b̂ adapts less** (MODEL.md §9.5's γ scaling):
    ///   the lag makes every fast transient read as a weaker b (the rate
    ///   lags the command, e2·u < 0), and the gradient drives b̂ of roll,
    ///   pitch and yaw to their lower bounds. κ is the share of the motor's
    ///   phase budget the attitude loop leaves unused: 1 without lag, 0 where
    ///   the motor bounds ω_att (the integrators and d̂ then carry an
    ///   inertia error).
    /// - **The mass estimate keeps pace with the altitude loop**: φ10 = 1/m
    ///   (the outer loop's m̂ too) adapts at §9.5's rate × a², the altitude
    ///   channel's time scale squared, so a heavier vehicle's thrust is
    ///   right within the altitude loop's own settling time.
    /// - **The outer loop sits a fixed ratio below**: a quarter of the
    ///   attitude bandwidth, at most 3 rad/s.
    /// - **The altitude channel** acts through the thrust, not through the
    ///   attitude loop, so the outer ratio does not apply to it: §6.4's
    ///   gains (poles −1.77 ± 1.12j and −0.46) time-scaled by a. The thrust
    ///   term 2 √(T/W − 1) grows with the margin above hover (a = 2 at T/W
    ///   2, the paper's); the motor term keeps the fastest pole, ≈ 2.1 a,
    ///   under 0.3/τ_m. On the Crazyflie a = 1.95 (rotorpy's hover step
    ///   settles into 5 cm in 1.70 s, against 2.62 s at a = 1).
    /// - ks is scaled by s, not s²: ε stays §6.4's, and the sliding term's
    ///   slope inside the boundary layer, ks/ε, adds to c2 and keeps its
    ///   ratio to it.
    /// - The yaw authority (k_m) does not enter: yaw set-points are shaped
    ///   and the mixer gives way on yaw first, so a yaw demand beyond it
    ///   saturates yaw alone.
    ///
    /// Everything else — ε, the other adaptation rates, the dead zones, the
    /// leakage, the bounds, the feedback low-pass, the thrust floor — is
    /// [`TrackingGains::default`]'s. The outputs are continuous in the
    /// airframe, and a slower motor or more inertia never gives a faster
    /// attitude loop. On the paper's vehicle (T/W 2, τ_m 0, a = 2) α ≈ 195.5
    /// rad/s², the cone is acos(1.5/1.8) ≈ 33.56° and ω_att ≈ 10.34 rad/s:
    /// s ≈ 1.034, §6.4's attitude gains within 3.4 % (6.8 % on kI), κ = 1
    /// and φ10's rate 0.4 (a² = 4 × §9.5's). Its
    /// faster outer loop (2.58 rad/s) tracks §8's figure-8 and wind more
    /// closely than [`TrackingGains::default`], for more attitude effort
    /// under noise (docs/STUDY.md has §8's studies on each airframe).
    ///
    /// # Refused
    ///
    /// By the field's name, where the rule has no meaning: a non-finite or
    /// non-positive `gravity`, `mass`, `inertia.x`, `inertia.y`,
    /// `thrust_coefficient` or `max_rotor_speed`; a negative or non-finite
    /// `motor_time_constant`; no rotor off one of the body axes
    /// (`"rotors"`); T/W ≤ 5/3 (`"thrust_to_weight"`: at 0.9 of the maximum
    /// thrust such a vehicle cannot hold 1.5 × its weight even level, and
    /// acos(1.5/(0.9 T/W)) is undefined); an inertia or a motor time
    /// constant so large that the gains would underflow to 0. The result
    /// passes [`TrackingGains::validate`].
    ///
    /// ```
    /// use safb_core::{Airframe, TrackingGains};
    /// let g = TrackingGains::<f64>::for_airframe(&Airframe::paper())?;
    /// assert!((g.roll.c1 - 10.34).abs() < 0.01); // §6.4's 10, within 3.4 %
    /// assert!((g.tilt_max.to_degrees() - 33.56).abs() < 0.01);
    /// let cf = TrackingGains::<f64>::for_airframe(&Airframe::crazyflie())?;
    /// assert!((cf.roll.c1 - 10.0).abs() < 1e-9); // 0.72 / 72 ms
    /// assert!((cf.command_filter_omega - 15.0).abs() < 1e-9); // 1.5 × 0.72 / 72 ms
    /// assert_eq!(cf.adaptation_rate[0], 0.0); // κ = 0: the motor bounds ω_att
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    pub fn for_airframe(airframe: &Airframe<T>) -> Result<Self, Error> {
        let b = bandwidths(airframe)?;
        let d = Self::default();
        let horizontal = ChannelTuning {
            c1: b.outer,
            c2: b.outer,
            k_i: lit::<T>(OUTER_INTEGRAL) * b.outer * b.outer,
            ..d.horizontal
        };
        let mut adaptation_rate = d.adaptation_rate;
        for k in ATTITUDE_B {
            if let Some(r) = adaptation_rate.get_mut(k) {
                *r *= b.lag_margin;
            }
        }
        if let Some(r) = adaptation_rate.get_mut(MASS) {
            *r *= b.altitude_scale * b.altitude_scale;
        }
        let gains = Self {
            roll: time_scaled(d.roll, b.scale),
            pitch: time_scaled(d.pitch, b.scale),
            yaw: time_scaled(d.yaw, b.scale),
            altitude: time_scaled(d.altitude, b.altitude_scale),
            horizontal,
            tilt_max: b.tilt_max,
            thrust_to_weight: b.thrust_to_weight,
            thrust_cap: lit(THRUST_CAP),
            command_filter_omega: b.filter,
            command_filter_zeta: T::one(),
            adaptation_rate,
            ..d
        };
        gains.validate()?;
        Ok(gains)
    }
}

impl<T: Real> PidGains<T> {
    /// The baseline's defaults for an airframe (MODEL.md §9.4), so that the
    /// comparison with [`TrackingGains::for_airframe`] stays fair: §7's
    /// gains ([`PidGains::default`]) time-scaled by the same ratios of its
    /// rule — s = ω_att/10 for the attitude and rate
    /// loops, o = ω_out/2.5 for the x, y position and velocity loops, the
    /// altitude scale a_PID = min(1, (0.72/τ_m)/10) for z (§7's z loop, already
    /// faster than §6.4's, slowed only by slow motors) — each gain and limit
    /// by its time dimension:
    ///
    /// ```text
    /// attitude P, rate P, rate limits            × s     (1/s, rad/s)
    /// rate I, rate integrator limits             × s²    (1/s², rad/s²)
    /// position P, velocity P  (x, y | z)         × o | a_PID
    /// velocity I              (x, y | z)         × o² | a_PID²
    /// tilt_max   = min(45°, acos(√2 / (T/W)))    (§7's 45° at T/W 2: the full thrust holds √2 × the weight at the limit)
    /// thrust_max = T/W
    /// ```
    ///
    /// The D terms (dimensionless as the cascade applies them), the
    /// derivative low-passes, the speed limits, the z-integrator clamp and
    /// the thrust floor are §7's. On the paper's vehicle s = o ≈ 1.034 and
    /// a_PID = 1: §7's values within 3.4 % (6.8 % on the I gains). The result
    /// passes [`PidGains::validate`]; an airframe is refused as by
    /// [`TrackingGains::for_airframe`], with the same error.
    ///
    /// ```
    /// use safb_core::{Airframe, PidGains};
    /// let g = PidGains::<f64>::for_airframe(&Airframe::paper())?;
    /// assert!((g.rate_p[0] / 25.0 - 1.034).abs() < 1e-3);
    /// assert!((g.tilt_max.to_degrees() - 45.0).abs() < 1e-9);
    /// assert!((g.thrust_max - 2.0).abs() < 1e-12);
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    pub fn for_airframe(airframe: &Airframe<T>) -> Result<Self, Error> {
        let b = bandwidths(airframe)?;
        let d = Self::default();
        let (s, o, a) = (b.scale, b.outer_scale, b.pid_altitude_scale);
        let by = |[x, y, z]: [T; 3], [kx, ky, kz]: [T; 3]| [x * kx, y * ky, z * kz];
        let (attitude, outer) = ([s; 3], [o, o, a]);
        let square = |[x, y, z]: [T; 3]| [x * x, y * y, z * z];
        let tilt = lit::<T>(2.0).sqrt() / b.thrust_to_weight;
        let gains = Self {
            position_p: by(d.position_p, outer),
            velocity_p: by(d.velocity_p, outer),
            velocity_i: by(d.velocity_i, square(outer)),
            tilt_max: lit::<T>(PID_TILT_CEILING_DEG.to_radians()).min(tilt.acos()),
            thrust_max: b.thrust_to_weight,
            attitude_p: by(d.attitude_p, attitude),
            rate_limit: by(d.rate_limit, attitude),
            rate_p: by(d.rate_p, attitude),
            rate_i: by(d.rate_i, square(attitude)),
            rate_integral_limit: by(d.rate_integral_limit, square(attitude)),
            ..d
        };
        gains.validate()?;
        Ok(gains)
    }
}
