//! `Scenario::run_loop_until`: a caller that breaks stops the loop at that
//! row (how the Python face checks for Ctrl-C); one that never breaks gets
//! exactly `run_loop`'s rows and scores.

#![cfg(feature = "std")]
#![allow(clippy::unwrap_used)]

use core::ops::ControlFlow;

use safb_core::{Law, Scenario};

fn scenario(law: Law) -> Scenario<f64> {
    let mut s = Scenario::<f64> { duration: 0.5, ..Default::default() };
    s.controller.law = law;
    s
}

#[test]
fn breaking_stops_at_that_row() {
    for law in [Law::Paper, Law::Tracking] {
        let s = scenario(law);
        let mut ks = Vec::new();
        let out = s
            .run_loop_until(s.simulation().unwrap(), |row| {
                ks.push(row.k);
                if row.k == 123 {
                    ControlFlow::Break(row.k)
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
        assert_eq!(out, ControlFlow::Break(123));
        assert_eq!(ks, (0..=123).collect::<Vec<_>>());
    }
}

#[test]
fn never_breaking_is_run_loop() {
    let mut s = scenario(Law::Paper);
    s.initial_state.attitude.x = 0.3;
    let mut a = Vec::new();
    let whole = s.run_loop(s.closed_loop().unwrap(), |row| a.push(row.state)).unwrap();
    let mut b = Vec::new();
    let until = s
        .run_loop_until(s.closed_loop().unwrap(), |row| {
            b.push(row.state);
            ControlFlow::<()>::Continue(())
        })
        .unwrap();
    // Debug text: a plant without a rotor limit scores `peak_rotor_fraction` NaN.
    assert_eq!(format!("{until:?}"), format!("{:?}", ControlFlow::<(), _>::Continue(whole)));
    assert_eq!(a, b);
    assert_eq!(a.len(), s.steps().unwrap() + 1);
}

#[test]
fn breaking_on_the_last_row() {
    let s = scenario(Law::Paper);
    let n = s.steps().unwrap();
    let out = s
        .run_loop_until(s.closed_loop().unwrap(), |row| {
            if row.k == n {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(out, ControlFlow::Break(()));
}
