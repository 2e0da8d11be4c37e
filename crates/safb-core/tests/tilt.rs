//! One tilt floor for every law: cos φ cos θ < `MIN_COS_TILT` is refused
//! with `Error::ThrustAxisDegenerate`, and every command above it is finite.
//! φ and θ swept on a 1° grid over [−180°, 180°], for each law and float.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::Vector3;
use safb_core::{
    AdaptiveBackstepping, Controller, Error, Estimates, Gains, Hold, Params, Pid, PidGains, Quadrotor, Setpoint, State,
    Tracking, TrackingGains, MIN_COS_TILT,
};

/// Each law's command at every (φ, θ) of the grid: finite, or refused
/// exactly where cos φ cos θ (in T) is below the floor.
fn every_law_refuses_past_the_floor<T: Float>() {
    let p = Params::<T>::paper().with_thrust_to_weight(T::f(2.0));
    let quad = Quadrotor::new(p).unwrap();
    let dt = T::f(1e-3);
    let hold = || Hold::new(Vector3::new(T::f(0.0), T::f(0.0), T::f(1.0)), T::f(0.0)).unwrap();
    let paper =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &Gains::paper_pitch_yaw(), Setpoint::default(), dt)
            .unwrap();
    let tracking = Tracking::new(p, TrackingGains::default(), hold(), dt).unwrap();
    let pid = Pid::new(p, PidGains::default(), hold(), dt).unwrap();
    let (mut refused, mut accepted) = (0, 0);
    for i in -180..=180 {
        for j in -180..=180 {
            let mut x = State::<T>::zeros();
            x.attitude = Vector3::new(T::f(f64::from(i).to_radians()), T::f(f64::from(j).to_radians()), T::f(0.0));
            x.rates = Vector3::new(T::f(0.3), T::f(-0.2), T::f(0.1));
            x.position.z = T::f(1.0);
            let (_, [c1, c2]) = T::sin_and_cos_lanes([x.attitude.x, x.attitude.y]);
            let below = (c1 * c2).to() < MIN_COS_TILT;
            let inputs = [
                Controller::command(&mut paper.clone(), T::f(0.0), &x, T::f(0.0)).map(|c| c.input),
                Controller::command(&mut tracking.clone(), T::f(0.0), &x, T::f(0.0)).map(|c| c.input),
                Controller::command(&mut pid.clone(), T::f(0.0), &x, T::f(0.0)).map(|c| c.input),
            ];
            for (law, u) in ["paper", "tracking", "pid"].iter().zip(inputs) {
                match u {
                    Err(Error::ThrustAxisDegenerate { .. }) if below => refused += 1,
                    Ok(u) if !below => {
                        assert!(u.is_finite(), "{law} at ({i}°, {j}°): non-finite command {u:?}");
                        accepted += 1;
                    }
                    other => panic!("{law} at ({i}°, {j}°), cos φ cos θ = {}: {other:?}", (c1 * c2).to()),
                }
            }
        }
    }
    assert!(refused > 0 && accepted > 0);
    // Exactly π/2 (cos ≈ 6e-17 > 0 in floating point) is refused.
    let mut x = State::<T>::zeros();
    x.attitude.x = T::f(core::f64::consts::FRAC_PI_2);
    assert!(matches!(paper.command(&x, T::f(0.0)), Err(Error::ThrustAxisDegenerate { .. })));
}
for_both_floats!(every_law_refuses_past_the_floor);

/// A step that would leave the floats is refused, not returned as NaN.
fn huge_inputs_are_refused_by_the_checked_step<T: Float>() {
    let quad = Quadrotor::<T>::paper();
    let big = T::f(if T::EPS > 1e-10 { 3e38 } else { 1e308 });
    let u = safb_core::Input::from_array([big; 4]);
    assert_eq!(quad.step_checked(&State::zeros(), &u, T::f(0.0), T::f(1e-3)), Err(Error::NonFiniteState));
    let fine = quad.step_checked(&State::zeros(), &safb_core::Input::default(), T::f(0.0), T::f(1e-3)).unwrap();
    assert!(fine.is_finite());
}
for_both_floats!(huge_inputs_are_refused_by_the_checked_step);
