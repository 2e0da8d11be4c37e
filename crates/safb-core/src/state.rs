//! The 12-state of the vehicle and the four inputs, with the paper's order.

use core::ops::{Add, Mul, Sub};
use nalgebra::{SVector, Vector3, Vector4};

use crate::error::Error;
use crate::Real;

/// The vehicle's state in the inertial frame (z up), MODEL.md §1.
///
/// Named fields for code; [`State::to_paper`] / [`State::from_paper`] give
/// the paper's 12-vector order, losslessly:
///
/// ```text
/// x1 x2 x3 x4 x5 x6 x7 x8 x9 x10 x11 x12
/// φ  φ̇  θ  θ̇  ψ  ψ̇  z  ż  x  ẋ   y   ẏ
/// ```
///
/// ```
/// use safb_core::State;
/// let s = State::<f64>::from_paper_array([0.1, 0.0, 0.2, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
/// assert_eq!(s.attitude.y, 0.2); // θ
/// assert_eq!(s.position.z, 1.0); // z is x7
/// assert_eq!(s.to_paper_array()[6], 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct State<T: Real> {
    /// Euler angles (φ, θ, ψ): roll, pitch, yaw \[rad\], Z-Y-X convention.
    pub attitude: Vector3<T>,
    /// Euler-angle rates (φ̇, θ̇, ψ̇) [rad/s], taken equal to the body rates.
    pub rates: Vector3<T>,
    /// Position (x, y, z) of the centre of mass \[m\], z up.
    pub position: Vector3<T>,
    /// Velocity (ẋ, ẏ, ż) [m/s].
    pub velocity: Vector3<T>,
}

impl<T: Real> Default for State<T> {
    fn default() -> Self {
        Self::zeros()
    }
}

impl<T: Real> State<T> {
    /// Level, at rest, at the origin.
    #[must_use]
    pub fn zeros() -> Self {
        Self {
            attitude: Vector3::zeros(),
            rates: Vector3::zeros(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
        }
    }

    /// From the paper's order x1…x12.
    pub fn from_paper_array(x: [T; 12]) -> Self {
        let [phi, phi_dot, theta, theta_dot, psi, psi_dot, z, z_dot, px, px_dot, py, py_dot] = x;
        Self {
            attitude: Vector3::new(phi, theta, psi),
            rates: Vector3::new(phi_dot, theta_dot, psi_dot),
            position: Vector3::new(px, py, z),
            velocity: Vector3::new(px_dot, py_dot, z_dot),
        }
    }

    /// To the paper's order x1…x12.
    pub fn to_paper_array(&self) -> [T; 12] {
        let (a, w, p, v) = (&self.attitude, &self.rates, &self.position, &self.velocity);
        [a.x, w.x, a.y, w.y, a.z, w.z, p.z, v.z, p.x, v.x, p.y, v.y]
    }

    /// From the paper's 12-vector x1…x12.
    pub fn from_paper(x: &SVector<T, 12>) -> Self {
        Self::from_paper_array((*x).into())
    }

    /// To the paper's 12-vector x1…x12.
    pub fn to_paper(&self) -> SVector<T, 12> {
        SVector::from(self.to_paper_array())
    }

    /// Whether every component is finite (branch-free).
    pub fn is_finite(&self) -> bool {
        let (a, w, p, v) = (&self.attitude, &self.rates, &self.position, &self.velocity);
        crate::real::all_finite([a.x, a.y, a.z, w.x, w.y, w.z, p.x, p.y, p.z, v.x, v.y, v.z])
    }

    /// `Ok` when every component is finite, else an error naming the first
    /// bad one in the paper's notation (`"x1"` … `"x12"`).
    pub fn check_finite(&self) -> Result<(), Error> {
        const NAMES: [&str; 12] = ["x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8", "x9", "x10", "x11", "x12"];
        for (x, &name) in self.to_paper_array().into_iter().zip(NAMES.iter()) {
            if !x.is_finite() {
                return Err(Error::NonFiniteMeasurement { name });
            }
        }
        Ok(())
    }
}

/// A measurement known to be finite: a [`State`] and Ωr that
/// [`Finite::check`] checked, or that the closed loop made (it checks every
/// state it integrates, and its Ωr comes from clipped rotor speeds). What
/// [`Controller::command_finite`](crate::Controller::command_finite) takes,
/// so that a law need not check them a second time.
///
/// ```
/// use safb_core::{Error, Finite, State};
/// let x = State::<f64>::zeros();
/// assert!(Finite::check(&x, 0.0).is_ok());
/// let bad = State { rates: nalgebra::Vector3::new(0.0, f64::NAN, 0.0), ..x };
/// assert_eq!(Finite::check(&bad, 0.0).err(), Some(Error::NonFiniteMeasurement { name: "x4" }));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finite<'a, T: Real> {
    state: &'a State<T>,
    omega_r: T,
}

