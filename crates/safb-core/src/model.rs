//! The quadrotor's rigid-body dynamics ẋ = f(x, U, Ωr) (MODEL.md §2).

use nalgebra::Vector3;

use crate::error::Error;
use crate::params::{Coefficients, Params};
use crate::real::lit;
use crate::state::{Input, State};
use crate::Real;

#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes;

/// A validated quadrotor: its [`Params`] and the derived [`Coefficients`].
///
/// The only way to build one is [`Quadrotor::new`] (or the presets), so
/// every method below works on checked values and cannot fail.
///
/// # Example
/// ```
/// use safb_core::{Input, Quadrotor, State};
/// let quad = Quadrotor::<f64>::paper();
/// let p = quad.params();
/// let hover = Input { thrust: p.mass * p.gravity, ..Input::default() };
/// let next = quad.step(&State::zeros(), &hover, 0.0, 1e-3);
/// assert!(next.position.z.abs() < 1e-12); // thrust balances weight
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadrotor<T: Real> {
    params: Params<T>,
    coeffs: Coefficients<T>,
    reciprocals: Reciprocals<T>,
}

/// What the tick derives from the parameters, once: the reciprocals of
/// those it divides by, so that its critical path multiplies instead (a
/// division is 3–4 times a multiplication's latency), and the rotor limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Reciprocals<T> {
    /// 1/m.
    pub mass: T,
    /// 1/(4b), 1/(2b), 1/(4d): the rotor map's scalings.
    pub quarter_thrust_factor: T,
    pub half_thrust_factor: T,
    pub quarter_drag_factor: T,
    /// 1/Ix, 1/Iy, 1/Iz: a body torque's angular accelerations.
    pub inertia: Vector3<T>,
    /// Ωmax² [rad²/s²], or the largest finite value without a limit (or
    /// when Ωmax² overflows): the clip's upper bound, which +∞ fails.
    pub speed_squared_limit: T,
}

impl<T: Real> Reciprocals<T> {
    fn of(p: &Params<T>) -> Self {
        let one = T::one();
        let (two, four) = (one + one, lit::<T>(4.0));
        Self {
            mass: one / p.mass,
            quarter_thrust_factor: one / (four * p.thrust_factor),
            half_thrust_factor: one / (two * p.thrust_factor),
            quarter_drag_factor: one / (four * p.drag_factor),
            inertia: Vector3::new(one / p.inertia_x, one / p.inertia_y, one / p.inertia_z),
            speed_squared_limit: {
                let largest = T::max_value().unwrap_or_else(T::one);
                match p.max_rotor_speed.map(|m| m * m) {
                    Some(limit) if limit <= largest => limit,
                    _ => largest,
                }
            },
        }
    }
}

impl<T: Real> Quadrotor<T> {
    /// Validates the parameters (see [`Params::validate`]) and derives the
    /// model constants.
    ///
    /// ```
    /// use safb_core::{Error, Params, Quadrotor};
    /// let bad = Params::<f64> { mass: -1.0, ..Params::paper() };
    /// assert!(matches!(Quadrotor::new(bad), Err(Error::InvalidParameter { name: "mass", .. })));
    /// ```
    ///
    /// That includes model constants (a1…a5, b1…b3) and true estimates
    /// φ1…φ10 that leave the normal floats, so that no method of the model
    /// returns a non-finite value.
    pub fn new(params: Params<T>) -> Result<Self, Error> {
        params.validate()?;
        Ok(Self::derived(params))
    }

    /// The paper's Table 1 ([`Params::paper`]).
    #[must_use]
    pub fn paper() -> Self {
        Self::derived(Params::paper())
    }

    /// The model of validated parameters.
    fn derived(params: Params<T>) -> Self {
        Self { params, coeffs: Coefficients::from_params(&params), reciprocals: Reciprocals::of(&params) }
    }

    /// The reciprocals the tick multiplies by.
    #[inline(always)]
    pub(crate) fn reciprocals(&self) -> &Reciprocals<T> {
        &self.reciprocals
    }

    /// The parameters.
    pub fn params(&self) -> &Params<T> {
        &self.params
    }

    /// The derived constants a1…a5, b1…b3.
    pub fn coefficients(&self) -> &Coefficients<T> {
        &self.coeffs
    }

