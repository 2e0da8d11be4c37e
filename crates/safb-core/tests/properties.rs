//! Property tests over generated inputs — NaN, ±Inf, subnormals, ±0, huge
//! and tiny values, adversarial estimates, mangled scenario files: never a
//! panic and never a non-finite value behind an `Ok`. Each property states
//! its region of valid input: inside it the call must succeed (a law
//! commands and adapts, a closed loop ticks, a file reads and runs),
//! outside it the refusal names the bad field; only between the two
//! (finite but extreme) is a finite result or a typed refusal enough.
//!
//! CI runs proptest's default budget (256 cases a property). The scale run,
//! fourteen properties × 10⁵ cases = 1.4·10⁶ cases:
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

/// Scales for a law's N estimates: each in [0.2, 3] (beyond the ±50 %
/// projection bounds both ways), with any one edgy (N: none).
fn near_scale<const N: usize>() -> impl Strategy<Value = [f64; N]> {
    (proptest::collection::vec(0.2f64..3.0, N), 0..=N, edgy()).prop_map(|(v, i, e)| {
        let mut s: [f64; N] = core::array::from_fn(|k| v[k]);
        if let Some(slot) = s.get_mut(i) {
            *slot = e;
        }
        s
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

/// Whether `x`, Ωr lie in the laws' region of valid measurement: every
/// component finite and within ±10³, Ωr finite within ±10⁴, and
/// cos φ cos θ at or above `MIN_COS_TILT` (the floor every law refuses
/// below).
fn measurement_inside(x: &State<f64>, omega_r: f64) -> bool {
    x.to_paper_array().iter().all(|v| v.is_finite() && v.abs() <= 1e3)
        && omega_r.is_finite()
        && omega_r.abs() <= 1e4
        && x.attitude.x.cos() * x.attitude.y.cos() >= safb_core::MIN_COS_TILT
}

/// A law's command, then the mixer and adapt. `inside`: the measurement
/// and the law's estimates lie in the region, so the command is `Ok` and
/// finite and the adaptation on the input the mixer delivered is taken,
/// leaving finite estimates. Outside it a non-finite measurement is refused
/// by its name (x1…x12 in the paper's order, then `omega_r`), and beyond
/// the region but finite the command is finite or a typed refusal (the
/// tilt floor, an overflow), never a panic; an adaptation that would
/// overflow is refused and changes nothing.
fn exercise<C: Controller<f64>>(
    ctrl: &mut C,
    quad: &Quadrotor<f64>,
    t: f64,
    x: &State<f64>,
    omega_r: f64,
    inside: bool,
) -> Result<(), TestCaseError> {
    let bad = x.to_paper_array().iter().zip(STATE_NAMES).find(|(v, _)| !v.is_finite()).map(|(_, n)| n);
    let result = ctrl.command(t, x, omega_r);
    let cmd = match (result, bad, omega_r.is_finite()) {
        (r, Some(name), _) => {
            prop_assert_eq!(r.err(), Some(Error::NonFiniteMeasurement { name }));
            return Ok(());
        }
        (r, None, false) => {
            prop_assert_eq!(r.err(), Some(Error::NonFiniteMeasurement { name: "omega_r" }));
            return Ok(());
        }
        (Ok(cmd), None, true) => cmd,
        (Err(e), None, true) => {
            prop_assert!(!inside, "refused inside the region: {:?} at {:?}, omega_r {}", e, x, omega_r);
            prop_assert!(
                matches!(e, Error::ThrustAxisDegenerate { .. } | Error::NonFiniteCommand { .. }),
                "unexpected refusal {:?}",
                e
            );
            return Ok(());
        }
    };
    let u = C::input(&cmd);
    prop_assert!(finite_input(&u), "Ok command with a non-finite input {:?} at {:?}", u, x);
    let applied = quad.actuate(&u);
    prop_assert!(finite_input(&applied.input) && applied.omega_r.is_finite());
    let before = ctrl.estimates();
    match ctrl.adapt(&cmd, &applied.input, &Saturation::NONE) {
        Ok(()) => {
            let e = ctrl.estimates();
            prop_assert!(e.as_ref().iter().all(|v| v.is_finite()), "non-finite estimates after adapt");
        }
        // An overflow is refused, changing nothing; never inside the region.
        Err(Error::NonFiniteEstimate { channel }) => {
            prop_assert!(!inside, "the {:?} adaptation overflowed inside the region at {:?}", channel, x);
            let bits = |e: &C::Estimates| e.as_ref().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&ctrl.estimates()), bits(&before), "a refused adapt changed the estimates");
        }
        Err(e) => prop_assert!(false, "adapt refused a finite applied input: {:?}", e),
    }
    Ok(())
}

/// The first estimate `validate` refuses (φ1…φ10 in order: the control
/// coefficients φ1, φ4, φ7, φ10 finite and > 0, the rest finite), by name.
fn first_bad_estimate(phi: &[f64; 10]) -> Option<&'static str> {
    const EFFECTIVENESS: [usize; 4] = [0, 3, 6, 9];
    phi.iter().zip(Estimates::<f64>::NAMES).enumerate().find_map(|(k, (&v, name))| {
        let ok = v.is_finite() && (!EFFECTIVENESS.contains(&k) || v > 0.0);
        (!ok).then_some(name)
    })
}

