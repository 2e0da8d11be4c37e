//! Every key of a scenario file survives TOML and JSON both ways, and every
//! file in docs/scenarios loads and flies.
//!
//! The scenario is built from the default's own `to_json()`: every number
//! moved off its default, every flag flipped, every empty option filled from
//! the table below, for each kind of reference. A key added to `Scenario`
//! later is moved as well, and an option with no entry in the table fails
//! the test by its dotted path.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

use std::collections::BTreeMap;

use safb_core::Scenario;
use serde_json::{json, Value};

/// Values for the options that are empty by default, by dotted path.
fn option_value(path: &str) -> Option<Value> {
    Some(match path {
        "initial_estimates" => json!([31.0, 0.01, -0.7, 30.5, -0.02, 0.8, 700.0, 4.9, 9.7, 1.6]),
        "params.max_rotor_speed" => json!(330.0),
        "disturbance.gust" => json!({"force": 0.15, "torque": 0.002, "time_constant": 0.7, "seed": 11}),
        "airframe.inertia" => json!([0.03, 0.032, 0.04]),
        "airframe.parasitic_drag" => json!([0.01, 0.012, 0.02]),
        "airframe.rotor" => json!([
            {"position": [0.2, 0.18, 0.01], "spin": 1.0},
            {"position": [0.2, -0.18, 0.01], "spin": -1.0},
            {"position": [-0.2, -0.18, 0.01], "spin": 1.0},
            {"position": [-0.2, 0.18, 0.01], "spin": -1.0}
        ]),
        p if p.starts_with("airframe.") => json!(match &p[9..] {
            "gravity" => 9.8,
            "mass" => 1.2,
            "rotor_inertia" => 1e-5,
            "thrust_coefficient" => 6e-6,
            "moment_coefficient" => 1.2e-7,
            "min_rotor_speed" => 20.0,
            "max_rotor_speed" => 1100.0,
            "motor_time_constant" => 0.03,
            "rotor_drag" => 1e-6,
            "induced_drag" => 8e-7,
            "translational_lift" => 1e-7,
            "flapping" => 1e-8,
            _ => return None,
        }),
        p if p.starts_with("plant.") => json!(match &p[6..] {
            "mass" => 0.8,
            "arm_length" => 0.25,
            "inertia_x" => 8e-3,
            "inertia_y" => 7e-3,
            "inertia_z" => 1.4e-3,
            "rotor_inertia" => 6e-5,
            "thrust_factor" => 3.0e-5,
            "drag_factor" => 7e-7,
            "thrust_to_weight" => 2.5,
            _ => return None,
        }),
        _ => return None,
    })
}

/// Each kind of reference, every field set.
fn references() -> Vec<Value> {
    let shaping = json!({"omega_n": 2.5, "zeta": 0.9, "max_speed_horizontal": 4.0, "max_speed_vertical": 2.0,
        "max_accel": 2.5, "yaw_omega_n": 1.5});
    let sample = |t: f64| {
        json!({"time": t, "position": [t, 0.5, 1.0], "velocity": [1.0, 0.1, 0.0], "acceleration": [0.0, 0.2, 0.0],
            "yaw": 0.1 * t})
    };
    vec![
        json!({"kind": "setpoint", "position": [1.0, -2.0, 3.0], "yaw": 0.4, "shaping": shaping}),
        json!({"kind": "waypoints", "shaping": shaping, "points": [
            {"time": 0.5, "position": [1.0, 0.0, 1.5], "yaw": 0.2},
            {"time": 2.0, "position": [0.0, 1.0, 1.0], "yaw": -0.2}]}),
        json!({"kind": "circle", "centre": [0.5, -0.5, 1.5], "radius": 1.5, "omega": 0.8, "yaw": 0.3}),
        json!({"kind": "figure8", "amplitude": 1.5, "omega": 0.6, "altitude": 1.2}),
        json!({"kind": "lissajous", "centre": [0.1, 0.2, 1.3], "amplitude": [1.0, 0.5], "omega": [0.7, 1.4],
            "phase": [0.1, 0.2], "yaw": 0.05}),
        json!({"kind": "samples", "samples": [sample(0.0), sample(1.0)]}),
    ]
}