impl<'a, T: Real> Finite<'a, T> {
    /// `state` and Ωr \[rad/s\] if every value is finite, else the error
    /// naming the first that is not.
    pub fn check(state: &'a State<T>, omega_r: T) -> Result<Self, Error> {
        state.check_finite()?;
        if !omega_r.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "omega_r" });
        }
        Ok(Self { state, omega_r })
    }

    /// Whether every value of `state` and Ωr is finite: [`check`](Self::check)'s
    /// test, branch-free (one fold of 13 values), for a law's hot path.
    #[inline(always)]
    pub(crate) fn holds(state: &State<T>, omega_r: T) -> bool {
        let (a, w, p, v) = (&state.attitude, &state.rates, &state.position, &state.velocity);
        crate::real::all_finite([a.x, a.y, a.z, w.x, w.y, w.z, p.x, p.y, p.z, v.x, v.y, v.z, omega_r])
    }

    /// The closed loop's own state and Ωr, finite by construction.
    #[inline(always)]
    pub(crate) fn of_closed_loop(state: &'a State<T>, omega_r: T) -> Self {
        Self { state, omega_r }
    }

    /// The state.
    #[inline(always)]
    pub fn state(&self) -> &'a State<T> {
        self.state
    }

    /// Ωr \[rad/s\].
    #[inline(always)]
    pub fn omega_r(&self) -> T {
        self.omega_r
    }
}

impl<T: Real> Add for State<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            attitude: self.attitude + o.attitude,
            rates: self.rates + o.rates,
            position: self.position + o.position,
            velocity: self.velocity + o.velocity,
        }
    }
}

impl<T: Real> Sub for State<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            attitude: self.attitude - o.attitude,
            rates: self.rates - o.rates,
            position: self.position - o.position,
            velocity: self.velocity - o.velocity,
        }
    }
}

impl<T: Real> Mul<T> for State<T> {
    type Output = Self;
    fn mul(self, h: T) -> Self {
        Self {
            attitude: self.attitude * h,
            rates: self.rates * h,
            position: self.position * h,
            velocity: self.velocity * h,
        }
    }
}

/// The four inputs U1…U4 (MODEL.md §1).
///
/// ```
/// let u = safb_core::Input::<f64>::from_array([6.4, 0.0, 0.0, 0.0]);
/// assert_eq!(u.thrust, 6.4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct Input<T> {
    /// U1, total thrust \[N\].
    pub thrust: T,
    /// U2, roll force \[N\]; the roll moment is L·U2.
    pub roll_force: T,
    /// U3, pitch force \[N\]; the pitch moment is L·U3.
    pub pitch_force: T,
    /// U4, yaw moment [N·m].
    pub yaw_moment: T,
}

impl<T: Real> Default for Input<T> {
    /// All four inputs zero.
    fn default() -> Self {
        Self::from_array([T::zero(); 4])
    }
}

impl<T: Real> Input<T> {
    /// From [U1, U2, U3, U4].
    pub fn from_array([thrust, roll_force, pitch_force, yaw_moment]: [T; 4]) -> Self {
        Self { thrust, roll_force, pitch_force, yaw_moment }
    }

    /// To [U1, U2, U3, U4].
    pub fn to_array(&self) -> [T; 4] {
        [self.thrust, self.roll_force, self.pitch_force, self.yaw_moment]
    }

    /// To the vector (U1, U2, U3, U4).
    pub fn to_vector(&self) -> Vector4<T> {
        Vector4::from(self.to_array())
    }

    /// `true` when all four inputs are finite (branch-free).
    pub fn is_finite(&self) -> bool {
        crate::real::all_finite(self.to_array())
    }

    /// The wrench w = (U1, L·U2, L·U3, U4) = (T \[N\], τx, τy, τz \[N·m\])
    /// with `roll_lever` L \[m\] (the paper's U2 = τx/L, U3 = τy/L): what a
    /// [`Mixer`](crate::Mixer) takes. The one conversion the laws'
    /// commands and [`RigidBodyLoop`](crate::RigidBodyLoop) share.
    ///
    /// ```
    /// use safb_core::Input;
    /// let u = Input::from_array([9.81, 1.0, -2.0, 0.01]);
    /// let w = u.wrench(0.25);
    /// assert_eq!((w.x, w.y, w.z, w.w), (9.81, 0.25, -0.5, 0.01));
    /// assert_eq!(Input::of_wrench(&w, 0.25), u);
    /// ```
    #[must_use]
    pub fn wrench(&self, roll_lever: T) -> Vector4<T> {
        Vector4::new(self.thrust, self.roll_force * roll_lever, self.pitch_force * roll_lever, self.yaw_moment)
    }

    /// The inverse of [`wrench`](Self::wrench): U from (T, τx, τy, τz) and
    /// L \[m\], which must be > 0 (a validated [`Params::arm_length`](crate::Params)
    /// or [`Airframe::roll_lever`](crate::Airframe::roll_lever)).
    #[must_use]
    pub fn of_wrench(wrench: &Vector4<T>, roll_lever: T) -> Self {
        Self {
            thrust: wrench.x,
            roll_force: wrench.y / roll_lever,
            pitch_force: wrench.z / roll_lever,
            yaw_moment: wrench.w,
        }
    }
}
