//! Scenario files read by the core: the issue's contract loads, unknown keys
//! are refused by dotted path, duplicate JSON keys and oversized files are
//! refused, and a file round-trips.

#![allow(clippy::unwrap_used)]

use safb_core::{Law, ReferenceSpec, Scenario, MAX_SCENARIO_BYTES};

const CONTRACT: &str = r#"
[controller]
law = "tracking"
[reference]
kind = "figure8"
amplitude = 1.0
omega = 0.7071
altitude = 1.0
[plant]
mass = 0.845
thrust_to_weight = 2.0
motor_time_constant = 0.0
[disturbance]
force = [0.3, 0.0, 0.0]
torque = [0.005, 0.0, 0.0]
[noise]
angle = 0.0087
rate = 0.05
position = 0.01
velocity = 0.05
seed = 5
"#;

#[test]
fn the_contract_loads_and_flies() {
    let s = Scenario::<f64>::from_toml(CONTRACT).unwrap();
    assert_eq!(s.controller.law, Law::Tracking);
    assert!(matches!(s.reference, ReferenceSpec::Figure8 { amplitude, .. } if amplitude == 1.0));
    assert_eq!(s.plant.mass, Some(0.845));
    assert_eq!(s.noise.seed, 5);
    let out = s.run(|_| {}).unwrap();
    assert!(out.stopped.is_none() && out.metrics.finite);
    // Round trip through TOML and JSON.
    assert_eq!(Scenario::<f64>::from_toml(&s.to_toml().unwrap()).unwrap(), s);
    assert_eq!(Scenario::<f64>::from_json(&s.to_json().unwrap()).unwrap(), s);
}

#[test]
fn unknown_keys_are_named_by_dotted_path() {
    let e = Scenario::<f64>::from_toml("[controller.tracking.roll]\nc9 = 1.0").unwrap_err().to_string();
    assert!(e.contains("controller.tracking.roll.c9"), "{e}");
    let e = Scenario::<f64>::from_toml("[reference]\nkind = \"circle\"\namplitude = 1.0").unwrap_err().to_string();
    assert!(e.contains("reference.amplitude"), "{e}");
    let e = Scenario::<f64>::from_toml("[reference]\nkind = \"spiral\"").unwrap_err().to_string();
    assert!(e.contains("figure8"), "{e}");
    let e = Scenario::<f64>::from_toml("[plant]\nthrust_to_weight = 1.0").unwrap_err().to_string();
    assert!(e.contains("plant.thrust_to_weight"), "{e}");
}

#[test]
fn duplicate_json_keys_are_refused() {
    let e = Scenario::<f64>::from_json(r#"{"duration": 5.0, "duration": 6.0}"#).unwrap_err().to_string();
    assert!(e.contains("duplicate key `duration`"), "{e}");
    let e = Scenario::<f64>::from_json(r#"{"params": {"mass": 0.7, "mass": 0.8}}"#).unwrap_err().to_string();
    assert!(e.contains("duplicate key `mass`"), "{e}");
    assert!(Scenario::<f64>::from_json(r#"{"duration": 5.0, "params": {"mass": 0.7}}"#).is_ok());
}

#[test]
fn oversized_files_are_refused_with_their_size() {
    let big = format!("duration = 5.0\n# {}\n", "x".repeat(MAX_SCENARIO_BYTES));
    let e = Scenario::<f64>::from_toml(&big).unwrap_err().to_string();
    assert!(e.contains(&big.len().to_string()) && e.contains("limit"), "{e}");
    let e = Scenario::<f64>::from_json(&format!("{{\"x\": \"{}\"}}", "y".repeat(MAX_SCENARIO_BYTES))).unwrap_err();
    assert!(e.to_string().contains("limit"));
}

#[test]
fn params_thrust_to_weight_is_the_nominal_rotor_limit() {
    let limit = |ratio: f64| safb_core::Params::<f64>::paper().with_thrust_to_weight(ratio).max_rotor_speed;
    let s = Scenario::<f64>::from_toml("[params]\nthrust_to_weight = 2.0\n").unwrap();
    assert_eq!(s.params.max_rotor_speed, limit(2.0));
    let f32s = Scenario::<f32>::from_json(r#"{"params": {"thrust_to_weight": 2.5}}"#).unwrap();
    assert!(f32s.params.max_rotor_speed.is_some_and(|w| (f64::from(w) - limit(2.5).unwrap()).abs() < 1e-3));
    let both = Scenario::<f64>::from_toml("[params]\nthrust_to_weight = 2.0\nmax_rotor_speed = 300.0\n").unwrap_err();
    assert!(both.to_string().contains("params.max_rotor_speed"), "{both}");
    for bad in ["0.9", "\"2\""] {
        let e = Scenario::<f64>::from_toml(&format!("[params]\nthrust_to_weight = {bad}\n")).unwrap_err();
        assert!(e.to_string().contains("params.thrust_to_weight"), "{e}");
    }
}

/// `Scenario::validate` checks what the law's closed loop does not read:
/// the reference under the paper law, the nominal parameters of a rigid
/// body flying a preset airframe; a file is refused the same.
#[test]
fn validate_checks_what_the_loop_does_not_read() {
    let refusal = |s: &Scenario<f64>| s.validate().unwrap_err().to_string();
    let mut circle = Scenario::<f64> {
        reference: ReferenceSpec::Circle { centre: [0.0, 0.0, 1.0], radius: 1.0, omega: 0.5, yaw: 0.0 },
        ..Scenario::default()
    };
    assert!(circle.validate().is_ok());
    circle.reference = ReferenceSpec::Circle { centre: [0.0, 0.0, 1.0], radius: -1.0, omega: 0.5, yaw: 0.0 };
    assert!(refusal(&circle).contains("reference.circle.radius"), "{}", refusal(&circle));
    // A rigid body on the crazyflie reads neither `params` nor, with its arm given, their arm.
    let text = "[controller]\nlaw = \"tracking\"\n[airframe]\npreset = \"crazyflie\"\n\
                [plant]\nmodel = \"rigid_body\"\narm_length = 0.05\n";
    let mut crazyflie = Scenario::<f64>::from_toml(text).unwrap();
    crazyflie.params.arm_length = 1e308;
    assert!(refusal(&crazyflie).starts_with("invalid b1 = "), "{}", refusal(&crazyflie));
    let e = Scenario::<f64>::from_toml(&format!("{text}[params]\narm_length = 1e308\n")).unwrap_err();
    assert!(e.0.contains("b1"), "{e}");
}
