//! The set-point pre-filter: a limited second-order filter.

use nalgebra::Vector3;

use super::ReferencePoint;
use crate::error::{positive, Error};
use crate::real::lit;
use crate::Real;

/// The set-point pre-filter's settings (see [`Shaper`] for the filter).
///
/// Defaults: `omega_n` 2 rad/s, `zeta` 1, `max_speed_horizontal` 5 m/s,
/// `max_speed_vertical` 3 m/s, `max_accel` 3 m/s², `yaw_omega_n` 2 rad/s.
///
/// # Example
/// ```
/// use safb_core::Shaping;
/// let s = Shaping::<f64> { max_speed_horizontal: 2.0, ..Shaping::default() };
/// assert!(s.validate().is_ok());
/// assert!(Shaping::<f64> { zeta: 0.0, ..s }.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Shaping<T> {
    /// Natural frequency ωn of the position filter \[rad/s\].
    pub omega_n: T,
    /// Damping ratio ζ of the position filter \[1\] (1: critically damped).
    pub zeta: T,
    /// Limit on the norm of the horizontal (x, y) velocity \[m/s\].
    pub max_speed_horizontal: T,
    /// Limit on |ż| \[m/s\].
    pub max_speed_vertical: T,
    /// Limit on the norm of the horizontal (x, y) acceleration, and
    /// separately on |z̈| \[m/s²\].
    pub max_accel: T,
    /// Natural frequency of the yaw filter (critically damped, no limits) \[rad/s\].
    pub yaw_omega_n: T,
}

impl<T: Real> Default for Shaping<T> {
    fn default() -> Self {
        Self {
            omega_n: lit(2.0),
            zeta: lit(1.0),
            max_speed_horizontal: lit(5.0),
            max_speed_vertical: lit(3.0),
            max_accel: lit(3.0),
            yaw_omega_n: lit(2.0),
        }
    }
}

impl<T: Real> Shaping<T> {
    /// Every setting finite and > 0; the error names it
    /// (`"reference.shaping.omega_n"`, …).
    pub fn validate(&self) -> Result<(), Error> {
        positive("reference.shaping.omega_n", self.omega_n)?;
        positive("reference.shaping.zeta", self.zeta)?;
        positive("reference.shaping.max_speed_horizontal", self.max_speed_horizontal)?;
        positive("reference.shaping.max_speed_vertical", self.max_speed_vertical)?;
        positive("reference.shaping.max_accel", self.max_accel)?;
        positive("reference.shaping.yaw_omega_n", self.yaw_omega_n)?;
        Ok(())
    }
}

/// The set-point pre-filter: its [`Shaping`] and its state (p, v, ψ, ψ̇).
///
/// One tick of length dt towards the target (p_t, ψ_t), semi-implicit Euler:
///
/// ```text
/// a        = ωn²·(p_t − p) − 2ζωn·v
///            limit a:      ‖(a_x, a_y)‖ ≤ max_accel,   |a_z| ≤ max_accel   (scaled / clamped)
/// v_new    = v + a·dt
///            limit v_new:  ‖(v_x, v_y)‖ ≤ max_speed_horizontal,  |v_z| ≤ max_speed_vertical
/// a_app    = (v_new − v)/dt        (= a when no speed limit is active; re-limited as a was,
///                                    which removes rounding only)
/// v_new    = v + a_app·dt
/// p_new    = p + v_new·dt
///
/// ψ̈        = ωψ²·(ψ_t − ψ) − 2ωψ·ψ̇      (ωψ = yaw_omega_n, critically damped, no limits)
/// ψ̇_new    = ψ̇ + ψ̈·dt
/// ψ_new    = ψ + ψ̇_new·dt
/// ```
///
/// [`step`](Self::step) returns the state *before* the tick, (p, v, a_app,
/// ψ, ψ̇, ψ̈), then advances: integrating the returned accelerations by
/// semi-implicit Euler reproduces the returned velocities and positions
/// (to the rounding of those same operations). The speed limits hold on
/// every returned velocity and the acceleration limits on every returned
/// acceleration (the speed limit is a projection onto a ball, which never
/// lengthens a step). Yaw is not wrapped: the filter goes to ψ_t literally.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Shaper, Shaping};
/// let mut f = Shaper::new(Shaping::<f64>::default())?;
/// f.reset(Vector3::zeros(), 0.0);
/// let target = Vector3::new(2.0, 0.0, 0.0);
/// let first = f.step(target, 0.0, 0.01);
/// assert_eq!(first.position, Vector3::zeros()); // the state before the tick
/// assert_eq!(first.acceleration.x, 3.0);         // ωn²·2 = 8, limited to 3
/// for _ in 0..1000 {
///     f.step(target, 0.0, 0.01);
/// }
/// assert!((f.position() - target).norm() < 1e-3);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaper<T: Real> {
    settings: Shaping<T>,
    position: Vector3<T>,
    velocity: Vector3<T>,
    yaw: T,
    yaw_rate: T,
}