proptest! {
    /// The truth scaled (`near_scale`): estimates with a non-finite value or a
    /// control coefficient (φ1, φ4, φ7, φ10) ≤ 0 are refused by the first
    /// such name, and the law keeps the ones it had; the rest are taken.
    /// Inside the region (the measurement of `measurement_inside`, every
    /// estimate within 10³× its true value and each control coefficient at
    /// least 10⁻³× its own, so u = (v − θ̂ᵀY)/b̂ stays far from overflow)
    /// the law commands and adapts.
    #[test]
    fn paper_law_commands_and_adapts_inside_its_region(x in near_state(), omega_r in edgy(), scale in near_scale::<10>()) {
        let (_, quad) = vehicle();
        let truth = Estimates::true_values(&quad);
        let mut ctrl = AdaptiveBackstepping::paper(truth, &Gains::paper_pitch_yaw(), Setpoint::default(), 1e-3).unwrap();
        let phi: [f64; 10] = core::array::from_fn(|k| truth.values[k] * scale[k]);
        let set = ctrl.set_estimates(Estimates { values: phi });
        if let Some(name) = first_bad_estimate(&phi) {
            prop_assert!(matches!(set, Err(Error::InvalidParameter { name: n, .. }) if n == name), "{:?}: {:?}", name, set);
            prop_assert_eq!(ctrl.estimates(), truth);
        } else {
            prop_assert_eq!(set, Ok(()));
            prop_assert_eq!(ctrl.estimates().values, phi);
        }
        let moderate = |k: usize| {
            let floor = if [0, 3, 6, 9].contains(&k) { 1e-3 } else { 0.0 };
            scale[k].is_finite() && scale[k].abs() <= 1e3 && scale[k].abs() >= floor
        };
        let estimates_inside = set.is_err() || (0..10).all(moderate);
        exercise(&mut ctrl, &quad, 0.0, &x, omega_r, estimates_inside && measurement_inside(&x, omega_r))?;
    }

    /// As the paper law's, with the 13 estimates (φ1…φ10, d_φ, d_θ, d_ψ) and
    /// t: estimates taken are clamped into the projection bounds of
    /// MODEL.md §6.2, so every accepted set lies in the region; the region
    /// is then the measurement's, with t finite. A second tick from the
    /// same controller too.
    #[test]
    fn tracking_law_commands_and_adapts_inside_its_region(x in near_state(), omega_r in edgy(), t in edgy(), scale in near_scale::<13>()) {
        let (p, quad) = vehicle();
        let target = Hold::new(Vector3::new(0.5, -0.5, 1.0), 0.1).unwrap();
        let mut ctrl = Tracking::new(p, TrackingGains::default(), target, 1e-3).unwrap();
        let e0 = ctrl.estimates();
        let e: [f64; 13] = core::array::from_fn(|k| if e0[k] == 0.0 { scale[k] } else { e0[k] * scale[k] });
        let set = ctrl.set_estimates(&e);
        let phi: [f64; 10] = core::array::from_fn(|k| e[k]);
        let bad = first_bad_estimate(&phi)
            .or_else(|| ["d_phi", "d_theta", "d_psi"].into_iter().zip(&e[10..]).find(|(_, v)| !v.is_finite()).map(|(n, _)| n));
        let (lower, upper) = ctrl.bounds();
        if let Some(name) = bad {
            prop_assert!(matches!(set, Err(Error::InvalidParameter { name: n, .. }) if n == name), "{:?}: {:?}", name, set);
            prop_assert_eq!(ctrl.estimates(), e0);
        } else {
            prop_assert_eq!(set, Ok(()));
            let got = ctrl.estimates();
            for k in 0..13 {
                prop_assert_eq!(got[k], e[k].max(lower[k]).min(upper[k]), "estimate {} clamped into its bounds", k);
            }
        }
        let inside = measurement_inside(&x, omega_r) && t.is_finite();
        exercise(&mut ctrl, &quad, t, &x, omega_r, inside)?;
        exercise(&mut ctrl, &quad, 1e-3, &x, omega_r, measurement_inside(&x, omega_r))?;
    }

    /// The PID in the measurement's region, twice from the same controller.
    #[test]
    fn pid_commands_and_adapts_inside_its_region(x in near_state(), omega_r in edgy(), t in edgy()) {
        let (p, quad) = vehicle();
        let target = Hold::new(Vector3::new(2.0, 0.0, 3.0), 0.0).unwrap();
        let mut ctrl = Pid::new(p, PidGains::default(), target, 1e-3).unwrap();
        exercise(&mut ctrl, &quad, t, &x, omega_r, measurement_inside(&x, omega_r) && t.is_finite())?;
        exercise(&mut ctrl, &quad, 1e-3, &x, omega_r, measurement_inside(&x, omega_r))?;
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

    /// Twenty ticks (20 ms) of each law in the closed loop from a state of
    /// `near_state`. Inside the region (every component finite within ±2,
    /// the base draw, and cos φ cos θ at least `closed_loop_tilt_floor()`
    /// above `MIN_COS_TILT`, so no tick can tilt past the floor) every tick
    /// is taken and the state stays finite; a non-finite component is
    /// refused at the start by its name; beyond the region but finite a
    /// tick either is taken, finite, or refuses the tilt at a state really
    /// past the floor.
    #[test]
    fn closed_loop_ticks_inside_the_region_and_names_what_is_outside(x in near_state(), law in 0u8..3) {
        let (p, quad) = vehicle();
        let target = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap();
        let inside = x.to_paper_array().iter().all(|v| v.is_finite() && v.abs() <= 2.0)
            && x.attitude.x.cos() * x.attitude.y.cos() >= closed_loop_tilt_floor(&p);
        let bad = x.to_paper_array().iter().zip(STATE_NAMES).find(|(v, _)| !v.is_finite()).map(|(_, n)| n);
        match law {
            0 => ticks(safb_core::ClosedLoop::new(quad, Tracking::new(p, TrackingGains::default(), target, 1e-3).unwrap(), x), inside, bad)?,
            1 => ticks(safb_core::ClosedLoop::new(quad, Pid::new(p, PidGains::default(), target, 1e-3).unwrap(), x), inside, bad)?,
            _ => {
                let ctrl = AdaptiveBackstepping::paper(Estimates::true_values(&quad), &Gains::default(), Setpoint::default(), 1e-3).unwrap();
                ticks(safb_core::ClosedLoop::new(quad, ctrl, x), inside, bad)?;
            }
        }
    }

    /// Structure-aware TOML: real section and key names with edgy values,
    /// sometimes misspelt, nested or of the wrong type. Mostly outside any
    /// region: only panic-freedom, a refusal with a message, and a scenario
    /// that parsed building and running its first ticks (or refusing one).
    #[test]
    fn mangled_scenario_files_never_panic(doc in toml_document()) {
        match Scenario::<f64>::from_toml(&doc) {
            Ok(s) => {
                let mut sim = s.simulation().map_err(|e| TestCaseError::fail(format!("parsed but refused: {e}")))?;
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
    fn mangled_json_scenarios_never_panic(doc in json_document()) {
        if let Ok(s) = Scenario::<f64>::from_json(&doc) {
            prop_assert!(s.simulation().is_ok());
        }
    }

    /// Documents of real leaves (`LEAVES`), each set inside its region, to a
    /// value breaking its rule, to the wrong type, or beside an unknown key.
    /// With every entry inside, TOML and JSON both read, to the same
    /// scenario, holding each value written, and it runs its first ticks
    /// finite; otherwise both refuse with a message naming one of the bad
    /// entries (its key, dotted path or section).
    #[test]
    fn scenario_files_read_inside_the_region_and_name_what_is_outside(entries in proptest::collection::vec(entry(), 0..7)) {
        let mut seen = std::collections::BTreeSet::new();
        let entries: Vec<Entry> = entries.into_iter().filter(|e| seen.insert((e.section, e.key))).collect();
        let toml_text = entries_as_toml(&entries);
        let from_toml = Scenario::<f64>::from_toml(&toml_text);
        let json_text = entries.iter().all(|e| e.json_ok).then(|| entries_as_json(&entries));
        let from_json = json_text.as_deref().map(Scenario::<f64>::from_json);
        let bad: Vec<&Entry> = entries.iter().filter(|e| !e.names.is_empty()).collect();
        if bad.is_empty() {
            let s = from_toml.map_err(|e| TestCaseError::fail(format!("refused inside the region: {e}\n{toml_text}")))?;
            if let Some(j) = from_json {
                let j = j.map_err(|e| TestCaseError::fail(format!("JSON refused inside the region: {e}")))?;
                prop_assert_eq!(&j, &s, "TOML and JSON read differently");
            }
            let written: serde_json::Value = serde_json::from_str(&s.to_json().unwrap()).unwrap();
            for e in entries.iter().filter(|e| e.stored) {
                let mut node = &written;
                for part in e.section.split('.').chain(e.key.split('.')).filter(|p| !p.is_empty()) {
                    node = &node[part];
                }
                let value: serde_json::Value = serde_json::from_str(&e.value).unwrap();
                prop_assert_eq!(node, &value, "{}.{} not held", e.section, e.key);
            }
            let mut sim = s.simulation().map_err(|e| TestCaseError::fail(format!("read but refused: {e}")))?;
            for k in 0..5 {
                let row = sim.tick().map_err(|e| TestCaseError::fail(format!("tick {k} refused: {e}")))?;
                prop_assert!(row.state.is_finite());
            }
        } else {
            let names: Vec<&str> = bad.iter().flat_map(|e| e.names.iter().map(String::as_str)).collect();
            for (format, r) in [("TOML", Some(from_toml)), ("JSON", from_json)] {
                let Some(r) = r else { continue };
                let e = r.err().ok_or_else(|| TestCaseError::fail(format!("{format} took {names:?}\n{toml_text}")))?;
                prop_assert!(names.iter().any(|n| e.0.contains(n)), "{} refusal {:?} names none of {:?}", format, e.0, names);
            }
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = Scenario::<f64>::from_toml(&text);
        let _ = Scenario::<f64>::from_json(&text);
    }
}

/// The cos φ cos θ a closed-loop run of `TICKS` ticks from rates within ±2
/// rad/s must start at to stay at or above `MIN_COS_TILT` whatever the law
/// commands. MODEL.md §2: |φ̈| ≤ |a1| R² + a2 R |Ωr| + b1·bΩmax² (U2 = b(Ω4² −
/// Ω2²) is at most bΩmax² after the clip, |Ωr| ≤ 2Ωmax), θ̈ likewise with
/// a3, a4, b2, for rates within R; with R = 2 + α·T (T = 20 ms) each angle
/// moves at most Δ = 2T + ½αT², and cos φ cos θ (each partial at most 1 in
/// size) falls by at most 2Δ.
fn closed_loop_tilt_floor(p: &Params<f64>) -> f64 {
    let t = TICKS as f64 * 1e-3;
    let w_max = p.max_rotor_speed.unwrap();
    let torque = p.thrust_factor * w_max * w_max; // the largest |U2|, |U3|
    let (a1, a3) = ((p.inertia_y - p.inertia_z) / p.inertia_x, (p.inertia_z - p.inertia_x) / p.inertia_y);
    let (a2, a4) = (p.rotor_inertia / p.inertia_x, p.rotor_inertia / p.inertia_y);
    let (b1, b2) = (p.arm_length / p.inertia_x, p.arm_length / p.inertia_y);
    // A fixed point of R = 2 + α(R)·T, from R = 2 (α grows with R).
    let mut rate = 2.0f64;
    let mut alpha = 0.0f64;
    for _ in 0..50 {
        alpha = (a1.abs() * rate * rate + a2 * rate * 2.0 * w_max + b1 * torque)
            .max(a3.abs() * rate * rate + a4 * rate * 2.0 * w_max + b2 * torque);
        rate = 2.0 + alpha * t;
    }
    let delta = 2.0 * t + 0.5 * alpha * t * t;
    safb_core::MIN_COS_TILT + 2.0 * delta
}

/// The ticks of a closed-loop run.
const TICKS: usize = 20;

/// `TICKS` ticks of a closed loop as `closed_loop_ticks_inside_the_region_and_names_what_is_outside` states.
fn ticks<C: Controller<f64> + Clone>(
    built: Result<safb_core::ClosedLoop<f64, C>, Error>,
    inside: bool,
    bad: Option<&'static str>,
) -> Result<(), TestCaseError> {
    let mut sim = match (built, bad) {
        (Err(e), Some(name)) => {
            prop_assert_eq!(e, Error::NonFiniteMeasurement { name });
            return Ok(());
        }
        (Ok(_), Some(name)) => return Err(TestCaseError::fail(format!("a non-finite {name} was taken"))),
        (Err(e), None) => return Err(TestCaseError::fail(format!("a finite start refused: {e:?}"))),
        (Ok(sim), None) => sim,
    };
    for k in 0..TICKS {
        match sim.tick() {
            Ok(row) => prop_assert!(row.state.is_finite(), "tick {}: {:?}", k, row.state),
            Err(e) => {
                prop_assert!(!inside, "tick {} refused inside the region: {:?} at {:?}", k, e, sim.state());
                let a = sim.state().attitude;
                match e {
                    Error::ThrustAxisDegenerate { .. } => {
                        let (_, [c1, c2]) = <f64 as safb_core::Real>::sin_and_cos_lanes([a.x, a.y]);
                        prop_assert!(c1 * c2 < safb_core::MIN_COS_TILT, "tick {}: cos φ cos θ = {}", k, c1 * c2);
                    }
                    // Far out the paper law's unprojected adaptation can carry a
                    // control coefficient's estimate through zero (MODEL.md §4).
                    Error::NonFiniteCommand { .. } | Error::NonFiniteState | Error::InvalidEffectiveness { .. } => {}
                    e => prop_assert!(false, "tick {}: unexpected refusal {:?}", k, e),
                }
                return Ok(());
            }
        }
    }
    Ok(())
}

/// A leaf's region.
#[derive(Clone, Copy, Debug)]
enum Region {
    /// A float in [lo, hi].
    Float(f64, f64),
    /// An integer in [lo, hi).
    Int(i64, i64),
    /// One of these strings.
    Word(&'static [&'static str]),
    /// Three floats, each in [−r, r].
    Vec3(f64),
}

/// A scenario-file leaf: where it is, its region, values that break its
/// rule (as TOML and JSON both spell them), and what their refusal names.
struct Leaf {
    section: &'static str,
    key: &'static str,
    region: Region,
    invalid: &'static [&'static str],
    names: &'static [&'static str],
    /// Whether the scenario holds the value as written (`thrust_to_weight`
    /// becomes `max_rotor_speed`).
    stored: bool,
}

/// The leaves. Each region holds whatever the others are: the duration
/// (≥ 10 ms) holds at least ten ticks of any dt (≤ 1 ms); the plant's mass
/// (≤ 0.55 kg) stays below the hover limit of the lowest rotor limit in the
/// region, T/W 1.5 of a 0.4 kg nominal vehicle (4bΩmax² = 1.5 · 0.4 g:
/// 0.6 kg), and with no `thrust_to_weight` the rotors are unlimited; the
/// start, set-point, force and noise are small enough that five ticks stay
/// level.
const LEAVES: [Leaf; 17] = [
    Leaf {
        section: "",
        key: "duration",
        region: Region::Float(0.01, 0.05),
        invalid: &["0.0", "-1.0"],
        names: &["duration"],
        stored: true,
    },
    Leaf {
        section: "",
        key: "dt",
        region: Region::Float(1e-4, 1e-3),
        invalid: &["0.0", "-0.001"],
        names: &["dt"],
        stored: true,
    },
    Leaf {
        section: "params",
        key: "mass",
        region: Region::Float(0.4, 1.0),
        invalid: &["0.0", "-0.65"],
        names: &["mass"],
        stored: true,
    },
    Leaf {
        section: "params",
        key: "inertia_x",
        region: Region::Float(4e-3, 1.5e-2),
        invalid: &["0.0", "-0.0075"],
        names: &["inertia_x"],
        stored: true,
    },
    Leaf {
        section: "params",
        key: "thrust_to_weight",
        region: Region::Float(1.5, 3.0),
        invalid: &["1.0", "0.5"],
        names: &["thrust_to_weight"],
        stored: false,
    },
    Leaf {
        section: "disturbance",
        key: "gust.time_constant",
        region: Region::Float(0.1, 2.0),
        invalid: &["0.0", "-1.0"],
        names: &["gust.time_constant"],
        stored: true,
    },
    Leaf {
        section: "controller",
        key: "law",
        region: Region::Word(&["\"paper\"", "\"tracking\"", "\"pid\""]),
        invalid: &["\"bogus\""],
        names: &["controller"],
        stored: true,
    },
    Leaf {
        section: "reference",
        key: "kind",
        region: Region::Word(&["\"setpoint\"", "\"circle\"", "\"figure8\""]),
        invalid: &["\"bogus\""],
        names: &["reference.kind"],
        stored: true,
    },
    Leaf {
        section: "initial_state",
        key: "position",
        region: Region::Vec3(1.0),
        invalid: &["[0.0, 1.0]"],
        names: &["initial_state"],
        stored: true,
    },
    Leaf {
        section: "setpoint",
        key: "altitude",
        region: Region::Float(-1.0, 3.0),
        invalid: &["\"high\""],
        names: &["setpoint"],
        stored: true,
    },
    Leaf {
        section: "disturbance",
        key: "force",
        region: Region::Vec3(0.5),
        invalid: &["[1.0]"],
        names: &["disturbance"],
        stored: true,
    },
    Leaf {
        section: "disturbance",
        key: "start_time",
        region: Region::Float(0.0, 1.0),
        invalid: &["-1.0"],
        names: &["disturbance.start_time"],
        stored: true,
    },
    Leaf {
        section: "noise",
        key: "position",
        region: Region::Float(0.0, 0.05),
        invalid: &["-0.01"],
        names: &["noise.position"],
        stored: true,
    },
    Leaf {
        section: "noise",
        key: "seed",
        region: Region::Int(0, 1000),
        invalid: &["-1", "1.5"],
        names: &["noise"],
        stored: true,
    },
    Leaf {
        section: "plant",
        key: "mass",
        region: Region::Float(0.3, 0.55),
        invalid: &["0.0", "-1.0"],
        names: &["mass"],
        stored: true,
    },
    Leaf {
        section: "plant",
        key: "motor_time_constant",
        region: Region::Float(0.0, 0.05),
        invalid: &["-0.01"],
        names: &["motor_time_constant"],
        stored: true,
    },
    Leaf {
        section: "metrics",
        key: "settle_band",
        region: Region::Float(0.0, 0.1),
        invalid: &["-0.05"],
        names: &["settle_band"],
        stored: true,
    },
];

/// One generated entry: a leaf (or an unknown key) and its value's text;
/// `names` is empty inside the region, else what the refusal must name.
#[derive(Clone, Debug)]
struct Entry {
    section: &'static str,
    key: &'static str,
    value: String,
    names: Vec<String>,
    stored: bool,
    /// JSON can spell the value (not TOML's `nan`, `inf`).
    json_ok: bool,
}

fn entry() -> impl Strategy<Value = Entry> {
    (0..LEAVES.len(), 0u8..12, 0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0, 0usize..8).prop_map(
        |(i, how, u, v, w, pick)| {
            let leaf = &LEAVES[i];
            let path =
                if leaf.section.is_empty() { leaf.key.to_string() } else { format!("{}.{}", leaf.section, leaf.key) };
            let outside = |value: String| Entry {
                section: leaf.section,
                key: leaf.key,
                value,
                names: leaf.names.iter().map(|n| (*n).to_string()).collect(),
                stored: leaf.stored,
                json_ok: true,
            };
            match how {
                // Inside the region.
                0..=6 => {
                    let value = match leaf.region {
                        Region::Float(lo, hi) => format!("{:?}", lo + u * (hi - lo)),
                        #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
                        Region::Int(lo, hi) => (lo + (u * (hi - lo) as f64) as i64).min(hi - 1).to_string(),
                        Region::Word(words) => words[pick % words.len()].to_string(),
                        Region::Vec3(r) => {
                            format!("[{:?}, {:?}, {:?}]", r * (2.0 * u - 1.0), r * (2.0 * v - 1.0), r * (2.0 * w - 1.0))
                        }
                    };
                    Entry {
                        section: leaf.section,
                        key: leaf.key,
                        value,
                        names: Vec::new(),
                        stored: leaf.stored,
                        json_ok: true,
                    }
                }
                // A value that breaks the leaf's rule.
                7 | 8 => outside(leaf.invalid[pick % leaf.invalid.len()].to_string()),
                // The wrong type: refused naming the leaf or its section.
                9 => {
                    let mut e =
                        outside(if matches!(leaf.region, Region::Word(_)) { "1.5".into() } else { "\"x\"".into() });
                    e.names = vec![path, if leaf.section.is_empty() { leaf.key.into() } else { leaf.section.into() }];
                    e
                }
                // A non-finite float (TOML only): refused by its dotted path.
                10 if matches!(leaf.region, Region::Float(..)) => {
                    let mut e = outside(["nan", "inf", "-inf"][pick % 3].to_string());
                    e.names = vec![format!("`{path}`")];
                    e.json_ok = false;
                    e
                }
                // An unknown key beside the leaf: refused by its dotted path.
                _ => Entry {
                    section: leaf.section,
                    key: "bogus",
                    value: "1.0".into(),
                    names: vec![if leaf.section.is_empty() {
                        "`bogus`".into()
                    } else {
                        format!("`{}.bogus`", leaf.section)
                    }],
                    stored: false,
                    json_ok: true,
                },
            }
        },
    )
}

/// The entries as TOML: top-level keys first, then a table per section
/// (a nested key as a dotted key).
fn entries_as_toml(entries: &[Entry]) -> String {
    let mut out = String::new();
    for e in entries.iter().filter(|e| e.section.is_empty()) {
        let _ = writeln!(out, "{} = {}", e.key, e.value);
    }
    let mut sections: Vec<&str> = entries.iter().map(|e| e.section).filter(|s| !s.is_empty()).collect();
    sections.sort_unstable();
    sections.dedup();
    for section in sections {
        let _ = writeln!(out, "[{section}]");
        for e in entries.iter().filter(|e| e.section == section) {
            let _ = writeln!(out, "{} = {}", e.key, e.value);
        }
    }
    out
}

/// The entries as one JSON object, sections and dotted keys nested.
fn entries_as_json(entries: &[Entry]) -> String {
    let mut doc = serde_json::Map::new();
    for e in entries {
        let mut node = &mut doc;
        let parts: Vec<&str> = e.section.split('.').chain(e.key.split('.')).filter(|p| !p.is_empty()).collect();
        let (last, parents) = parts.split_last().unwrap();
        for part in parents {
            node = node
                .entry((*part).to_string())
                .or_insert_with(|| serde_json::Value::Object(serde_json::Map::new()))
                .as_object_mut()
                .unwrap();
        }
        node.insert((*last).to_string(), serde_json::from_str(&e.value).unwrap());
    }
    serde_json::Value::Object(doc).to_string()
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