    /// The time derivative of the state (in the [`State`] layout: the
    /// `attitude` slot holds the angle rates, `rates` the angular
    /// accelerations, and so on), MODEL.md §2:
    ///
    /// ```text
    /// ẍ = (cφ sθ cψ + sφ sψ) U1/m      φ̈ = a1 θ̇ ψ̇ − a2 θ̇ Ωr + b1 U2
    /// ÿ = (cφ sθ sψ − sφ cψ) U1/m      θ̈ = a3 φ̇ ψ̇ + a4 φ̇ Ωr + b2 U3
    /// z̈ = −g + cφ cθ U1/m              ψ̈ = a5 φ̇ θ̇ + b3 U4
    /// ```
    ///
    /// (in the form the RK4 stages compute it, with H = 1).
    #[inline]
    pub fn derivative(&self, x: &State<T>, u: &Input<T>, omega_r: T) -> State<T> {
        Stage::of(self, u, omega_r, None, T::one()).increment(x, &AttitudeTrig::of(&x.attitude))
    }

    /// One classical RK4 step over `dt` \[s\] with U and Ωr held (zero-order hold).
    #[inline]
    pub fn step(&self, x: &State<T>, u: &Input<T>, omega_r: T, dt: T) -> State<T> {
        self.step_with_trig(x, &AttitudeTrig::of(&x.attitude), u, omega_r, dt)
    }

    /// [`step`](Self::step) with the sines and cosines of x already computed
    /// (the closed loop shares them with the controller). `trig` must be
    /// [`AttitudeTrig::of`] x's attitude.
    #[inline(always)]
    pub fn step_with_trig(&self, x: &State<T>, trig: &AttitudeTrig<T>, u: &Input<T>, omega_r: T, dt: T) -> State<T> {
        self.rk4(x, trig, u, omega_r, None, dt)
    }

    /// Classical RK4 over dt with U and Ωr held, plus a constant offset
    /// (a wrench's accelerations) when given, written out so that the
    /// stages inline into the tick (a closure handed to the generic stepper
    /// is not reliably inlined, and its `State` then goes through memory).
    ///
    /// In increments Δi = H·f(x_i), H = dt/2 (the same stages as
    /// [`rk4_step`](crate::rk4_step), rounded otherwise, which a test
    /// bounds): x2 = x + Δ1, x3 = x + Δ2, x4 = x + 2Δ3 and x_{k+1} = x +
    /// (Δ1 + 2(Δ2 + Δ3) + Δ4)/3. The model's constants are scaled by H once
    /// ([`Stage`]), so a stage's rates take three multiplications and an
    /// addition from the last stage's, the chain that paces the tick.
    /// The stages' sines and cosines come from x_k's by the angle-addition
    /// formulas, moved by the increments themselves ([`AttitudeTrig::moved_by`]).
    /// In f32 on x86_64 the step runs on SSE lanes (`model/lanes.rs`), with
    /// the same bits.
    #[inline(always)]
    fn rk4(
        &self,
        x: &State<T>,
        trig: &AttitudeTrig<T>,
        u: &Input<T>,
        omega_r: T,
        offset: Option<&State<T>>,
        dt: T,
    ) -> State<T> {
        let stage = Stage::of(self, u, omega_r, offset, dt * lit::<T>(0.5));
        stage_rk4(&stage, x, trig)
    }
}

/// A stage's RK4 step: in f32 on x86_64 on SSE lanes (part of that
/// target's baseline; [`lanes`]), with the generic code's bits, and the
/// generic code otherwise. The float is picked by its type, which the
/// compiler resolves for each instance, so the choice costs nothing a tick.
#[inline(always)]
fn stage_rk4<T: Real>(stage: &Stage<T>, x: &State<T>, trig: &AttitudeTrig<T>) -> State<T> {
    #[cfg(target_arch = "x86_64")]
    {
        use core::any::Any;
        let f32_args = (
            (stage as &dyn Any).downcast_ref::<Stage<f32>>(),
            (x as &dyn Any).downcast_ref::<State<f32>>(),
            (trig as &dyn Any).downcast_ref::<AttitudeTrig<f32>>(),
        );
        if let (Some(stage), Some(x), Some(trig)) = f32_args {
            let next = lanes::rk4(stage, x, trig);
            if let Some(&next) = (&next as &dyn Any).downcast_ref::<State<T>>() {
                return next;
            }
        }
    }
    stage.rk4(x, trig)
}

/// One RK4 tick's H·f, H = dt/2, with U, Ωr and any wrench held: the
/// model's constants multiplied by H once, so that a stage's increment
/// H·f(x_i) costs what f(x_i) does.
pub(crate) struct Stage<T> {
    /// H.
    h: T,
    /// H·a1 … H·a5.
    a: [T; 5],
    /// H·(b1 U2, b2 U3, b3 U4), plus H·τ/I under a wrench.
    torque: Vector3<T>,
    /// H·U1/m.
    thrust: T,
    /// H·g.
    gravity: T,
    /// H·F/m under a wrench.
    force: Option<Vector3<T>>,
    /// Ωr.
    omega_r: T,
}