/// `value` with every leaf moved off its default; `path` is its dotted path.
fn moved(value: &Value, path: &str) -> Value {
    if path == "reference" {
        return value.clone(); // set per kind by `references`
    }
    match value {
        Value::Object(map) => {
            let child = |k: &str| if path.is_empty() { k.to_owned() } else { format!("{path}.{k}") };
            Value::Object(map.iter().map(|(k, v)| (k.clone(), moved(v, &child(k)))).collect())
        }
        Value::Array(items) => Value::Array(items.iter().map(|v| moved(v, path)).collect()),
        Value::Number(n) if n.is_u64() => json!(n.as_u64().unwrap() + 3),
        Value::Number(n) => json!(n.as_f64().unwrap() * 1.25 + 0.125),
        Value::Bool(b) => json!(!b),
        Value::String(_) if path == "controller.law" => json!("pid"),
        Value::String(_) if path == "controller.gain_rule" => json!("given"),
        Value::String(_) if path == "plant.model" => json!("rigid_body"),
        Value::String(_) if path == "airframe.preset" => json!("quadx_1kg"),
        Value::Null => option_value(path).unwrap_or_else(|| panic!("{path}: an empty option with no test value")),
        other @ Value::String(_) => panic!("{path}: a leaf the test does not know how to move: {other}"),
    }
}

/// Every leaf of `value` by dotted path (array elements by index).
fn leaves(value: &Value, path: &str, out: &mut BTreeMap<String, Value>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                leaves(v, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }, out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                leaves(v, &format!("{path}[{i}]"), out);
            }
        }
        leaf => {
            out.insert(path.to_owned(), leaf.clone());
        }
    }
}

/// Every object key of `value`, at any depth.
fn keys(value: &Value, out: &mut std::collections::BTreeSet<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                out.insert(k.clone());
                keys(v, out);
            }
        }
        Value::Array(items) => items.iter().for_each(|v| keys(v, out)),
        _ => {}
    }
}

/// The field names in a `Debug` rendering (`name: value`), at any depth.
fn debug_fields(text: &str) -> std::collections::BTreeSet<String> {
    let mut out = std::collections::BTreeSet::new();
    for (i, _) in text.match_indices(": ") {
        let name: String = text[..i]
            .chars()
            .rev()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect::<String>()
            .chars()
            .rev()
            .collect();
        if !name.is_empty() && !name.starts_with(|c: char| c.is_ascii_digit()) {
            out.insert(name);
        }
    }
    out
}

fn leaf_map(value: &Value) -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    leaves(value, "", &mut out);
    out
}

/// Sections every scenario file has, by dotted path: `Scenario`'s fields
/// and the nested ones a file is most often written for. A section the
/// writer leaves out would otherwise be invisible to a test built from its
/// output.
const SECTIONS: [&str; 19] = [
    "params",
    "gains",
    "initial_state",
    "setpoint",
    "initial_estimates",
    "duration",
    "dt",
    "controller.law",
    "controller.tracking",
    "controller.pid",
    "reference",
    "plant.mass",
    "plant.motor_time_constant",
    "disturbance.force",
    "disturbance.start_time",
    "disturbance.gust.seed",
    "noise.seed",
    "noise.angle",
    "metrics",
];

