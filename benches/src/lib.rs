//! Shared inputs of the safb benches: a realistic, moving closed-loop
//! trajectory for both floats, so that no bench measures a constant input
//! the compiler could fold, or a state at rest whose tiny angles take the
//! fast path of `sin`/`cos`.
//!
//! The trajectory is the first [`TRAJECTORY_TICKS`] ticks of [`moving_scenario`]:
//! roll, pitch and yaw all excited, altitude 0.5 m off its set-point (its
//! channel oscillates: unit position gain, c8 = 0.01), rotors limited at a
//! thrust-to-weight ratio of 2.

use safb_core::{
    Airframe, AttitudeKinematics, ClosedLoop, Disturbance, Error, Gains, Input, Lissajous, Params, Quadrotor, Real,
    RigidBodyLoop, Scenario, State, Tracking, TrackingGains,
};

/// Ticks in the recorded trajectory (1 s at 1 kHz): benches cycle through it.
pub const TRAJECTORY_TICKS: usize = 1000;

/// One recorded tick: what the controller read and what the plant got.
#[derive(Debug, Clone, Copy)]
pub struct Sample<T: Real> {
    /// x_k.
    pub state: State<T>,
    /// Ωr_k, the residual rotor speed over the previous interval [rad/s].
    pub omega_r: T,
    /// Ū_k, the clipped inputs applied over [t_k, t_k + dt).
    pub input: Input<T>,
}

/// The benches' scenario: the paper's law, gains of figures 5–10 (c = 2 on
/// every attitude channel), all three angles and the altitude off zero.
#[must_use]
pub fn moving_scenario<T: Real>() -> Scenario<T> {
    let lit = |x: f64| -> T { nalgebra::convert(x) };
    let mut s = Scenario::<T> {
        params: Params::paper().with_thrust_to_weight(lit(2.0)),
        gains: Gains::paper_pitch_yaw(),
        ..Scenario::default()
    };
    s.initial_state.attitude.x = lit(0.3);
    s.initial_state.attitude.y = lit(-0.2);
    s.initial_state.attitude.z = lit(0.25);
    s.initial_state.rates.x = lit(-0.5);
    s.initial_state.position.z = lit(-0.5);
    s.initial_state.velocity.x = lit(0.3);
    s
}

/// The closed loop of [`moving_scenario`] at tick 0.
pub fn moving_closed_loop<T: Real>() -> Result<ClosedLoop<T>, Error> {
    moving_scenario().closed_loop()
}

/// The tracking law (MODEL.md §6, §6.4's gains) on §8's S2 figure-8 with
/// S4's wind (0.3 N along x, 0.005 N·m of roll torque) at tick 0: the
/// tracking-law tick of the benches, disturbance on the RK4 path.
pub fn tracking_closed_loop<T: Real>() -> Result<ClosedLoop<T, Tracking<T, Lissajous<T>>>, Error> {
    let lit = |x: f64| -> T { nalgebra::convert(x) };
    let nominal = Params::<T>::paper().with_thrust_to_weight(lit(2.0));
    let figure8 = Lissajous::figure8(lit(1.0), lit(core::f64::consts::FRAC_1_SQRT_2), lit(1.0))?;
    let controller = Tracking::new(nominal, TrackingGains::default(), figure8, lit(1e-3))?;
    let mut x0 = State::zeros();
    x0.position.z = lit(1.0);
    let wind = Disturbance {
        force: nalgebra::Vector3::new(lit(0.3), T::zero(), T::zero()),
        torque: nalgebra::Vector3::new(lit(0.005), T::zero(), T::zero()),
        ..Disturbance::default()
    };
    ClosedLoop::new(Quadrotor::new(nominal)?, controller, x0)?.with_disturbance(wind)
}

/// The tracking law on body rates (MODEL.md §9.3, the Crazyflie's §9.4
/// gains) flying the Crazyflie's rigid body (§9.1: X frame, 72 ms motors,
/// rotor drag) on §8's figure-8 in a 1 m/s wind along x, at tick 0: the
/// rigid-body tick of the benches, drag on.
pub fn rigid_tracking_closed_loop<T: Real>() -> Result<RigidBodyLoop<T, Tracking<T, Lissajous<T>>>, Error> {
    let lit = |x: f64| -> T { nalgebra::convert(x) };
    let airframe = Airframe::<T>::crazyflie();
    let figure8 = Lissajous::figure8(lit(1.0), lit(core::f64::consts::FRAC_1_SQRT_2), lit(1.0))?;
    let controller = Tracking::new(airframe.params(), TrackingGains::for_airframe(&airframe)?, figure8, lit(1e-3))?
        .with_kinematics(AttitudeKinematics::BodyRates);
    let start = nalgebra::Vector3::new(T::zero(), T::zero(), lit(1.0));
    RigidBodyLoop::hovering(&airframe, airframe, controller, start)?.with_wind(nalgebra::Vector3::new(
        lit(1.0),
        T::zero(),
        T::zero(),
    ))
}

/// The first [`TRAJECTORY_TICKS`] rows of [`moving_closed_loop`].
pub fn trajectory<T: Real>() -> Result<Vec<Sample<T>>, Error> {
    let mut sim = moving_closed_loop::<T>()?;
    let mut rows = Vec::with_capacity(TRAJECTORY_TICKS);
    for _ in 0..TRAJECTORY_TICKS {
        let t = sim.tick()?;
        rows.push(Sample { state: t.state, omega_r: t.omega_r, input: t.input });
    }
    Ok(rows)
}

/// Times `iters` calls of `f`, walking `samples` in order and starting each
/// pass over them from a fresh copy of `fresh` (so a stateful subject — a
/// controller adapting, a closed loop advancing — replays the same realistic
/// stretch instead of drifting or settling to rest). The copy costs one
/// `memcpy` per pass of [`TRAJECTORY_TICKS`] calls. For `iter_custom`.
pub fn time_cycling<S, C: Clone>(
    iters: u64,
    samples: &[S],
    fresh: &C,
    mut f: impl FnMut(&mut C, &S),
) -> std::time::Duration {
    let start = std::time::Instant::now();
    let mut left = iters;
    while left > 0 && !samples.is_empty() {
        let mut subject = fresh.clone();
        let n = usize::try_from(left).unwrap_or(usize::MAX).min(samples.len());
        for s in samples.iter().take(n) {
            f(&mut subject, std::hint::black_box(s));
        }
        std::hint::black_box(&subject);
        left -= n as u64;
    }
    start.elapsed()
}