impl<T: Real> Shaper<T> {
    /// A filter with validated `settings`, at rest at the origin with yaw 0
    /// (call [`reset`](Self::reset) to start it at the vehicle).
    pub fn new(settings: Shaping<T>) -> Result<Self, Error> {
        settings.validate()?;
        Ok(Self {
            settings,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            yaw: T::zero(),
            yaw_rate: T::zero(),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Shaping<T> {
        &self.settings
    }

    /// Restart at `position` \[m\] and `yaw` \[rad\], at rest.
    pub fn reset(&mut self, position: Vector3<T>, yaw: T) {
        self.position = position;
        self.velocity = Vector3::zeros();
        self.yaw = yaw;
        self.yaw_rate = T::zero();
    }

    /// The filter's position p \[m\].
    pub fn position(&self) -> Vector3<T> {
        self.position
    }

    /// The filter's velocity v \[m/s\].
    pub fn velocity(&self) -> Vector3<T> {
        self.velocity
    }

    /// The filter's yaw ψ \[rad\].
    pub fn yaw(&self) -> T {
        self.yaw
    }

    /// The filter's yaw rate ψ̇ \[rad/s\].
    pub fn yaw_rate(&self) -> T {
        self.yaw_rate
    }

    /// The state before the tick (with the accelerations applied over it),
    /// then one tick of `dt` \[s\] towards `target_position` \[m\] and
    /// `target_yaw` \[rad\] (the filter of [`Shaper`]). If `dt` is not finite
    /// and > 0 the filter does not advance; the point returned then carries
    /// the limited commanded acceleration a.
    pub fn step(&mut self, target_position: Vector3<T>, target_yaw: T, dt: T) -> ReferencePoint<T> {
        let s = self.settings;
        let two = lit::<T>(2.0);
        let (p, v, yaw, yaw_rate) = (self.position, self.velocity, self.yaw, self.yaw_rate);

        let mut a = (target_position - p) * (s.omega_n * s.omega_n) - v * (two * s.zeta * s.omega_n);
        limit_xy(&mut a, s.max_accel);
        a.z = clamp_abs(a.z, s.max_accel);

        let w = s.yaw_omega_n;
        let yaw_accel = w * w * (target_yaw - yaw) - two * w * yaw_rate;

        let point = |acceleration| ReferencePoint { position: p, velocity: v, acceleration, yaw, yaw_rate, yaw_accel };
        if !(dt > T::zero() && dt.is_finite()) {
            return point(a);
        }

        let mut v_new = v + a * dt;
        let limited_xy = limit_xy(&mut v_new, s.max_speed_horizontal);
        let limited_z = v_new.z.abs() > s.max_speed_vertical;
        v_new.z = clamp_abs(v_new.z, s.max_speed_vertical);
        let mut a_applied = a;
        if limited_xy || limited_z {
            a_applied = (v_new - v) / dt;
            limit_xy(&mut a_applied, s.max_accel);
            a_applied.z = clamp_abs(a_applied.z, s.max_accel);
        }
        let v_new = v + a_applied * dt;
        self.velocity = v_new;
        self.position = p + v_new * dt;

        self.yaw_rate = yaw_rate + yaw_accel * dt;
        self.yaw = yaw + self.yaw_rate * dt;
        point(a_applied)
    }
}

/// Scale (x, y) down to norm `max` if longer; whether it was.
fn limit_xy<T: Real>(v: &mut Vector3<T>, max: T) -> bool {
    let n = v.x.hypot(v.y);
    if n > max {
        let k = max / n;
        v.x *= k;
        v.y *= k;
        true
    } else {
        false
    }
}

/// `x` clamped to [−max, max] (NaN passes through).
fn clamp_abs<T: Real>(x: T, max: T) -> T {
    if x > max {
        max
    } else if x < -max {
        -max
    } else {
        x
    }
}
