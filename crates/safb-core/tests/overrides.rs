//! `Scenario::with_overrides`: values set by dotted path (the file's or the
//! Python keywords'), and every way a path or value is refused, by name.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use safb_core::{Law, Scenario};
use serde_json::{json, Value};

fn set(s: &Scenario<f64>, changes: &[(&str, Value)]) -> Result<Scenario<f64>, String> {
    s.with_overrides(changes).map_err(|e| e.0)
}

#[test]
fn each_kind_of_path_sets_its_value() {
    let base = Scenario::<f64>::default();
    let s = set(
        &base,
        &[
            ("plant.mass", json!(0.8)),
            ("controller", json!("tracking")),
            ("tracking_gains.roll.c1", json!(12.5)),
            ("controller.pid.tilt_max", json!(0.4)),
            ("initial_state.attitude[1]", json!(0.1)),
            ("disturbance.force", json!([0.1, 0.2, 0.3])),
            ("noise.seed", json!(u64::MAX)),
            ("gains.c[0]", json!(3.0)),
        ],
    )
    .unwrap();
    assert_eq!(s.plant.mass, Some(0.8));
    assert_eq!(s.controller.law, Law::Tracking);
    assert_eq!(s.controller.tracking.roll.c1, 12.5);
    assert_eq!(s.controller.pid.tilt_max, 0.4);
    assert_eq!(s.initial_state.attitude.y, 0.1);
    assert_eq!(s.disturbance.force.as_slice(), &[0.1, 0.2, 0.3]);
    assert_eq!(s.noise.seed, u64::MAX);
    assert_eq!(s.gains.c_vector()[0], 3.0);
    // Everything else is the base's.
    let mut want = base.clone();
    want.plant.mass = s.plant.mass;
    want.controller = s.controller;
    want.initial_state = s.initial_state;
    want.disturbance = s.disturbance;
    want.noise = s.noise;
    want.gains = s.gains;
    assert_eq!(s, want);
    // No change: the scenario itself.
    assert_eq!(set(&base, &[]).unwrap(), base);
}

#[test]
fn thrust_to_weight_sets_the_rotor_limit() {
    let base = Scenario::<f64>::default();
    let s = set(&base, &[("params.thrust_to_weight", json!(2.5)), ("params.mass", json!(0.7))]).unwrap();
    let mut p = base.params;
    p.mass = 0.7;
    assert_eq!(s.params, p.with_thrust_to_weight(2.5));
    let e = set(&base, &[("params.thrust_to_weight", json!(0.9))]).unwrap_err();
    assert!(e.starts_with("`params.thrust_to_weight` = 0.9: "), "{e}");
}

#[test]
fn a_path_that_leads_nowhere_is_named() {
    let base = Scenario::<f64>::default();
    let cases = [
        ("plant.mas", "`plant.mas`: unknown field `mas` in `plant` (expected one of: "),
        ("plnt.mass", "`plnt.mass`: unknown field `plnt` in the scenario (expected one of: "),
        (
            "initial_state.attitude[3]",
            "`initial_state.attitude[3]`: index [3] is out of range (`initial_state.attitude` has 3 elements)",
        ),
        ("tracking_gains.roll.c9", "`tracking_gains.roll.c9`: unknown field `c9` in `controller.tracking.roll`"),
        (
            "initial_estimates[0]",
            "`initial_estimates[0]`: `initial_estimates` is unset in this scenario (cannot index [0])",
        ),
        ("duration.x", "`duration.x`: `duration` has no fields"),
        ("plant.mass[0]", "`plant.mass[0]`:"),
        ("plant..mass", "`plant..mass`: `` is not a name"),
        ("plant.mass[x]", "`plant.mass[x]`: `mass[x]` is not a name"),
    ];
    for (path, want) in cases {
        let e = set(&base, &[(path, json!(1.0))]).unwrap_err();
        assert!(e.starts_with(want), "{path}: {e}");
    }
    // The first bad path fails the call, whatever the others.
    let e = set(&base, &[("plant.mass", json!(0.7)), ("plant.mas", json!(0.7))]).unwrap_err();
    assert!(e.starts_with("`plant.mas`"), "{e}");
}

#[test]
fn a_refused_value_names_its_path_and_value() {
    let base = Scenario::<f64>::default();
    let e = set(&base, &[("plant.mass", json!(-1.0))]).unwrap_err();
    assert!(e.starts_with("`plant.mass` = -1.0: "), "{e}");
    let e = set(&base, &[("controller", json!("lqr"))]).unwrap_err();
    assert!(e.starts_with("`controller` = \"lqr\": ") && e.contains("lqr"), "{e}");
    let e = set(&base, &[("noise.angle", json!("loud"))]).unwrap_err();
    assert!(e.starts_with("`noise.angle` = \"loud\": "), "{e}");
    // Of several changes, the one refused alone is named.
    let e =
        set(&base, &[("plant.mass", json!(0.7)), ("duration", json!(-2.0)), ("noise.angle", json!(0.01))]).unwrap_err();
    assert!(e.starts_with("`duration` = -2.0: "), "{e}");
}

#[test]
fn every_section_of_a_scenario_can_be_set_whole() {
    // A field added to `Scenario` later must be a section too. `controller`
    // alone is the law: its tables are set one by one.
    let base = Scenario::<f64>::default();
    let Value::Object(sections) = serde_json::to_value(&base).unwrap() else { unreachable!() };
    for (key, value) in sections {
        let changes: Vec<(String, Value)> = match value {
            Value::Object(tables) if key == "controller" => {
                tables.into_iter().map(|(k, v)| (format!("controller.{k}"), v)).collect()
            }
            v => vec![(key.clone(), v)],
        };
        assert_eq!(base.with_overrides(&changes).map_err(|e| e.0), Ok(base.clone()), "{key}");
    }
}
