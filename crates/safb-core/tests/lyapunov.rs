//! Along every paper scenario each channel's Lyapunov function (MODEL.md §4)
//! `V = ½e² + ½q̇² + Σ φ̃k²/(2γk)` must not rise: V̇ = −c q̇² ≤ 0 in
//! continuous time.
//!
//! The discrete loop holds the law's acceleration a = −e_k − c q̇_k over the
//! tick (zero-order hold). Along the held motion, q̇(τ) = q̇_k + aτ and
//! e(τ) − e_k = q̇_k τ + aτ²/2, so V̇ = q̇(τ)(e(τ) − e_k) − c q̇(τ) q̇_k and,
//! integrated over one tick, the positive part of ΔV is at most
//!
//! ```text
//! A_k = dt² (q̇_k² + c |q̇_k a|)/2 + dt³ |q̇_k a| + dt⁴ a²/8
//! ```
//!
//! (the dt⁴ term is exact at a turning point: from rest V rises by
//! q0² dt⁴/8). On top of the hold, the plant's coupling terms move within the
//! tick while the law cancelled their values at t_k, and Ωr changes at the
//! tick (the law used Ωr_k, the rotors deliver Ωr_{k+1}). That unmatched
//! acceleration d is bounded from the model by the change of each coupling
//! factor over the tick (|a4|·|φ̇|·|ΔΩr| + |a4|·|Δφ̇|·|Ωr| + |a3|·|Δ(φ̇ψ̇)| for
//! pitch, and so on; |Δ(cφcθ)|·U1/m for altitude), plus the rounding of the
//! acceleration, 4ε × its largest term, and of the rotor map, whose
//! differential forces are differences of squared speeds ~U1/4b (so they
//! carry 4ε·U1 of rounding: 4ε·U1·b1 of roll acceleration, and so on); it lifts V by ≤ dt·max|q̇|·|d|, with
//! max|q̇| ≤ |q̇_k| + (|a| + d)·dt over the tick.
//! The forward-Euler adaptation moves φ̂j by dt·γj·q̇_k·Yj,k where the plant
//! integrates q̇(t)·Yj(t): the mismatch lifts V by ≤ |φ̃j|·dt·|Δ(q̇ Yj)|, and
//! the step itself adds (Δφ̂j)²/(2γj); and an estimate moves by whole ulps
//! (its compensated sum rounds into it), which moves φ̃j²/(2γj) by up to
//! (|φ̃j| + ulp)·ulp/γj. We allow
//! ΔV_k ≤ 2 (A_k + dt·max|q̇|·d_k + adaptation terms) (the factor covers
//! higher orders), plus 8 ε V_k and (ε q0)² for the rounding of V itself. Over the run the excited channel's V must fall by
//! three orders of magnitude.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

mod common;
use common::Float;
use safb_core::{AdaptiveBackstepping, Channel, Estimates, PaperFigure, Scenario, Tick};

/// Per channel (roll, pitch, yaw, altitude): (e, q̇) at a row.
fn errors<T: Float>(tick: &Tick<T>) -> [(f64, f64); 4] {
    let x = &tick.state;
    [
        (x.attitude.x.to(), x.rates.x.to()),
        (x.attitude.y.to(), x.rates.y.to()),
        (x.attitude.z.to(), x.rates.z.to()),
        (x.position.z.to(), x.velocity.z.to()),
    ]
}

/// Per channel, V = ½e² + ½q̇² + Σ φ̃k²/(2γk) of MODEL.md §4 at a row,
/// computed here from the row's state and estimates (those U_k was computed
/// with), and checked against the law's own `lyapunov` to rounding.
fn lyapunov<T: Float>(tick: &Tick<T>, truth: &Estimates<T>, s: &Scenario<T>) -> [f64; 4] {
    let sp = [s.setpoint.roll, s.setpoint.pitch, s.setpoint.yaw, s.setpoint.altitude].map(common::Float::to);
    let term = |j: usize| {
        let gamma = s.gains.adaptation[j].to();
        let tilde = (truth.values[j] - tick.estimates.values[j]).to();
        if gamma > 0.0 {
            tilde * tilde / (2.0 * gamma)
        } else {
            0.0
        }
    };
    let estimates = [term(0) + term(1) + term(2), term(3) + term(4) + term(5), term(6) + term(7), term(8) + term(9)];
    let v: [f64; 4] = core::array::from_fn(|ch| {
        let (q, rate) = errors(tick)[ch];
        let e = q - sp[ch];
        0.5 * (e * e + rate * rate) + estimates[ch]
    });
    let ctrl = AdaptiveBackstepping::paper(tick.estimates, &s.gains, s.setpoint, s.dt).unwrap();
    let law = ctrl.lyapunov(&tick.state, truth).map(common::Float::to);
    for ch in 0..4 {
        assert!(
            (law[ch] - v[ch]).abs() <= 16.0 * T::EPS * v[ch].abs().max(1e-30),
            "{}: V {} vs {}",
            Channel::ALL[ch],
            law[ch],
            v[ch]
        );
    }
    v
}

