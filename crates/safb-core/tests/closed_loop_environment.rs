//! The tracking law flown with motor lag and with a gust, each scored
//! against what the equations predict.

#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // tick counts from durations
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::{Complex, Vector3, Vector4};
use safb_core::{
    ClosedLoop, Disturbance, Gust, Hold, Params, Quadrotor, ShapedSetpoint, Shaping, State, Tracking, TrackingGains,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

fn hover<T: Float>() -> State<T> {
    let mut x = State::zeros();
    x.position.z = T::f(1.0);
    x
}

/// MODEL.md §8 S3's step to (2, 0, 3) with first-order motor lag,
/// τ = 30 ms. Every tick the plant must fly the lagged speeds
/// Ω_{k+1} = Ω_cmd + (Ω_k − Ω_cmd) e^(−dt/τ) of the clipped command, the
/// rotors starting at hover; and since the lag has unit DC gain it moves no
/// equilibrium: the vehicle ends on the target as it does without lag.
fn a_step_with_motor_lag<T: Float>() {
    let p = Params::<T>::paper().with_thrust_to_weight(T::f(2.0));
    let plant = Quadrotor::new(p).unwrap();
    let target = ShapedSetpoint::new(v3(2.0, 0.0, 3.0), T::f(0.0), Shaping::default()).unwrap();
    let ctrl = Tracking::new(p, TrackingGains::default(), target, T::f(1e-3)).unwrap();
    let tau = 0.03;
    let mut sim = ClosedLoop::new(plant, ctrl, hover()).unwrap().with_motor_lag(T::f(tau)).unwrap();
    let decay = (-1e-3 / tau).exp();
    let mut speeds = Vector4::repeat(p.hover_rotor_speed().to());
    let mut lagging = 0usize;
    for k in 0..15_000 {
        let mut commanded = None;
        let row = sim
            .tick_with(|u| {
                commanded = Some(u);
                u
            })
            .unwrap();
        let (clipped, _) = plant.clip_speeds_squared(&plant.rotor_speeds_squared(&commanded.unwrap()));
        let target_speeds = clipped.map(|w| w.to().max(0.0).sqrt());
        speeds = target_speeds.zip_map(&speeds, |cmd, now| cmd + (now - cmd) * decay);
        let squared = speeds.map(|s| T::f(s * s));
        let (expected, _) = plant.rotor_output(&squared);
        let scale = expected.thrust.to().abs();
        for (got, want) in row.input.to_array().iter().zip(expected.to_array()) {
            assert!((got.to() - want.to()).abs() <= 64.0 * T::EPS * scale, "tick {k}: {:?} vs {expected:?}", row.input);
        }
        lagging += usize::from((target_speeds - speeds).abs().max() > 1.0);
    }
    assert!(lagging > 100, "the lag never showed: {lagging} ticks");
    let end = sim.state().position;
    assert!((end - v3(2.0, 0.0, 3.0)).norm().to() < 0.01, "{end:?}");
    assert!(sim.state().velocity.norm().to() < 0.01);
}
for_both_floats!(a_step_with_motor_lag);

/// Hover in a Gauss–Markov gust, force σ = 0.2 N per axis, τ_g = 2 s. With
/// the tracking law's horizontal loop (c1, c2, kI of MODEL.md §6.4) the
/// error obeys e''' + (c1 + c2) e'' + (1 + c1 c2 + kI) e' + c2 kI e = f'/m,
/// so its stationary variance is
///
/// ```text
/// σ_e² = (1/π) ∫₀^∞ |jω / (m P(jω))|² · 2σ²τ_g / (1 + ω²τ_g²) dω
/// P(s) = s³ + (c1 + c2)s² + (1 + c1c2 + kI)s + c2 kI
/// ```
///
/// 7.7 cm RMS per axis (the attitude loop and the 5 Hz feedback low-pass,
/// fast beside these poles, are left out). The run: 200 s after 20 s of
/// settling, x and y pooled, at a 4 ms tick (the prediction does not
/// depend on it; the gust is discretised exactly at any tick). The error's correlation time is a few seconds
/// (the slow pole −0.30 s⁻¹ and τ_g), some 50 independent samples, so the
/// sample RMS scatters by about 10 %: it must land within 35 %.
#[test]
fn hover_in_a_gust_scatters_as_the_linear_loop_predicts() {
    let p = Params::<f64>::paper().with_thrust_to_weight(2.0);
    let plant = Quadrotor::new(p).unwrap();
    let gains = TrackingGains::<f64>::default();
    let dt = 4e-3;
    let ctrl = Tracking::new(p, gains, Hold::new(v3(0.0, 0.0, 1.0), 0.0).unwrap(), dt).unwrap();
    let (sigma, tau) = (0.2, 2.0);
    let gust = Gust { force: sigma, torque: 0.0, time_constant: tau, seed: 3 };
    let disturbance = Disturbance { gust: Some(gust), ..Disturbance::default() };
    let mut sim = ClosedLoop::new(plant, ctrl, hover()).unwrap().with_disturbance(disturbance).unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    sim.run((220.0 / dt) as usize, |row| {
        if row.time >= 20.0 {
            sum += row.state.position.x.powi(2) + row.state.position.y.powi(2);
            n += 2;
        }
    })
    .unwrap();
    let rms = (sum / n as f64).sqrt();
    let h = gains.horizontal;
    let poly = [h.c1 + h.c2, 1.0 + h.c1 * h.c2 + h.k_i, h.c2 * h.k_i];
    let (steps, top) = (200_000, 200.0);
    let predicted = ((0..steps)
        .map(|i| {
            let w = (f64::from(i) + 0.5) * top / f64::from(steps);
            let s = Complex::new(0.0, w);
            let loop_poly = s * s * s + s * s * poly[0] + s * poly[1] + poly[2];
            let gain = (s / (loop_poly * p.mass)).norm_sqr();
            gain * 2.0 * sigma * sigma * tau / (1.0 + (w * tau).powi(2)) * top / f64::from(steps)
        })
        .sum::<f64>()
        / core::f64::consts::PI)
        .sqrt();
    assert!((predicted - 0.077).abs() < 1e-3, "{predicted}");
    assert!((rms / predicted - 1.0).abs() < 0.35, "RMS {rms} m, predicted {predicted} m");
}
