//! External disturbances: a constant (or step) force and torque, plus a
//! seeded Gauss–Markov gust.

use nalgebra::Vector3;

use crate::error::{finite, non_negative, positive, Error};
use crate::gaussian::NormalStream;
use crate::Real;

/// What acts on the vehicle besides gravity and the rotors over one tick.
///
/// Default: zero force, zero torque.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Wrench<T: Real> {
    /// Force on the centre of mass \[N\], inertial frame (z up).
    pub force: Vector3<T>,
    /// Torque about the body x, y, z axes [N·m], body frame.
    pub torque: Vector3<T>,
}

impl<T: Real> Default for Wrench<T> {
    /// Zero force and torque.
    fn default() -> Self {
        Self { force: Vector3::zeros(), torque: Vector3::zeros() }
    }
}

impl<T: Real> Wrench<T> {
    /// `true` when every force and torque component is 0.
    pub fn is_zero(&self) -> bool {
        self.force == Vector3::zeros() && self.torque == Vector3::zeros()
    }
}

/// A random gust: each inertial force axis and each body torque axis an
/// independent first-order Gauss–Markov process (white noise through a
/// first-order low-pass filter of time constant τ), discretised exactly
/// over the tick dt and started from its stationary distribution:
///
/// ```text
/// ġ = −g/τ + w(t)                          (continuous time, w white)
/// a = exp(−dt/τ)
/// g₀     = σ · n₀                          (stationary start)
/// gₖ₊₁   = a · gₖ + σ · sqrt(1 − a²) · nₖ₊₁
/// E[gₖ] = 0,  Var[gₖ] = σ²,  Corr[gₖ, gₖ₊ⱼ] = aʲ   for every k
/// ```
///
/// with nₖ independent standard normals from a
/// [`NormalStream`](crate::NormalStream) of `seed`, six per tick in the
/// fixed order force x, y, z, torque x, y, z. a is computed in `T`
/// (nalgebra's `exp`): with `f32` and dt/τ below about 6·10⁻⁸, a rounds to
/// 1 and the gust stays at g₀.
///
/// Default: σ = 0 on both (no gust), τ = 1 s, seed 0.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Gust<T> {
    /// σ of the force on each inertial axis \[N\] (stationary standard deviation), ≥ 0.
    pub force: T,
    /// σ of the torque about each body axis [N·m] (stationary standard deviation), ≥ 0.
    pub torque: T,
    /// τ, the correlation time of the filter \[s\], > 0.
    pub time_constant: T,
    /// Seed of the gust's [`NormalStream`](crate::NormalStream).
    pub seed: u64,
}

impl<T: Real> Default for Gust<T> {
    /// σ = 0 on force and torque, τ = 1 s, seed 0.
    fn default() -> Self {
        Self { force: T::zero(), torque: T::zero(), time_constant: T::one(), seed: 0 }
    }
}

impl<T: Real> Gust<T> {
    /// σ's finite and ≥ 0, τ finite and > 0; the error names the field
    /// (`"gust.force"`, `"gust.torque"`, `"gust.time_constant"`).
    pub fn validate(&self) -> Result<(), Error> {
        non_negative("gust.force", self.force)?;
        non_negative("gust.torque", self.torque)?;
        positive("gust.time_constant", self.time_constant)?;
        Ok(())
    }

    /// `true` when both σ's are 0.
    pub fn is_off(&self) -> bool {
        self.force == T::zero() && self.torque == T::zero()
    }
}

/// An external disturbance: a constant wrench switched on at `start_time`
/// and an optional [`Gust`] acting from the start.
///
/// ```text
/// W(t) = [t ≥ start_time] · (force, torque) + gust(t)
/// ```
///
/// `start_time = 0` gives a constant disturbance from the start, > 0 a
/// step. Default: none (zero constant part, start 0, no gust).
///
/// ```
/// use nalgebra::Vector3;
/// use safb_core::{Disturbance, DisturbanceProcess};
/// let step = Disturbance::<f64> { force: Vector3::new(0.5, 0.0, 0.0), start_time: 1.0, ..Default::default() };
/// let mut w = DisturbanceProcess::new(step, 0.001)?;
/// assert!(w.next(0.999).is_zero());
/// assert_eq!(w.next(1.0).force.x, 0.5);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct Disturbance<T: Real> {
    /// Constant force \[N\], inertial frame.
    pub force: Vector3<T>,
    /// Constant torque about the body x, y, z axes [N·m].
    pub torque: Vector3<T>,
    /// When the constant part starts acting \[s\], ≥ 0: it acts for t ≥ start_time.
    pub start_time: T,
    /// The random part, if any.
    pub gust: Option<Gust<T>>,
}