/// Bounds on the unmatched acceleration of each channel over the tick from
/// row `k` to row `n` (see the module docs).
fn unmatched<T: Float>(k: &Tick<T>, n: &Tick<T>, s: &Scenario<T>, law: [f64; 4]) -> [f64; 4] {
    let quad = safb_core::Quadrotor::new(s.params).unwrap();
    let co = quad.coefficients();
    let (a1, a2, a3, a4, a5) = (co.a1.to(), co.a2.to(), co.a3.to(), co.a4.to(), co.a5.to());
    let w = |t: &Tick<T>| [t.state.rates.x.to(), t.state.rates.y.to(), t.state.rates.z.to()];
    let (w0, w1) = (w(k), w(n));
    let dw = [w1[0] - w0[0], w1[1] - w0[1], w1[2] - w0[2]];
    let (om0, om1) = (k.omega_r.to(), n.omega_r.to());
    let d_om = om1 - om0;
    let d_prod = |i: usize, j: usize| (w1[i] * w1[j] - w0[i] * w0[j]).abs();
    let cc = |t: &Tick<T>| t.state.attitude.x.to().cos() * t.state.attitude.y.to().cos();
    let thrust_accel = k.input.thrust.to() / s.params.mass.to();
    let eps4 = 4.0 * T::EPS;
    let g = s.params.gravity.to();
    // Rounding of the rotor map's differential forces, as accelerations.
    let rotor = eps4 * k.input.thrust.to().abs();
    let drag_per_thrust = (s.params.drag_factor / s.params.thrust_factor).to();
    [
        a2.abs() * ((w0[1].abs() + dw[1].abs()) * d_om.abs() + dw[1].abs() * om1.abs())
            + a1.abs() * d_prod(1, 2)
            + eps4 * (law[0].abs() + (a2 * w0[1] * om1).abs() + (a1 * w0[1] * w0[2]).abs())
            + rotor * co.b1.to(),
        a4.abs() * ((w0[0].abs() + dw[0].abs()) * d_om.abs() + dw[0].abs() * om1.abs())
            + a3.abs() * d_prod(0, 2)
            + eps4 * (law[1].abs() + (a4 * w0[0] * om1).abs() + (a3 * w0[0] * w0[2]).abs())
            + rotor * co.b2.to(),
        a5.abs() * d_prod(0, 1)
            + eps4 * (law[2].abs() + (a5 * w0[0] * w0[1]).abs())
            + rotor * drag_per_thrust * co.b3.to(),
        (cc(n) - cc(k)).abs() * thrust_accel + eps4 * g,
    ]
}

/// q̇·Yj for each estimate φ̂1…φ̂10 at a row, with the inputs Ū and Ωr that
/// are held over the tick.
fn drivers<T: Float>(t: &Tick<T>, held: &Tick<T>, omega_r: f64) -> [f64; 10] {
    let x = &t.state;
    let (p, q, r, zd) = (x.rates.x.to(), x.rates.y.to(), x.rates.z.to(), x.velocity.z.to());
    let cc = x.attitude.x.to().cos() * x.attitude.y.to().cos();
    let u = held.input.to_array().map(common::Float::to);
    [
        p * u[1],
        -p * q * omega_r,
        p * q * r,
        q * u[2],
        -q * p * omega_r,
        q * p * r,
        r * u[3],
        r * p * q,
        -zd,
        zd * cc * u[0],
    ]
}

/// The adaptation's lift of each channel's V over the tick from `k` to `n`.
fn adaptation<T: Float>(k: &Tick<T>, n: &Tick<T>, truth: &Estimates<T>, s: &Scenario<T>) -> [f64; 4] {
    let dt = s.dt.to();
    let omega_r = n.omega_r.to();
    let (d0, d1) = (drivers(k, k, omega_r), drivers(n, k, omega_r));
    let term = |j: usize| {
        let tilde = (truth.values[j] - k.estimates.values[j]).to();
        let step = (n.estimates.values[j] - k.estimates.values[j]).to();
        let gamma = s.gains.adaptation[j].to();
        if gamma == 0.0 {
            return 0.0;
        }
        let euler = step * step / (2.0 * gamma);
        // An estimate is resolved to an ulp (its compensated sum rounds into
        // it a whole ulp at a time): V's term φ̃²/(2γ) moves by up to
        // (|φ̃| + ulp)·ulp/γ when it does.
        let ulp = 2.0 * T::EPS * k.estimates.values[j].to().abs();
        tilde.abs() * dt * (d1[j] - d0[j]).abs() + euler + (tilde.abs() + ulp) * ulp / gamma
    };
    [term(0) + term(1) + term(2), term(3) + term(4) + term(5), term(6) + term(7), term(8) + term(9)]
}

