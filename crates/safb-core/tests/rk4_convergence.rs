//! RK4 is fourth order: in open loop (inputs and Ωr held), halving the step
//! divides the global error by about 2⁴ = 16. The steps are 0.1 s … 12.5 ms
//! rather than 1 ms … 125 µs: at 1 ms the global error of this flight is
//! already ~1e-12, too close to rounding for a clean ratio.
#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // step counts from durations, f32 from f64
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use safb_core::{rk4_step, Input, Quadrotor, Scenario, State};

/// A tumbling, drifting, gyroscopically coupled flight from figure 4's
/// initial roll, with every rate non-zero, over 2 s.
fn flight() -> (Quadrotor<f64>, State<f64>, Input<f64>, f64) {
    let s = Scenario::<f64>::paper(4).unwrap();
    let quad = Quadrotor::new(s.params).unwrap();
    let mut x = s.initial_state;
    x.rates = [1.5, -2.0, 3.0].into();
    x.velocity = [0.5, -0.3, 1.0].into();
    let u = Input { thrust: 7.0, roll_force: 2e-3, pitch_force: -1e-3, yaw_moment: 5e-4 };
    (quad, x, u, 400.0)
}

fn integrate(h: f64, duration: f64) -> State<f64> {
    let (quad, mut x, u, omega_r) = flight();
    let steps = (duration / h).round() as usize;
    for _ in 0..steps {
        x = quad.step(&x, &u, omega_r, h);
    }
    x
}

fn distance(a: &State<f64>, b: &State<f64>) -> f64 {
    let d = *a - *b;
    d.to_paper().amax()
}

#[test]
fn halving_the_step_divides_the_error_by_sixteen() {
    let duration = 2.0;
    let reference = integrate(0.1 / 256.0, duration);
    let steps = [0.1, 0.05, 0.025, 0.0125];
    let errors: std::vec::Vec<f64> = steps.iter().map(|&h| distance(&integrate(h, duration), &reference)).collect();
    for (pair, h) in errors.windows(2).zip(steps) {
        let ratio = pair[0] / pair[1];
        eprintln!("h = {h}: error {:.3e}, ratio to h/2 {ratio:.2}", pair[0]);
        assert!((13.0..19.0).contains(&ratio), "h = {h}: ratio {ratio} is not ~16 ({errors:?})");
    }
}

#[test]
fn rk4_is_exact_for_a_cubic() {
    // ẋ = 3t² written autonomously as (t, x)' = (1, 3t²): RK4 is exact for
    // polynomials of degree ≤ 4 in t.
    let f = |v: nalgebra::Vector2<f64>| nalgebra::Vector2::new(1.0, 3.0 * v.x * v.x);
    let mut v = nalgebra::Vector2::new(0.0, 0.0);
    for _ in 0..10 {
        v = rk4_step(f, v, 0.3);
    }
    assert!((v.y - 3.0f64.powi(3)).abs() < 1e-12, "{v}");
}

/// The model's step (RK4 written out so that it inlines into the tick, in
/// increments H·f with the constants scaled once, the stages' sines and
/// cosines carried from x_k's by the angle-addition formulas) is the
/// generic stepper applied to the model's derivative
/// (sines and cosines afresh at every stage), with and without an external
/// wrench: to a few ulps of each component, along 500 steps of a flight,
/// and from states spinning past the small-angle bound (31 rad/s), where
/// the stages compute them afresh.
#[test]
fn model_step_is_the_generic_stepper() {
    let close = |a: State<f64>, b: State<f64>| {
        let (a, b) = (a.to_paper_array(), b.to_paper_array());
        a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() <= 8.0 * f64::EPSILON * x.abs().max(1e-3))
    };
    let (quad, mut x, u, omega_r) = flight();
    let (force, torque) = (nalgebra::Vector3::new(0.3, -0.2, 0.1), nalgebra::Vector3::new(0.005, -0.003, 0.001));
    let p = *quad.params();
    for _ in 0..500 {
        let generic = rk4_step(|s: State<f64>| quad.derivative(&s, &u, omega_r), x, 1e-3);
        assert!(close(quad.step(&x, &u, omega_r, 1e-3), generic), "{x:?}");
        let offset = |s: State<f64>| {
            let mut d = quad.derivative(&s, &u, omega_r);
            d.rates += nalgebra::Vector3::new(torque.x / p.inertia_x, torque.y / p.inertia_y, torque.z / p.inertia_z);
            d.velocity += force * (1.0 / p.mass);
            d
        };
        assert!(close(quad.step_with_wrench(&x, &u, omega_r, &force, &torque, 1e-3), rk4_step(offset, x, 1e-3)));
        x = generic;
    }
    for rates in [[40.0, 0.0, 0.0], [0.0, -35.0, 1.0], [2.0, 1.0, 80.0]] {
        let fast = State { rates: rates.into(), ..x };
        let generic = rk4_step(|s: State<f64>| quad.derivative(&s, &u, omega_r), fast, 1e-3);
        assert!(close(quad.step(&fast, &u, omega_r, 1e-3), generic), "{rates:?}");
    }
}