#[test]
fn every_key_round_trips_through_toml_and_json() {
    let default: Value = serde_json::from_str(&Scenario::<f64>::default().to_json().unwrap()).unwrap();
    let defaults = leaf_map(&default);
    for reference in references() {
        let kind = reference["kind"].clone();
        let mut doc = moved(&default, "");
        doc["reference"] = reference;
        let s = Scenario::<f64>::from_json(&doc.to_string()).unwrap_or_else(|e| panic!("{kind}: {e}"));
        // Nothing set was dropped or changed on the way in, and every key
        // the scenario writes was set off its default.
        let written: Value = serde_json::from_str(&s.to_json().unwrap()).unwrap();
        // Every field the scenario has (its Debug rendering names them all)
        // is a key of what it writes: a field skipped both ways shows here.
        let mut written_keys = std::collections::BTreeSet::new();
        keys(&written, &mut written_keys);
        // Files spell the paper law's gains as its vectors `c` and `gamma`
        // (not `error`, `rate`, `adaptation`) and the estimates as a bare
        // array (not `values`).
        written_keys.extend(["error", "adaptation", "values"].map(String::from));
        let missing: Vec<_> = debug_fields(&format!("{s:?}")).difference(&written_keys).cloned().collect();
        assert!(missing.is_empty(), "{kind}: fields not written: {missing:?}");
        for section in SECTIONS {
            assert!(
                leaf_map(&written).keys().any(|p| p == section
                    || p.starts_with(&format!("{section}."))
                    || p.starts_with(&format!("{section}["))),
                "{kind}: `{section}` is not written"
            );
        }
        assert_eq!(leaf_map(&written), leaf_map(&doc), "{kind}: the scenario's JSON is not the document read");
        for (path, value) in leaf_map(&written) {
            if !path.starts_with("reference") {
                assert_ne!(defaults.get(&path), Some(&value), "{kind}: {path} was left at its default");
            }
        }
        // Both formats, both ways, and across.
        let toml = s.to_toml().unwrap();
        assert_eq!(Scenario::<f64>::from_toml(&toml).unwrap(), s, "{kind}: TOML\n{toml}");
        assert_eq!(Scenario::<f64>::from_json(&s.to_json().unwrap()).unwrap(), s, "{kind}: JSON");
        let via_toml = Scenario::<f64>::from_toml(&toml).unwrap().to_json().unwrap();
        assert_eq!(Scenario::<f64>::from_json(&via_toml).unwrap(), s, "{kind}: TOML then JSON");
        let via_json = Scenario::<f64>::from_json(&s.to_json().unwrap()).unwrap().to_toml().unwrap();
        assert_eq!(Scenario::<f64>::from_toml(&via_json).unwrap(), s, "{kind}: JSON then TOML");
    }
}

#[test]
fn every_documented_scenario_loads_and_flies() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenarios");
    let mut flown = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let s = match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => Scenario::<f64>::from_toml(&text),
            Some("json") => Scenario::<f64>::from_json(&text),
            _ => continue,
        }
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let out = s.run(|_| {}).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(out.stopped.is_none() && out.metrics.finite, "{}: {:?}", path.display(), out.stopped);
        flown += 1;
    }
    assert!(flown > 0, "no scenario files in {}", dir.display());
}

/// docs/scenarios/figure8.toml is MODEL.md §8 S2: A = 1 m, ω = 1/√2 rad/s,
/// z = 1 m, 30 s, the tracking law, rotors at thrust-to-weight 2.
#[test]
fn the_documented_figure8_is_s2() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenarios/figure8.toml");
    let s = Scenario::<f64>::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(s.controller.law, safb_core::Law::Tracking);
    assert_eq!(s.duration, 30.0);
    let safb_core::ReferenceSpec::Figure8 { amplitude, omega, altitude } = s.reference else {
        panic!("{:?}", s.reference)
    };
    assert_eq!((amplitude, altitude), (1.0, 1.0));
    assert!((omega - 0.5f64.sqrt()).abs() < 1e-15);
    let p = s.params;
    let thrust_to_weight = 4.0 * p.thrust_factor * p.max_rotor_speed.unwrap().powi(2) / (p.mass * p.gravity);
    assert!((thrust_to_weight - 2.0).abs() < 1e-12, "{thrust_to_weight}");
    assert_eq!(s.initial_state.position, nalgebra::Vector3::new(0.0, 0.0, 1.0));
}
