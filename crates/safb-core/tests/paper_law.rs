//! The controller is the paper's law as MODEL.md §4 prints it, the closed
//! loop ticks in the order of §4.1, and the nine figures regulate.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

mod common;
use common::Float;
use safb_core::{AdaptiveBackstepping, ClosedLoop, Estimates, Gains, Input, PaperFigure, Quadrotor, Setpoint, State};

/// A small deterministic generator of test values in [lo, hi).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// U1…U4 and φ̂1'…φ̂10' exactly as printed in MODEL.md §4, in f64.
fn printed_law(
    x: &[f64; 12],
    omega_r: f64,
    p: &[f64; 10],
    c: &[f64; 8],
    g: &[f64; 10],
    sp: &[f64; 4],
) -> ([f64; 4], [f64; 10]) {
    let [phi, dphi, theta, dtheta, psi, dpsi, z, dz, ..] = *x;
    let cc = phi.cos() * theta.cos();
    let u1 = (p[8] - (z - sp[3]) - c[7] * dz) / (p[9] * cc);
    let u2 = (p[1] * dtheta * omega_r - p[2] * dtheta * dpsi - (phi - sp[0]) - c[1] * dphi) / p[0];
    let u3 = (p[4] * dphi * omega_r - p[5] * dphi * dpsi - (theta - sp[1]) - c[3] * dtheta) / p[3];
    let u4 = (-p[7] * dphi * dtheta - (psi - sp[2]) - c[5] * dpsi) / p[6];
    let rates = [
        g[0] * dphi * u2,
        -g[1] * dphi * dtheta * omega_r,
        g[2] * dphi * dtheta * dpsi,
        g[3] * dtheta * u3,
        -g[4] * dphi * dtheta * omega_r,
        g[5] * dphi * dtheta * dpsi,
        g[6] * dpsi * u4,
        g[7] * dphi * dtheta * dpsi,
        -g[8] * dz,
        g[9] * dz * cc * u1,
    ];
    ([u1, u2, u3, u4], rates)
}

fn command_and_adaptation_are_the_printed_law<T: Float>() {
    let mut rng = Lcg(7);
    let truth = Estimates::true_values(&Quadrotor::<f64>::paper()).values;
    for _ in 0..200 {
        let x: [f64; 12] = core::array::from_fn(|i| if i % 2 == 0 { rng.next(-0.5, 0.5) } else { rng.next(-2.0, 2.0) });
        let omega_r = rng.next(-50.0, 50.0);
        let p: [f64; 10] = core::array::from_fn(|j| truth[j] * rng.next(0.5, 1.5));
        let c: [f64; 8] = core::array::from_fn(|_| rng.next(0.0, 5.0));
        let g: [f64; 10] = core::array::from_fn(|_| rng.next(0.0, 2.0));
        let sp = [rng.next(-0.2, 0.2), rng.next(-0.2, 0.2), rng.next(-1.0, 1.0), rng.next(-2.0, 2.0)];
        let dt = 1e-3;
        let (u, rates) = printed_law(&x, omega_r, &p, &c, &g, &sp);

        let gains = Gains::from_vectors(c.map(T::f), g.map(T::f));
        let setpoint = Setpoint { roll: T::f(sp[0]), pitch: T::f(sp[1]), yaw: T::f(sp[2]), altitude: T::f(sp[3]) };
        let mut ctrl =
            AdaptiveBackstepping::paper(Estimates { values: p.map(T::f) }, &gains, setpoint, T::f(dt)).unwrap();
        let state = State::from_paper_array(x.map(T::f));
        let before = ctrl.estimates().values.map(common::Float::to);
        let got = ctrl.update(&state, T::f(omega_r)).unwrap().to_array().map(common::Float::to);
        let after = ctrl.estimates().values.map(common::Float::to);
        // Relative to the size of the terms: the law sums terms that cancel.
        let tol = 64.0 * T::EPS;
        for i in 0..4 {
            let scale = u[i].abs().max(10.0 / p[[9, 0, 3, 6][i]]);
            assert!((got[i] - u[i]).abs() <= tol * scale * 10.0, "U{}: {} vs {}", i + 1, got[i], u[i]);
        }
        for j in 0..10 {
            let expected = before[j] + dt * rates[j];
            let scale = before[j].abs() + (dt * rates[j]).abs() + 1e-30;
            assert!((after[j] - expected).abs() <= tol * scale * 10.0, "φ̂{}: {} vs {expected}", j + 1, after[j]);
        }
    }
}
for_both_floats!(command_and_adaptation_are_the_printed_law);

