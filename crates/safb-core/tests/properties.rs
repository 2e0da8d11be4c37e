//! Property tests over generated inputs — NaN, ±Inf, subnormals, ±0, huge
//! and tiny values, adversarial estimates: every call returns a finite
//! result or a typed error, never a panic and never a non-finite value
//! behind an `Ok`; and inside each law's region of valid input it must
//! command, while outside it the refusal names the bad field.
//!
//! CI runs proptest's default budget (256 cases a property). The scale run,
//! thirteen properties × 10⁵ cases = 10⁶ cases:
//!
//! ```text
//! PROPTEST_CASES=100000 cargo test --release -p safb-core --test properties
//! ```

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

use std::fmt::Write as _;

use nalgebra::Vector3;
use proptest::prelude::*;
use safb_core::{
    AdaptiveBackstepping, Controller, Error, Estimates, Gains, Hold, Input, Params, Pid, PidGains, Quadrotor,
    Saturation, Scenario, Setpoint, State, Tracking, TrackingGains,
};

/// Any f64, weighted toward the edges: NaN, ±Inf, ±0, subnormals, the
/// extremes, tiny and huge magnitudes, and ordinary values.
fn edgy() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -10.0f64..10.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE / 4.0),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => (-300i32..300).prop_map(|e| 10f64.powi(e)),
        1 => (-300i32..300).prop_map(|e| -(10f64.powi(e))),
        2 => proptest::num::f64::ANY,
    ]
}

/// The paper-order state components' names, as the core's errors give them.
const STATE_NAMES: [&str; 12] = ["x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8", "x9", "x10", "x11", "x12"];

/// A state whose every component is edgy.
fn state() -> impl Strategy<Value = State<f64>> {
    proptest::array::uniform12(edgy()).prop_map(State::from_paper_array)
}

/// A state that is mostly ordinary (so the laws get past the measurement
/// guard), with any one component edgy.
fn near_state() -> impl Strategy<Value = State<f64>> {
    (proptest::array::uniform12(-2.0f64..2.0), 0usize..13, edgy()).prop_map(|(mut x, i, v)| {
        if let Some(slot) = x.get_mut(i) {
            *slot = v;
        }
        State::from_paper_array(x)
    })
}

fn input() -> impl Strategy<Value = Input<f64>> {
    proptest::array::uniform4(edgy()).prop_map(Input::from_array)
}

fn finite_input(u: &Input<f64>) -> bool {
    u.to_array().iter().all(|v| v.is_finite())
}

fn vehicle() -> (Params<f64>, Quadrotor<f64>) {
    let p = Params::paper().with_thrust_to_weight(2.0);
    (p, Quadrotor::new(p).unwrap())
}

/// A law's command, then the mixer and adapt: finite or typed errors.
fn exercise<C: Controller<f64>>(ctrl: &mut C, quad: &Quadrotor<f64>, t: f64, x: &State<f64>, omega_r: f64) {
    match ctrl.command(t, x, omega_r) {
        Ok(cmd) => {
            let u = C::input(&cmd);
            assert!(finite_input(&u), "Ok command with a non-finite input {u:?} at {x:?}");
            let applied = quad.actuate(&u);
            assert!(finite_input(&applied.input) && applied.omega_r.is_finite());
            let before = ctrl.estimates();
            match ctrl.adapt(&cmd, &applied.input, &Saturation::NONE) {
                Ok(()) => {
                    let e = ctrl.estimates();
                    assert!(e.as_ref().iter().all(|v| v.is_finite()), "non-finite estimates after adapt");
                }
                // An overflow is refused, changing nothing.
                Err(Error::NonFiniteEstimate { .. }) => {
                    let bits = |e: &C::Estimates| e.as_ref().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&ctrl.estimates()), bits(&before), "a refused adapt changed the estimates");
                }
                Err(e) => panic!("adapt refused a finite applied input: {e:?}"),
            }
        }
        Err(
            Error::NonFiniteMeasurement { .. }
            | Error::ThrustAxisDegenerate { .. }
            | Error::NonFiniteCommand { .. }
            | Error::InvalidEffectiveness { .. },
        ) => {}
        Err(e) => panic!("unexpected error kind {e:?}"),
    }
}

