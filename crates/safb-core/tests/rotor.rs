//! The rotor map (MODEL.md §2): U ↔ Ω² round trip, and clipping that hands
//! the plant the forces the clipped speeds really produce.

#![allow(clippy::unwrap_used)]

mod common;
use common::Float;
use nalgebra::Vector4;
use safb_core::{Input, Params, Quadrotor};

fn round_trip<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    let inputs = [[6.4, 0.0, 0.0, 0.0], [7.0, 0.05, -0.03, 1e-3], [3.0, -0.2, 0.1, -2e-3], [12.0, 0.0, 0.3, 0.0]];
    for u in inputs {
        let u = Input::from_array(u.map(T::f));
        let w = quad.rotor_speeds_squared(&u);
        assert!(w.iter().all(|&wi| wi > T::zero()), "{w}");
        let (back, _) = quad.rotor_output(&w);
        for (a, b) in u.to_array().into_iter().zip(back.to_array()) {
            assert!((a - b).abs().to() <= 16.0 * T::EPS * u.thrust.to(), "{a} vs {b}");
        }
        let a = quad.actuate(&u);
        assert!(!a.saturated);
        assert_eq!(a.speeds_squared, w);
    }
}
for_both_floats!(round_trip);

/// Ωr = Ω2 + Ω4 − Ω1 − Ω3 from the speeds themselves, and the hover speed.
fn residual_speed_and_hover<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    let w = Vector4::new(T::f(100.0), T::f(400.0), T::f(900.0), T::f(1600.0));
    let (u, omega_r) = quad.rotor_output(&w);
    assert!((omega_r - T::f(20.0 + 40.0 - 10.0 - 30.0)).abs().to() < 1e-4);
    let b = quad.params().thrust_factor;
    assert!((u.thrust - b * T::f(3000.0)).abs().to() < 1e-9);
    assert!((u.roll_force - b * T::f(1200.0)).abs().to() < 1e-9);
    assert!((u.pitch_force - b * T::f(800.0)).abs().to() < 1e-9);
    let p = quad.params();
    let hover = Input { thrust: p.mass * p.gravity, ..Input::default() };
    let a = quad.actuate(&hover);
    let omega = a.speeds_squared.map(nalgebra::ComplexField::sqrt);
    let expected = p.hover_rotor_speed();
    assert!(omega.iter().all(|&o| (o - expected).abs().to() < 1e-3 * expected.to()), "{omega}");
    assert!(a.omega_r.abs().to() < 1e-3);
    // √(m g / 4b) = √(0.65 · 9.81 / (4 · 3.13e-5)) = 225.68 rad/s (MODEL.md §3's vehicle).
    assert!((expected.to() - 225.7).abs() < 0.1);
}
for_both_floats!(residual_speed_and_hover);

fn clipping_below_zero_gives_what_the_clipped_speeds_produce<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    // A roll force too large for this thrust: Ω2² < 0 is commanded.
    let u = Input { thrust: T::f(1.0), roll_force: T::f(0.9), pitch_force: T::zero(), yaw_moment: T::zero() };
    let w = quad.rotor_speeds_squared(&u);
    assert!(w.y < T::zero());
    let a = quad.actuate(&u);
    assert!(a.saturated);
    assert_eq!(a.speeds_squared.y, T::zero());
    let (expected, omega_r) = quad.rotor_output(&a.speeds_squared);
    assert_eq!(a.input, expected);
    assert_eq!(a.omega_r, omega_r);
    // Less roll force than commanded, and exactly b·Ω4² of it.
    assert!(a.input.roll_force < u.roll_force);
    assert_eq!(a.input.roll_force, quad.params().thrust_factor * a.speeds_squared.w);
}
for_both_floats!(clipping_below_zero_gives_what_the_clipped_speeds_produce);

fn clipping_above_the_limit<T: Float>() {
    let params = Params::<T>::paper().with_thrust_to_weight(T::f(2.0));
    let max = params.max_rotor_speed.unwrap();
    let quad = Quadrotor::new(params).unwrap();
    let weight = params.mass * params.gravity;
    let u = Input { thrust: T::f(3.0) * weight, ..Input::default() };
    let a = quad.actuate(&u);
    assert!(a.saturated);
    for wi in a.speeds_squared.iter() {
        assert_eq!(*wi, max * max);
    }
    // T/W = 2: the limit delivers exactly twice the weight.
    assert!((a.input.thrust / weight - T::f(2.0)).abs().to() < 1e3 * T::EPS);
    // No limit: nothing clips.
    assert!(!Quadrotor::<T>::paper().actuate(&u).saturated);
}
for_both_floats!(clipping_above_the_limit);

fn non_finite_commands_stop_the_rotor<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    for bad in [T::f(f64::NAN), T::f(f64::INFINITY), T::f(f64::NEG_INFINITY)] {
        let a = quad.actuate(&Input { thrust: bad, ..Input::default() });
        assert!(a.saturated);
        assert!(a.speeds_squared.iter().all(|w| w.is_finite() && *w >= T::zero()));
        assert!(a.input.is_finite() && a.omega_r.is_finite());
    }
}
for_both_floats!(non_finite_commands_stop_the_rotor);