/// The paper's nine scenarios, then figures 2, 6 and 10 with every estimate
/// 30 % off its true value and γ alternating 2 and 0.5 (far above the
/// paper's 0.01, so the adaptation really works; not 1, so that Γ and Γ⁻¹
/// differ and a wrong weighting of V's estimate terms shows).
fn scenarios<T: Float>() -> impl Iterator<Item = (PaperFigure, Scenario<T>)> {
    let paper = PaperFigure::ALL.into_iter().map(|f| (f, f.scenario()));
    let mismatched = [2, 6, 10].into_iter().filter_map(PaperFigure::get).map(|f| {
        let mut s: Scenario<T> = f.scenario();
        let quad = safb_core::Quadrotor::new(s.params).unwrap();
        let mut estimates = Estimates::true_values(&quad);
        for (j, phi) in estimates.values.iter_mut().enumerate() {
            *phi *= T::f(if j % 2 == 0 { 1.3 } else { 0.7 });
        }
        s.initial_estimates = Some(estimates);
        s.gains.adaptation = core::array::from_fn(|j| T::f(if j % 2 == 0 { 2.0 } else { 0.5 }));
        (f, s)
    });
    paper.chain(mismatched)
}

fn lyapunov_never_rises_beyond_the_hold<T: Float>() {
    for (fig, scenario) in scenarios::<T>() {
        let mut sim = scenario.closed_loop().unwrap();
        let truth = Estimates::true_values(sim.plant());
        let dt = scenario.dt.to();
        let c = scenario.gains.c_vector().map(common::Float::to);
        let rate_gain = [c[1], c[3], c[5], c[7]];
        let floor = (T::EPS * fig.initial_angle).powi(2);
        let mut previous: Option<(Tick<T>, [f64; 4])> = None;
        let (mut first, mut last) = ([0.0; 4], [0.0; 4]);
        let mut worst = 0.0f64;
        sim.run(scenario.steps().unwrap(), |tick| {
            let v = lyapunov(tick, &truth, &scenario);
            match &previous {
                None => first = v,
                Some((row, v0)) => {
                    let ew = errors(row);
                    let law = core::array::from_fn(|ch| -ew[ch].0 - rate_gain[ch] * ew[ch].1);
                    let d = unmatched(row, tick, &scenario, law);
                    let adapt = adaptation(row, tick, &truth, &scenario);
                    for ch in 0..4 {
                        let (w, a) = (ew[ch].1, law[ch]);
                        let hold = dt * dt * (w * w + rate_gain[ch] * (w * a).abs()) / 2.0
                            + dt.powi(3) * (w * a).abs()
                            + dt.powi(4) * a * a / 8.0;
                        let coupling = dt * (w.abs() + (a.abs() + d[ch]) * dt) * d[ch];
                        let allowed = 2.0 * (hold + coupling + adapt[ch]) + 8.0 * T::EPS * v0[ch] + floor;
                        let rise = v[ch] - v0[ch];
                        worst = worst.max(rise / allowed);
                        assert!(
                            rise <= allowed,
                            "figure {} {}: tick {}: V rose by {rise:e} > {allowed:e} (V = {:e})",
                            fig.figure,
                            Channel::ALL[ch],
                            tick.k,
                            v0[ch]
                        );
                    }
                }
            }
            previous = Some((*tick, v));
            last = v;
        })
        .unwrap();
        let excited = match fig.channel {
            Channel::Roll => 0,
            Channel::Pitch => 1,
            _ => 2,
        };
        if scenario.initial_estimates.is_none() {
            assert!(last[excited] < 1e-3 * first[excited], "figure {}: V fell only to {:e}", fig.figure, last[excited]);
        } else {
            // The estimate errors stay in V (adaptation stops with q̇): V falls, not to zero.
            assert!(last[excited] < first[excited], "figure {}: V did not fall", fig.figure);
        }
        eprintln!(
            "figure {:2} ({}, {}): worst per-tick rise / allowance = {worst:.3}, V {} fell from {:.3e} to {:.3e}",
            fig.figure,
            core::any::type_name::<T>(),
            if scenario.initial_estimates.is_some() { "estimates 30 % off, γ = 2, 0.5" } else { "paper" },
            fig.channel,
            first[excited],
            last[excited]
        );
    }
}
for_both_floats!(lyapunov_never_rises_beyond_the_hold);