/// A measurement known finite skips the law's check of it and nothing
/// else: the same commands bit for bit, and the same errors from the other
/// guards (here a thrust axis past horizontal); a non-finite measurement
/// cannot be made `Finite`.
fn command_finite_is_command_with_cos_tilt<T: Float>() {
    use safb_core::{Controller, Error, Finite};
    let mut rng = Lcg(11);
    let mut tilted = 0;
    let truth = Estimates::true_values(&Quadrotor::<f64>::paper()).values;
    let gains = Gains::from_vectors([2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0].map(T::f), [0.01; 10].map(T::f));
    for case in 0..300 {
        let x: [f64; 12] = core::array::from_fn(|i| if i % 2 == 0 { rng.next(-2.0, 2.0) } else { rng.next(-3.0, 3.0) });
        let omega_r = T::f(rng.next(-50.0, 50.0));
        let p = truth.map(|v| T::f(v * rng.next(0.5, 1.5)));
        let mut law =
            AdaptiveBackstepping::paper(Estimates { values: p }, &gains, Setpoint::default(), T::f(1e-3)).unwrap();
        let state = State::from_paper_array(x.map(T::f));
        let cos_tilt = safb_core::AttitudeTrig::of(&state.attitude).cos_tilt();
        let checked = law.command_with_cos_tilt(T::f(0.0), &state, omega_r, cos_tilt);
        let finite = law.command_finite(T::f(0.0), Finite::check(&state, omega_r).unwrap(), cos_tilt);
        tilted += usize::from(checked.is_err());
        assert_eq!(checked.map(|c| c.input), finite.map(|c| c.input), "case {case}: {x:?}");
    }
    assert!(tilted > 10, "some cases must tilt past horizontal ({tilted})");
    let bad = State { velocity: nalgebra::Vector3::new(T::f(0.0), T::f(f64::INFINITY), T::f(0.0)), ..State::zeros() };
    assert_eq!(Finite::check(&bad, T::f(0.0)).err(), Some(Error::NonFiniteMeasurement { name: "x12" }));
    assert_eq!(
        Finite::check(&State::zeros(), T::f(f64::NAN)).err(),
        Some(Error::NonFiniteMeasurement { name: "omega_r" })
    );
}
for_both_floats!(command_finite_is_command_with_cos_tilt);

/// The closed loop does, in this order: read x_k and Ωr_k, command U_k,
/// actuate (clip), adapt on Ū_k, RK4 with Ū_k and the new Ωr held. Its rows
/// carry x_k, Ū_k and the estimates before the tick's adaptation.
fn the_tick_follows_model_section_4_1<T: Float>() {
    let scenario = PaperFigure::get(3).unwrap().scenario::<T>();
    // A rotor limit that bites: the first ticks clip.
    let params = scenario.params.with_thrust_to_weight(T::f(1.02));
    let quad = Quadrotor::new(params).unwrap();
    let mut ctrl =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &scenario.gains, scenario.setpoint, scenario.dt)
            .unwrap();
    let mut sim = ClosedLoop::new(quad, ctrl, scenario.initial_state).unwrap();
    let (mut x, mut omega_r) = (scenario.initial_state, T::zero());
    let mut clipped = 0;
    for k in 0..50 {
        let row = sim.tick().unwrap();
        let estimates = ctrl.estimates();
        let cmd = ctrl.command(&x, omega_r).unwrap();
        let applied = quad.actuate(&cmd.input);
        ctrl.adapt(&cmd, &applied.input).unwrap();
        assert_eq!(
            (row.k, row.state, row.omega_r, row.input, row.estimates),
            (k, x, omega_r, applied.input, estimates)
        );
        assert_eq!(row.time, T::f(k as f64) * scenario.dt);
        clipped += usize::from(applied.saturated);
        x = quad.step(&x, &applied.input, applied.omega_r, scenario.dt);
        omega_r = applied.omega_r;
    }
    assert!(clipped > 0, "the limit should bite");
    assert_eq!(*sim.state(), x);
    // The final row: x_N and what the law computes from it, not applied.
    let peek = sim.peek().unwrap();
    assert_eq!(peek.state, x);
    assert_eq!(peek.estimates, ctrl.estimates());
    assert_eq!(sim.tick_index(), 50);
    let mut rows = 0;
    sim.run(10, |_| rows += 1).unwrap();
    assert_eq!(rows, 11, "run(N) hands N + 1 rows");
}
for_both_floats!(the_tick_follows_model_section_4_1);