proptest! {
    #[test]
    fn paper_law_is_finite_or_refuses(x in near_state(), omega_r in edgy(), scale in proptest::array::uniform10(edgy())) {
        let (_, quad) = vehicle();
        let truth = Estimates::true_values(&quad);
        let mut ctrl = AdaptiveBackstepping::paper(truth, &Gains::paper_pitch_yaw(), Setpoint::default(), 1e-3).unwrap();
        // Adversarial estimates: the truth scaled by anything (refused when invalid).
        let phi: [f64; 10] = core::array::from_fn(|k| truth.values[k] * scale[k]);
        let _ = ctrl.set_estimates(Estimates { values: phi });
        exercise(&mut ctrl, &quad, 0.0, &x, omega_r);
    }

    #[test]
    fn tracking_law_is_finite_or_refuses(x in near_state(), omega_r in edgy(), t in edgy(), scale in proptest::array::uniform13(edgy())) {
        let (p, quad) = vehicle();
        let target = Hold::new(Vector3::new(0.5, -0.5, 1.0), 0.1).unwrap();
        let mut ctrl = Tracking::new(p, TrackingGains::default(), target, 1e-3).unwrap();
        let e0 = ctrl.estimates();
        let e: [f64; 13] = core::array::from_fn(|k| if e0[k] == 0.0 { scale[k] } else { e0[k] * scale[k] });
        let _ = ctrl.set_estimates(&e);
        exercise(&mut ctrl, &quad, t, &x, omega_r);
        // And a second tick from the same controller.
        exercise(&mut ctrl, &quad, 1e-3, &x, omega_r);
    }

    #[test]
    fn pid_is_finite_or_refuses(x in near_state(), omega_r in edgy(), t in edgy()) {
        let (p, quad) = vehicle();
        let target = Hold::new(Vector3::new(2.0, 0.0, 3.0), 0.0).unwrap();
        let mut ctrl = Pid::new(p, PidGains::default(), target, 1e-3).unwrap();
        exercise(&mut ctrl, &quad, t, &x, omega_r);
        exercise(&mut ctrl, &quad, 1e-3, &x, omega_r);
    }

    #[test]
    fn adapt_refuses_a_non_finite_applied_input(u in input()) {
        let (p, quad) = vehicle();
        let mut ctrl = Tracking::new(p, TrackingGains::default(), Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap(), 1e-3).unwrap();
        let mut x = State::zeros();
        x.position.z = 1.0;
        let cmd = ctrl.command(0.0, &x, 0.0).unwrap();
        let before = ctrl.estimates();
        let r = Controller::adapt(&mut ctrl, &cmd, &u, &Saturation::NONE);
        // A non-finite input is refused; a finite one is taken, unless it
        // would overflow the estimates (U near f64::MAX), which is refused too.
        let refused_input = matches!(r, Err(safb_core::Error::NonFiniteMeasurement { .. }));
        let overflow = matches!(r, Err(safb_core::Error::NonFiniteEstimate { .. }));
        if finite_input(&u) {
            prop_assert!(r.is_ok() || overflow, "{:?}", r);
        } else {
            prop_assert!(refused_input, "{:?}", r);
        }
        if r.is_err() {
            prop_assert_eq!(ctrl.estimates(), before);
        } else {
            prop_assert!(ctrl.estimates().iter().all(|e| e.is_finite()));
        }
        let _ = quad;
    }

    /// Inside the region (every state component finite within ±10³, the
    /// input finite within ±20 N, Ωr finite within ±10⁴, dt in (0, 10 ms])
    /// the checked step returns a finite state (and the derivative is
    /// finite); outside it the first bad argument in the check order (the
    /// state's component by name, then "input", "omega_r", dt ≤ 0 or not
    /// finite as "dt") is the error; between the two (finite but huge) a
    /// finite state or `NonFiniteState`.
    #[test]
    fn model_derivative_and_checked_step(
        x in prop_oneof![3 => near_state(), 1 => state()],
        u in prop_oneof![3 => proptest::array::uniform4(-20.0f64..20.0).prop_map(Input::from_array), 1 => input()],
        omega_r in prop_oneof![3 => -1e4f64..1e4, 1 => edgy()],
        dt in prop_oneof![3 => 1e-6f64..1e-2, 1 => edgy()],
    ) {
        let (_, quad) = vehicle();
        let d = quad.derivative(&x, &u, omega_r); // never panics; may be non-finite for non-finite input
        let xs = x.to_paper_array();
        let expected = if let Some(k) = xs.iter().position(|v| !v.is_finite()) {
            Some(Error::NonFiniteMeasurement { name: STATE_NAMES[k] })
        } else if !finite_input(&u) {
            Some(Error::NonFiniteMeasurement { name: "input" })
        } else if !omega_r.is_finite() {
            Some(Error::NonFiniteMeasurement { name: "omega_r" })
        } else {
            None // a bad dt is checked below by its name
        };
        let inside = xs.iter().all(|v| v.is_finite() && v.abs() <= 1e3)
            && u.to_array().iter().all(|v| v.is_finite() && v.abs() <= 20.0)
            && omega_r.is_finite() && omega_r.abs() <= 1e4
            && dt > 0.0 && dt <= 1e-2;
        let result = quad.step_checked(&x, &u, omega_r, dt);
        if let Some(e) = expected {
            prop_assert_eq!(result, Err(e));
        } else if !(dt.is_finite() && dt > 0.0) {
            prop_assert!(matches!(result, Err(Error::InvalidParameter { name: "dt", .. })), "{:?}", result);
        } else if inside {
            let next = result.map_err(|e| TestCaseError::fail(format!("refused inside the region: {e:?}")))?;
            prop_assert!(next.is_finite());
            prop_assert!(d.is_finite(), "derivative {:?}", d);
        } else {
            match result {
                Ok(next) => prop_assert!(next.is_finite()),
                Err(Error::NonFiniteState) => {}
                Err(e) => panic!("unexpected {e:?}"),
            }
        }
    }

    #[test]
    fn rotor_map_clips_to_finite_speeds(u in input()) {
        let (p, quad) = vehicle();
        let a = quad.actuate(&u);
        let w_max = p.max_rotor_speed.unwrap();
        prop_assert!(a.speeds_squared.iter().all(|&w| w.is_finite() && (0.0..=w_max * w_max).contains(&w)));
        prop_assert!(finite_input(&a.input) && a.omega_r.is_finite());
    }

    #[test]
    fn closed_loop_ticks_are_finite_or_refused(x in near_state(), law in 0u8..3) {
        let (p, quad) = vehicle();
        let target = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap();
        let ok_state = |r: &Result<State<f64>, Error>| match r {
            Ok(s) => s.is_finite(),
            Err(_) => true,
        };
        let r = match law {
            0 => safb_core::ClosedLoop::new(quad, Tracking::new(p, TrackingGains::default(), target, 1e-3).unwrap(), x)
                .and_then(|mut s| { for _ in 0..20 { s.tick()?; } Ok(*s.state()) }),
            1 => safb_core::ClosedLoop::new(quad, Pid::new(p, PidGains::default(), target, 1e-3).unwrap(), x)
                .and_then(|mut s| { for _ in 0..20 { s.tick()?; } Ok(*s.state()) }),
            _ => {
                let ctrl = AdaptiveBackstepping::paper(Estimates::true_values(&quad), &Gains::default(), Setpoint::default(), 1e-3).unwrap();
                safb_core::ClosedLoop::new(quad, ctrl, x).and_then(|mut s| { for _ in 0..20 { s.tick()?; } Ok(*s.state()) })
            }
        };
        prop_assert!(ok_state(&r));
    }

    /// Structure-aware TOML: real section and key names with edgy values,
    /// sometimes misspelt, nested or of the wrong type.
    #[test]
    fn scenario_files_parse_or_refuse(doc in toml_document()) {
        match Scenario::<f64>::from_toml(&doc) {
            Ok(s) => {
                // A scenario that parsed builds and runs its first ticks.
                let mut sim = s.simulation().unwrap();
                for _ in 0..5 {
                    match sim.tick() {
                        Ok(row) => prop_assert!(row.state.is_finite()),
                        Err(_) => break,
                    }
                }
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn json_scenarios_parse_or_refuse(doc in json_document()) {
        if let Ok(s) = Scenario::<f64>::from_json(&doc) {
            prop_assert!(s.simulation().is_ok());
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = Scenario::<f64>::from_toml(&text);
        let _ = Scenario::<f64>::from_json(&text);
    }
}

/// A TOML value: a float, an int, a bool, a string, an array — edgy.
fn toml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        edgy().prop_map(|v| if v.is_nan() {
            "nan".into()
        } else if v.is_infinite() {
            if v > 0.0 {
                "inf".into()
            } else {
                "-inf".into()
            }
        } else {
            format!("{v:e}")
        }),
        (-5i64..5).prop_map(|v| v.to_string()),
        Just("true".to_string()),
        Just("\"tracking\"".to_string()),
        Just("\"pid\"".to_string()),
        Just("\"figure8\"".to_string()),
        Just("\"circle\"".to_string()),
        proptest::collection::vec(-3.0f64..3.0, 0..5)
            .prop_map(|v| format!("[{}]", v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(", "))),
    ]
}

const SECTIONS: [&str; 10] =
    ["", "params", "gains", "initial_state", "setpoint", "controller", "reference", "plant", "disturbance", "noise"];
const KEYS: [&str; 24] = [
    "duration",
    "dt",
    "mass",
    "inertia_x",
    "max_rotor_speed",
    "c",
    "gamma",
    "attitude",
    "position",
    "altitude",
    "law",
    "kind",
    "amplitude",
    "omega",
    "radius",
    "centre",
    "thrust_to_weight",
    "motor_time_constant",
    "force",
    "torque",
    "angle",
    "rate",
    "seed",
    "bogus",
];

fn toml_document() -> impl Strategy<Value = String> {
    proptest::collection::vec((0..SECTIONS.len(), 0..KEYS.len(), toml_value()), 0..8).prop_map(|entries| {
        let mut by_section: Vec<(usize, Vec<(usize, String)>)> = Vec::new();
        for (s, k, v) in entries {
            match by_section.iter_mut().find(|(sec, _)| *sec == s) {
                Some((_, kv)) if !kv.iter().any(|(key, _)| *key == k) => kv.push((k, v)),
                Some(_) => {}
                None => by_section.push((s, vec![(k, v)])),
            }
        }
        by_section.sort_by_key(|(s, _)| *s);
        let mut out = String::new();
        for (s, kv) in by_section {
            if s > 0 {
                let _ = writeln!(out, "[{}]", SECTIONS[s]);
            }
            for (k, v) in kv {
                let _ = writeln!(out, "{} = {v}", KEYS[k]);
            }
        }
        out
    })
}

fn json_document() -> impl Strategy<Value = String> {
    proptest::collection::vec((0..SECTIONS.len(), 0..KEYS.len(), -3.0f64..3.0), 0..6).prop_map(|entries| {
        let mut parts = Vec::new();
        for (s, k, v) in entries {
            if s == 0 {
                parts.push(format!("\"{}\": {v}", KEYS[k]));
            } else {
                parts.push(format!("\"{}\": {{\"{}\": {v}}}", SECTIONS[s], KEYS[k]));
            }
        }
        format!("{{{}}}", parts.join(", "))
    })
}

/// A state inside the laws' region (every component within ±1, so
/// cos φ cos θ ≥ cos²1 = 0.29, far above the floor) with component `i`
/// (0…11; 12: none) replaced by `v`, and Ωr.
fn state_with(base: [f64; 12], i: usize, v: f64) -> State<f64> {
    let mut x = base;
    if let Some(slot) = x.get_mut(i) {
        *slot = v;
    }
    State::from_paper_array(x)
}

/// What a law must do with `x`, Ωr: inside the region (every component
/// finite and within ±10³, Ωr within ±10⁴, cos φ cos θ at or above
/// `MIN_COS_TILT`) command, finite; a non-finite component is refused by its
/// name, x1…x12 in the paper's order, then `omega_r`; beyond the region but
/// finite, a finite command or a typed refusal (the tilt floor, an
/// overflowing command).
fn region<C: Controller<f64>>(ctrl: &mut C, x: &State<f64>, omega_r: f64) -> Result<(), TestCaseError> {
    let components = x.to_paper_array();
    let names = ["x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8", "x9", "x10", "x11", "x12"];
    let bad = components.iter().zip(names).find(|(v, _)| !v.is_finite()).map(|(_, n)| n);
    let cos_tilt = x.attitude.x.cos() * x.attitude.y.cos();
    let inside = bad.is_none()
        && components.iter().all(|v| v.abs() <= 1e3)
        && omega_r.abs() <= 1e4
        && cos_tilt >= safb_core::MIN_COS_TILT;
    let result = ctrl.command(0.0, x, omega_r).map(|c| C::input(&c));
    match (bad, omega_r.is_finite()) {
        (Some(name), _) => prop_assert_eq!(result, Err(Error::NonFiniteMeasurement { name })),
        (None, false) => prop_assert_eq!(result, Err(Error::NonFiniteMeasurement { name: "omega_r" })),
        (None, true) if inside => {
            let u = result.map_err(|e| TestCaseError::fail(format!("refused inside the region: {e:?} at {x:?}")))?;
            prop_assert!(finite_input(&u), "{:?}", u);
        }
        (None, true) => match result {
            Ok(u) => prop_assert!(finite_input(&u), "{:?}", u),
            Err(Error::ThrustAxisDegenerate { .. }) => {
                // Far out (|angle| ~ 1e300) the law's own range reduction, not libm's, decides.
                let (_, [c1, c2]) = <f64 as safb_core::Real>::sin_and_cos_lanes([x.attitude.x, x.attitude.y]);
                prop_assert!(c1 * c2 < safb_core::MIN_COS_TILT, "cos φ cos θ = {}", c1 * c2);
            }
            Err(Error::NonFiniteCommand { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected refusal {:?}", e),
        },
    }
    Ok(())
}

proptest! {
    #[test]
    fn paper_law_commands_inside_its_region_and_names_what_is_outside(
        base in proptest::array::uniform12(-1.0f64..1.0), i in 0usize..13, v in edgy(), omega_r in edgy(),
    ) {
        let (_, quad) = vehicle();
        let truth = Estimates::true_values(&quad);
        let mut ctrl = AdaptiveBackstepping::paper(truth, &Gains::paper_pitch_yaw(), Setpoint::default(), 1e-3).unwrap();
        region(&mut ctrl, &state_with(base, i, v), omega_r)?;
    }

    #[test]
    fn tracking_law_commands_inside_its_region_and_names_what_is_outside(
        base in proptest::array::uniform12(-1.0f64..1.0), i in 0usize..13, v in edgy(), omega_r in edgy(),
    ) {
        let (p, _) = vehicle();
        let target = Hold::new(Vector3::new(0.5, -0.5, 1.0), 0.1).unwrap();
        let mut ctrl = Tracking::new(p, TrackingGains::default(), target, 1e-3).unwrap();
        region(&mut ctrl, &state_with(base, i, v), omega_r)?;
    }

    #[test]
    fn pid_commands_inside_its_region_and_names_what_is_outside(
        base in proptest::array::uniform12(-1.0f64..1.0), i in 0usize..13, v in edgy(), omega_r in edgy(),
    ) {
        let (p, _) = vehicle();
        let target = Hold::new(Vector3::new(2.0, 0.0, 3.0), 0.0).unwrap();
        let mut ctrl = Pid::new(p, PidGains::default(), target, 1e-3).unwrap();
        region(&mut ctrl, &state_with(base, i, v), omega_r)?;
    }
}
