//! With all γ = 0 and exact estimates the paper's law cancels the coupling
//! terms, so an excited channel obeys q̈ = −q − c·q̇ (MODEL.md §4). Checked
//! two ways against closed forms:
//!
//! 1. the discrete loop (zero-order hold, RK4) against the exact solution of
//!    that sampled system, which RK4 integrates exactly (the acceleration is
//!    constant over a tick) — agreement to rounding;
//! 2. against the continuous solution q(t), within a bound derived from dt.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

mod common;
use common::Float;
use safb_core::{AdaptiveBackstepping, ClosedLoop, Estimates, Gains, Quadrotor, Setpoint, State};

/// (channel index 0 roll / 1 pitch / 2 yaw, rate gain c, q0).
const CASES: [(usize, f64, f64); 4] = [(0, 2.0, 0.1), (1, 3.0, 0.2), (2, 2.0, 0.3), (0, 5.0, -0.25)];
const DT: f64 = 1e-3;
const STEPS: usize = 8_000;

/// q(t) for q̈ = −q − c q̇, q(0) = q0, q̇(0) = 0 (c ≥ 2: real roots), and q̈(t).
fn continuous(c: f64, q0: f64, t: f64) -> (f64, f64, f64) {
    if (c - 2.0).abs() < 1e-12 {
        let e = (-t).exp();
        return (q0 * (1.0 + t) * e, -q0 * t * e, q0 * (t - 1.0) * e);
    }
    let disc = (c * c - 4.0).sqrt();
    let (r1, r2) = (f64::midpoint(-c, disc), (-c - disc) / 2.0);
    let (a, b) = (q0 * r2 / (r2 - r1), -q0 * r1 / (r2 - r1));
    let (e1, e2) = ((r1 * t).exp(), (r2 * t).exp());
    (a * e1 + b * e2, a * r1 * e1 + b * r2 * e2, a * r1 * r1 * e1 + b * r2 * r2 * e2)
}

fn run<T: Float>(axis: usize, c: f64, q0: f64) -> std::vec::Vec<(f64, f64)> {
    let quad = Quadrotor::<T>::paper();
    let mut rate = [T::f(1.0); 8];
    rate[2 * axis + 1] = T::f(c);
    let gains = Gains::<T>::from_vectors(rate, [T::zero(); 10]);
    let ctrl =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &gains, Setpoint::default(), T::f(DT)).unwrap();
    let mut x0 = State::zeros();
    x0.attitude[axis] = T::f(q0);
    let mut sim = ClosedLoop::new(quad, ctrl, x0).unwrap();
    let mut out = std::vec::Vec::new();
    sim.run(STEPS, |tick| out.push((tick.state.attitude[axis].to(), tick.state.rates[axis].to()))).unwrap();
    out
}

fn sampled_system_is_integrated_exactly<T: Float>() {
    for (axis, c, q0) in CASES {
        let (mut q, mut w) = (q0, 0.0);
        let mut worst = 0.0f64;
        for (k, &(q_sim, w_sim)) in run::<T>(axis, c, q0).iter().enumerate() {
            worst = worst.max((q_sim - q).abs()).max((w_sim - w).abs());
            assert!(worst <= 2e3 * T::EPS * q0.abs() + 1e-300, "axis {axis} c {c}: tick {k}: {q_sim} vs {q}");
            // The sampled system: acceleration −q_k − c q̇_k held over [t_k, t_k+dt).
            let a = -q - c * w;
            q += DT * w + 0.5 * DT * DT * a;
            w += DT * a;
        }
    }
}
for_both_floats!(sampled_system_is_integrated_exactly);

/// The zero-order hold perturbs the acceleration by δ(t) = −(q(t) − q_k) −
/// c (q̇(t) − q̇_k) = −∫ from t_k to t of (q̇ + c q̈), so |δ| ≤ dt·sup|q̇ + c q̈|.
/// The error obeys ë + c ė + e = δ, whose impulse response h ≥ 0 (c ≥ 2) has
/// ∫h = 1, so |e(t)| ≤ dt·sup|q̇ + c q̈| (to first order in dt). That bound is
/// rigorous but about ten times the observed error: δ changes sign within a
/// tick and averages half its peak.
fn continuous_solution_within_the_hold_bound<T: Float>() {
    for (axis, c, q0) in CASES {
        let samples: std::vec::Vec<_> = (0..=STEPS).map(|k| continuous(c, q0, k as f64 * DT)).collect();
        let sup = samples.iter().fold(0.0f64, |m, s| m.max((s.1 + c * s.2).abs()));
        let bound = DT * sup + 1e3 * T::EPS * q0.abs();
        let mut worst = 0.0f64;
        for ((q_sim, _), (q, _, _)) in run::<T>(axis, c, q0).into_iter().zip(samples) {
            worst = worst.max((q_sim - q).abs());
        }
        eprintln!("axis {axis} c {c} q0 {q0}: |q_sim - q| <= {worst:.3e}, bound {bound:.3e}");
        assert!(worst <= bound, "axis {axis} c {c}: error {worst:e} > bound {bound:e}");
        assert!(worst > 0.0, "the hold must perturb the continuous solution");
    }
}
for_both_floats!(continuous_solution_within_the_hold_bound);