/// `run` hands each row as `tick` returns it, then `peek`'s, bit for bit,
/// and leaves the same closed loop: on figure 2 and under a wind (whose
/// plant step is the out-of-line one).
fn run_hands_the_rows_tick_returns<T: Float>() {
    let plain = PaperFigure::ALL[0].scenario::<T>().closed_loop().unwrap();
    let wind = safb_core::Disturbance {
        force: nalgebra::Vector3::new(T::f(0.3), T::f(-0.1), T::f(0.0)),
        torque: nalgebra::Vector3::new(T::f(0.005), T::f(0.0), T::f(-0.002)),
        ..safb_core::Disturbance::default()
    };
    let windy = plain.clone().with_disturbance(wind).unwrap();
    for start in [plain, windy] {
        let (mut by_run, mut by_tick) = (start.clone(), start);
        let mut rows = Vec::new();
        by_run.run(700, |row| rows.push(*row)).unwrap();
        let mut ticks: Vec<_> = (0..700).map(|_| by_tick.tick().unwrap()).collect();
        ticks.push(by_tick.peek().unwrap());
        assert_eq!(rows, ticks);
        assert_eq!(by_run.state(), by_tick.state());
        assert_eq!(by_run.tick_index(), 700);
    }
}
for_both_floats!(run_hands_the_rows_tick_returns);

/// The paper's claim: every figure ends with the excited angle under 1 % of
/// its initial value, and MODEL.md §5's reading of the law gives the same
/// ~0.05 % for all nine (both poles at −1 s⁻¹: q(10)/q0 = 11·e⁻¹⁰ = 0.0499 %,
/// plus the hold's ~1e-6). The other angles stay near zero.
fn every_figure_regulates<T: Float>() {
    for fig in PaperFigure::ALL {
        let s = fig.scenario::<T>();
        let mut sim = s.closed_loop().unwrap();
        let mut worst_other = 0.0f64;
        let mut last = *sim.state();
        sim.run(s.steps().unwrap(), |t| {
            last = t.state;
            let a = t.state.attitude.map(common::Float::to);
            let others = match fig.channel {
                safb_core::Channel::Roll => a.y.abs().max(a.z.abs()),
                safb_core::Channel::Pitch => a.x.abs().max(a.z.abs()),
                _ => a.x.abs().max(a.y.abs()),
            };
            worst_other = worst_other.max(others);
        })
        .unwrap();
        let residual = fig.residual_percent(&last);
        let closed_form = 100.0 * 11.0 * (-10.0f64).exp();
        assert!(residual < 1.0, "figure {}: {residual} %", fig.figure);
        assert!((residual - closed_form).abs() < 0.002, "figure {}: {residual} % vs {closed_form} %", fig.figure);
        assert!(worst_other < 1e-6, "figure {}: off-axis angle {worst_other:e}", fig.figure);
    }
}
for_both_floats!(every_figure_regulates);

#[test]
fn input_arrays_are_u1_to_u4() {
    let u = Input::<f64>::from_array([1.0, 2.0, 3.0, 4.0]);
    assert_eq!((u.thrust, u.roll_force, u.pitch_force, u.yaw_moment), (1.0, 2.0, 3.0, 4.0));
    assert_eq!(u.to_vector().as_slice(), &[1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn paper_state_order_round_trips() {
    let x: [f64; 12] = core::array::from_fn(|i| i as f64 + 1.0);
    let s = State::from_paper_array(x);
    assert_eq!(
        (s.attitude.x, s.rates.x, s.attitude.y, s.rates.y, s.attitude.z, s.rates.z),
        (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    );
    assert_eq!(
        (s.position.z, s.velocity.z, s.position.x, s.velocity.x, s.position.y, s.velocity.y),
        (7.0, 8.0, 9.0, 10.0, 11.0, 12.0)
    );
    assert_eq!(s.to_paper_array(), x);
    assert_eq!(State::from_paper(&s.to_paper()), s);
}
