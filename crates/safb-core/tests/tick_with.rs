//! `ClosedLoop::tick_with` (a residual added to the law's command) and
//! `ClosedLoop::tick_open` (the law bypassed), the ticks `safb.gym` flies.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use safb_core::{Input, Params, Quadrotor, Scenario, State};

fn scenario<T: Float>() -> Scenario<T> {
    let mut s = Scenario::<T>::paper(2).unwrap();
    s.params = Params::paper().with_thrust_to_weight(T::f(2.0));
    s.initial_state.position.z = T::one();
    s
}

/// With the identity, `tick_with` is `tick`, row for row.
fn identity_residual_is_tick<T: Float>() {
    let s = scenario::<T>();
    let (mut a, mut b) = (s.closed_loop().unwrap(), s.closed_loop().unwrap());
    for _ in 0..500 {
        assert_eq!(a.tick().unwrap(), b.tick_with(|u| u).unwrap());
    }
    assert_eq!(a.state(), b.state());
}
for_both_floats!(identity_residual_is_tick);

/// A residual goes through the rotor map and clip: the row's input is what
/// the clipped rotors give, and a huge residual saturates.
fn residual_is_clipped<T: Float>() {
    let mut sim = scenario::<T>().closed_loop().unwrap();
    let row = sim.tick_with(|u| Input { thrust: u.thrust + T::f(1e6), ..u }).unwrap();
    assert!(row.saturated);
    let max = sim.plant().params().max_rotor_speed.unwrap();
    let full = T::f(4.0) * sim.plant().params().thrust_factor * max * max;
    assert!((row.input.thrust - full).abs().to() <= 1e-9 * full.to() + 4.0 * T::EPS * full.to());
}
for_both_floats!(residual_is_clipped);

/// The row's per-channel saturation is the clip's: a roll force past the
/// rotors' reach clips rotors 2 and 4 (roll, and with them the thrust and
/// yaw), not 1 and 3 (pitch).
fn row_carries_the_channels_the_clip_touched<T: Float>() {
    let mut sim = scenario::<T>().closed_loop().unwrap();
    let row = sim.tick_with(|u| Input { roll_force: u.roll_force + T::f(100.0), ..u }).unwrap();
    let expected = safb_core::Saturation { thrust: true, roll: true, pitch: false, yaw: true };
    assert_eq!(row.saturation, expected);
    assert!(row.saturated);
    let row = scenario::<T>().closed_loop().unwrap().tick().unwrap();
    assert_eq!(row.saturation, safb_core::Saturation::NONE);
    assert!(!row.saturated);
}
for_both_floats!(row_carries_the_channels_the_clip_touched);

/// `tick_open` flies the input alone: the law's estimates do not move and the
/// plant steps as `Quadrotor::step` with the actuated input.
fn open_tick_bypasses_the_law<T: Float>() {
    let s = scenario::<T>();
    let mut sim = s.closed_loop().unwrap();
    let before = sim.controller().estimates();
    let plant = Quadrotor::new(s.params).unwrap();
    let u = Input { thrust: T::f(7.0), roll_force: T::f(0.01), pitch_force: T::f(-0.02), yaw_moment: T::f(1e-4) };
    let mut x: State<T> = s.initial_state;
    for _ in 0..200 {
        let a = sim.tick_open(&u).unwrap();
        let expected = plant.actuate(&u);
        assert_eq!(a.input, expected.input);
        x = plant.step(&x, &expected.input, expected.omega_r, s.dt);
        assert_eq!(*sim.state(), x);
    }
    assert_eq!(sim.controller().estimates(), before);
    assert_eq!(sim.tick_index(), 200);
}
for_both_floats!(open_tick_bypasses_the_law);
