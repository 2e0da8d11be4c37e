//! Configuration and state types round-trip through serde; a scenario file
//! may omit any field (the defaults) but may not add one.

#![allow(clippy::unwrap_used, clippy::panic)]

use safb_core::{Estimates, Gains, PaperFigure, Params, Quadrotor, Scenario, State};

#[test]
fn scenario_round_trips() {
    for fig in PaperFigure::ALL {
        let s = fig.scenario::<f64>();
        let text = serde_json::to_string(&s).unwrap();
        let back: Scenario<f64> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
    }
    let mut s = Scenario::<f32>::paper(7).unwrap();
    s.params = Params::os4().with_thrust_to_weight(2.0);
    s.initial_estimates = Some(Estimates::true_values(&Quadrotor::paper()));
    let back: Scenario<f32> = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
}

#[test]
fn a_partial_file_takes_the_defaults() {
    let s: Scenario<f64> = serde_json::from_str(
        r#"{ "params": { "mass": 0.8 }, "initial_state": { "attitude": [0.1, 0.0, 0.0] }, "duration": 2.0 }"#,
    )
    .unwrap();
    assert_eq!(s.params, Params { mass: 0.8, ..Params::paper() });
    assert_eq!(s.initial_state.attitude.x, 0.1);
    assert_eq!(s.initial_state.rates, State::<f64>::zeros().rates);
    assert_eq!(s.gains, Gains::default());
    assert_eq!((s.duration, s.dt, s.steps()), (2.0, 1e-3, Ok(2000)));
}

#[test]
fn a_partial_gains_table_takes_the_default_gains() {
    let s: Scenario<f64> = serde_json::from_str(r#"{ "gains": { "c": [0, 3, 0, 3, 0, 3, 0, 1] } }"#).unwrap();
    assert_eq!(s.gains.c_vector(), [0.0, 3.0, 0.0, 3.0, 0.0, 3.0, 0.0, 1.0]);
    assert_eq!(s.gains.adaptation, Gains::<f64>::default().adaptation);
}

#[test]
fn unknown_keys_are_refused_by_name() {
    for (text, key) in [
        (r#"{ "durration": 2.0 }"#, "durration"),
        (r#"{ "params": { "mas": 1.0 } }"#, "mas"),
        (r#"{ "initial_state": { "attitud": [0, 0, 0] } }"#, "attitud"),
        (r#"{ "gains": { "c": [0,2,0,2,0,2,0,1], "gamma": [0,0,0,0,0,0,0,0,0,0], "k": 1 } }"#, "k"),
        (r#"{ "setpoint": { "rol": 0.1 } }"#, "rol"),
    ] {
        match serde_json::from_str::<Scenario<f64>>(text) {
            Err(e) => assert!(e.to_string().contains(key), "{e}"),
            Ok(s) => panic!("{text} accepted as {s:?}"),
        }
    }
}

#[test]
fn invalid_values_load_but_do_not_build() {
    let s: Scenario<f64> = serde_json::from_str(r#"{ "params": { "mass": -1.0 } }"#).unwrap();
    let e = s.closed_loop().unwrap_err();
    assert!(e.to_string().contains("mass"), "{e}");
}