impl<T: Real> Stage<T> {
    #[inline(always)]
    fn of(quad: &Quadrotor<T>, u: &Input<T>, omega_r: T, offset: Option<&State<T>>, h: T) -> Self {
        let Coefficients { a1, a2, a3, a4, a5, b1, b2, b3 } = quad.coeffs;
        let input = Vector3::new(b1 * u.roll_force, b2 * u.pitch_force, b3 * u.yaw_moment);
        Self {
            h,
            a: [h * a1, h * a2, h * a3, h * a4, h * a5],
            torque: match offset {
                Some(o) => (input + o.rates) * h,
                None => input * h,
            },
            thrust: h * (u.thrust * quad.reciprocals.mass),
            gravity: h * quad.params.gravity,
            force: offset.map(|o| o.velocity * h),
            omega_r,
        }
    }

    /// RK4 over dt = 2H from x, whose sines and cosines are `trig`, by the
    /// generic scalar code ([`Quadrotor::rk4`] describes the scheme).
    #[inline(always)]
    pub(crate) fn rk4(&self, x: &State<T>, trig: &AttitudeTrig<T>) -> State<T> {
        let d1 = self.increment(x, trig);
        let d2 = self.increment(&(*x + d1), &trig.moved_by(&x.attitude, &d1.attitude));
        let d3 = self.increment(&(*x + d2), &trig.moved_by(&x.attitude, &d2.attitude));
        let d3_twice = d3 + d3;
        let d4 = self.increment(&(*x + d3_twice), &trig.moved_by(&x.attitude, &d3_twice.attitude));
        *x + (d1 + (d2 + d3) * lit::<T>(2.0) + d4) * (T::one() / lit::<T>(3.0))
    }

    /// H·f(x) (the `State` layout of [`Quadrotor::derivative`]), given
    /// x's sines and cosines.
    #[inline(always)]
    fn increment(&self, x: &State<T>, trig: &AttitudeTrig<T>) -> State<T> {
        let [a1, a2, a3, a4, a5] = self.a;
        let AttitudeTrig {
            sin_phi: s_phi,
            cos_phi: c_phi,
            sin_theta: s_theta,
            cos_theta: c_theta,
            sin_psi: s_psi,
            cos_psi: c_psi,
        } = *trig;
        let (phi_dot, theta_dot, psi_dot) = (x.rates.x, x.rates.y, x.rates.z);
        let (w, t) = (self.omega_r, self.torque);
        // The rate products off the input terms: the two sides meet in one addition.
        let rates = Vector3::new(
            a1 * theta_dot * psi_dot + (t.x - a2 * theta_dot * w),
            a3 * phi_dot * psi_dot + (t.y + a4 * phi_dot * w),
            a5 * phi_dot * theta_dot + t.z,
        );
        let velocity = Vector3::new(
            (c_phi * s_theta * c_psi + s_phi * s_psi) * self.thrust,
            (c_phi * s_theta * s_psi - s_phi * c_psi) * self.thrust,
            c_phi * c_theta * self.thrust - self.gravity,
        );
        State {
            attitude: x.rates * self.h,
            rates,
            position: x.velocity * self.h,
            velocity: match self.force {
                Some(f) => velocity + f,
                None => velocity,
            },
        }
    }
}

/// The sines and cosines of the attitude (φ, θ, ψ), computed once per state.
impl<T: Real> Quadrotor<T> {
    /// [`step`](Self::step), refusing a state or input that is not finite or
    /// a result that leaves the floats ([`Error::NonFiniteState`]).
    pub fn step_checked(&self, x: &State<T>, u: &Input<T>, omega_r: T, dt: T) -> Result<State<T>, Error> {
        x.check_finite()?;
        if !u.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "input" });
        }
        if !omega_r.is_finite() {
            return Err(Error::NonFiniteMeasurement { name: "omega_r" });
        }
        crate::error::positive("dt", dt)?;
        let next = self.step(x, u, omega_r, dt);
        if next.is_finite() {
            Ok(next)
        } else {
            Err(Error::NonFiniteState)
        }
    }

    /// [`step`](Self::step) with an external force `force` \[N, inertial
    /// frame\] and torque `torque` \[N·m, body frame\] held over the step:
    ///
    /// ```text
    /// ẍ += Fx/m   ÿ += Fy/m   z̈ += Fz/m   φ̈ += τx/Ix   θ̈ += τy/Iy   ψ̈ += τz/Iz
    /// ```
    ///
    /// (body rates taken equal to Euler-angle rates, as in the model).
    #[inline]
    pub fn step_with_wrench(
        &self,
        x: &State<T>,
        u: &Input<T>,
        omega_r: T,
        force: &Vector3<T>,
        torque: &Vector3<T>,
        dt: T,
    ) -> State<T> {
        self.step_wrench_with(x, &AttitudeTrig::of(&x.attitude), u, omega_r, force, torque, dt)
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn step_wrench_with(
        &self,
        x: &State<T>,
        trig: &AttitudeTrig<T>,
        u: &Input<T>,
        omega_r: T,
        force: &Vector3<T>,
        torque: &Vector3<T>,
        dt: T,
    ) -> State<T> {
        let offset = State {
            attitude: Vector3::zeros(),
            rates: torque.component_mul(&self.reciprocals.inertia),
            position: Vector3::zeros(),
            velocity: force * self.reciprocals.mass,
        };
        self.rk4(x, trig, u, omega_r, Some(&offset), dt)
    }
}