impl<T: Real> Default for Disturbance<T> {
    /// No disturbance.
    fn default() -> Self {
        Self { force: Vector3::zeros(), torque: Vector3::zeros(), start_time: T::zero(), gust: None }
    }
}

impl<T: Real> Disturbance<T> {
    /// Force and torque components finite, `start_time` finite and ≥ 0,
    /// the gust valid. The error names the field (`"disturbance.force.x"`,
    /// `"disturbance.torque.z"`, `"disturbance.start_time"`, `"gust.…"`).
    pub fn validate(&self) -> Result<(), Error> {
        finite("disturbance.force.x", self.force.x)?;
        finite("disturbance.force.y", self.force.y)?;
        finite("disturbance.force.z", self.force.z)?;
        finite("disturbance.torque.x", self.torque.x)?;
        finite("disturbance.torque.y", self.torque.y)?;
        finite("disturbance.torque.z", self.torque.z)?;
        non_negative("disturbance.start_time", self.start_time)?;
        if let Some(gust) = &self.gust {
            gust.validate()?;
        }
        Ok(())
    }

    /// `true` when the constant part is zero and there is no gust (or one
    /// with both σ's 0): every wrench it produces is zero.
    pub fn is_off(&self) -> bool {
        let constant_off = self.force == Vector3::zeros() && self.torque == Vector3::zeros();
        constant_off && self.gust.as_ref().is_none_or(Gust::is_off)
    }
}

/// The stateful generator of a [`Disturbance`] at a fixed tick dt.
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceProcess<T: Real> {
    cfg: Disturbance<T>,
    dt: T,
    /// a = exp(−dt/τ) (0 without a gust).
    correlation: T,
    /// sqrt(1 − a²).
    innovation: T,
    /// The gust's current value gₖ (zero without a gust).
    gust: Wrench<T>,
    /// The gust's normals (`None` without a gust).
    stream: Option<NormalStream>,
}

impl<T: Real> DisturbanceProcess<T> {
    /// The generator of a validated `cfg` at tick `dt` \[s\] (finite, > 0;
    /// the error names `"dt"`). With a gust, draws its stationary start
    /// g₀ = σ·n (six normals) here.
    pub fn new(cfg: Disturbance<T>, dt: T) -> Result<Self, Error> {
        cfg.validate()?;
        positive("dt", dt)?;
        let mut process =
            Self { cfg, dt, correlation: T::zero(), innovation: T::zero(), gust: Wrench::default(), stream: None };
        if let Some(g) = cfg.gust {
            let a = (-dt / g.time_constant).exp();
            process.correlation = a;
            process.innovation = (T::one() - a * a).max(T::zero()).sqrt();
            let mut stream = NormalStream::new(g.seed);
            let n_force = stream.next_vector3::<T>();
            let n_torque = stream.next_vector3::<T>();
            process.gust = Wrench { force: n_force * g.force, torque: n_torque * g.torque };
            process.stream = Some(stream);
        }
        Ok(process)
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &Disturbance<T> {
        &self.cfg
    }

    /// The tick dt \[s\].
    pub fn dt(&self) -> T {
        self.dt
    }

    /// a = exp(−dt/τ), the gust's tick-to-tick correlation (0 without a gust).
    pub fn correlation(&self) -> T {
        self.correlation
    }

    /// The wrench held over [t, t + dt): the constant part if
    /// t ≥ `start_time` (a NaN t counts as before), plus the gust's current
    /// value gₖ. Advances the gust one tick (six normals: force x, y, z,
    /// torque x, y, z), so call it once per tick, in order.
    pub fn next(&mut self, t: T) -> Wrench<T> {
        let mut w = if t >= self.cfg.start_time {
            Wrench { force: self.cfg.force, torque: self.cfg.torque }
        } else {
            Wrench::default()
        };
        if self.stream.is_some() {
            w.force += self.gust.force;
            w.torque += self.gust.torque;
        }
        if let (Some(stream), Some(g)) = (self.stream.as_mut(), self.cfg.gust.as_ref()) {
            let a = self.correlation;
            let n_force = stream.next_vector3::<T>();
            let n_torque = stream.next_vector3::<T>();
            self.gust.force = self.gust.force * a + n_force * (g.force * self.innovation);
            self.gust.torque = self.gust.torque * a + n_torque * (g.torque * self.innovation);
        }
        w
    }
}