/// The sines and cosines of the attitude (φ, θ, ψ), computed once for a
/// tick: the controller's cos φ cos θ and the first RK4 stage share them
/// ([`Controller::command_with_cos_tilt`](crate::Controller::command_with_cos_tilt),
/// [`Quadrotor::step_with_trig`]), and the later stages carry them on.
///
/// ```
/// use safb_core::{AttitudeTrig, Input, Quadrotor, State};
/// let quad = Quadrotor::<f64>::paper();
/// let x = State::zeros();
/// let u = Input { thrust: 6.0, roll_force: 0.0, pitch_force: 0.0, yaw_moment: 0.0 };
/// let trig = AttitudeTrig::of(&x.attitude);
/// assert_eq!(quad.step_with_trig(&x, &trig, &u, 0.0, 1e-3), quad.step(&x, &u, 0.0, 1e-3));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTrig<T> {
    /// sin φ.
    pub sin_phi: T,
    /// cos φ.
    pub cos_phi: T,
    /// sin θ.
    pub sin_theta: T,
    /// cos θ.
    pub cos_theta: T,
    /// sin ψ.
    pub sin_psi: T,
    /// cos ψ.
    pub cos_psi: T,
}

impl<T: Real> AttitudeTrig<T> {
    /// Of the Euler angles (φ, θ, ψ) \[rad\].
    #[inline(always)]
    pub fn of(attitude: &Vector3<T>) -> Self {
        let ([sin_phi, sin_theta, sin_psi], [cos_phi, cos_theta, cos_psi]) =
            T::sin_and_cos_lanes([attitude.x, attitude.y, attitude.z]);
        Self { sin_phi, cos_phi, sin_theta, cos_theta, sin_psi, cos_psi }
    }

    /// cos φ · cos θ, the vertical share of the thrust axis.
    #[inline(always)]
    pub fn cos_tilt(&self) -> T {
        self.cos_phi * self.cos_theta
    }

    /// cos φ · cos θ of an attitude, from the sines and cosines of φ and θ
    /// alone (what a law needs when no tick shares its trigonometry).
    #[inline(always)]
    pub fn cos_tilt_of(attitude: &Vector3<T>) -> T {
        let (_, [cos_phi, cos_theta]) = T::sin_and_cos_lanes([attitude.x, attitude.y]);
        cos_phi * cos_theta
    }

    /// Of `base + delta`, from these of `base` by the angle-addition
    /// formulas, sin(a + δ) = sin a cos δ + cos a sin δ and cos(a + δ) =
    /// cos a cos δ − sin a sin δ, with sin δ and cos δ by short series when
    /// every |δ| ≤ 2⁻⁵ rad (an RK4 stage below 31 rad/s at 1 kHz); else afresh.
    #[inline(always)]
    pub(crate) fn moved_by(&self, base: &Vector3<T>, delta: &Vector3<T>) -> Self {
        match T::small_sin_and_cos_lanes([delta.x, delta.y, delta.z]) {
            Some(([s_phi, s_theta, s_psi], [c_phi, c_theta, c_psi])) => Self {
                sin_phi: self.sin_phi * c_phi + self.cos_phi * s_phi,
                cos_phi: self.cos_phi * c_phi - self.sin_phi * s_phi,
                sin_theta: self.sin_theta * c_theta + self.cos_theta * s_theta,
                cos_theta: self.cos_theta * c_theta - self.sin_theta * s_theta,
                sin_psi: self.sin_psi * c_psi + self.cos_psi * s_psi,
                cos_psi: self.cos_psi * c_psi - self.sin_psi * s_psi,
            },
            None => Self::of_cold(&(base + delta)),
        }
    }

    /// [`of`](Self::of), out of line: the rare stage that moved too far.
    #[cold]
    #[inline(never)]
    fn of_cold(attitude: &Vector3<T>) -> Self {
        Self::of(attitude)
    }
}

impl<T: Real> Default for Quadrotor<T> {
    fn default() -> Self {
        Self::paper()
    }
}
