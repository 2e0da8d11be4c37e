//! The nine paper scenarios in f32 and in f64 agree, at every tick:
//! - attitude and rates (x1…x6) within 1e-4·q0, q0 the initial angle;
//! - altitude, position and velocity (x7…x12) within 1e-4·(1 + M), M the
//!   component's largest magnitude over the run (in m or m/s).
//!
//! Why: f32 rounds at ε ≈ 1.2e-7. The attitude loops are contracting (both
//! poles at −1 s⁻¹ for c = 2), so their rounding does not build up: the
//! largest source is the rotor map, whose differential forces are
//! differences of squared speeds ~5·10⁴ (4ε·U1 ≈ 3e-6 N of noise), well
//! under 1e-4·q0 of angle. The translational states are not regulated
//! (x, y drift up to ~20 m after the initial tilt) or barely damped
//! (altitude, c8 = 0.01): z̈ = −g + cφcθ·U1/m cancels two terms of 9.81 to
//! ε·g ≈ 1.2e-6 m/s², which over T = 10 s moves z by up to ε·g·T²/2 ≈ 6e-5 m;
//! x and y add ~ε·M of rounding each tick, which random-walks to √N·ε·M ≈
//! 1e-5·M over N = 10⁴ ticks. Both stay under 1e-4·(1 + M).
//!
//! The estimates must move alike too: each adaptation step (γ·dt·driver
//! ~1e-8) is far below an f32 ulp of φ̂9 = 9.81, so without compensated
//! summation the f32 estimates would not move at all. Each estimate's
//! total change agrees within 1 % of the f64 change plus 4 ulps.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use safb_core::PaperFigure;

#[test]
fn nine_scenarios_agree_in_f32_and_f64() {
    for fig in PaperFigure::ALL {
        let s64 = fig.scenario::<f64>();
        let s32 = fig.scenario::<f32>();
        let (mut a, mut b) = (std::vec::Vec::new(), std::vec::Vec::new());
        let (mut e64, mut e32) = ([0.0f64; 10], [0.0f32; 10]);
        s64.closed_loop()
            .unwrap()
            .run(s64.steps().unwrap(), |t| {
                a.push(t.state.to_paper_array());
                e64 = t.estimates.values;
            })
            .unwrap();
        s32.closed_loop()
            .unwrap()
            .run(s32.steps().unwrap(), |t| {
                b.push(t.state.to_paper_array());
                e32 = t.estimates.values;
            })
            .unwrap();
        let truth64 = safb_core::Estimates::true_values(&safb_core::Quadrotor::<f64>::paper()).values;
        let truth32 = safb_core::Estimates::true_values(&safb_core::Quadrotor::<f32>::paper()).values;
        let mut moved = 0;
        for j in 0..10 {
            let (d64, d32) = (e64[j] - truth64[j], f64::from(e32[j] - truth32[j]));
            let ulp = f64::from(f32::EPSILON) * truth64[j].abs();
            moved += usize::from(d64.abs() > 4.0 * ulp);
            assert!(
                (d64 - d32).abs() <= 0.01 * d64.abs() + 4.0 * ulp,
                "figure {}: φ̂{} moved by {d64:e} in f64 but {d32:e} in f32",
                fig.figure,
                j + 1
            );
        }
        // (In the yaw figures nothing moves that far, even in f64.)
        if fig.channel != safb_core::Channel::Yaw {
            assert!(moved > 0, "figure {}: some estimate must move by more than 4 f32 ulps", fig.figure);
        }
        assert_eq!(a.len(), b.len());
        let mut magnitude = [0.0f64; 12];
        let mut worst = [0.0f64; 12];
        for (x64, x32) in a.iter().zip(&b) {
            for i in 0..12 {
                magnitude[i] = magnitude[i].max(x64[i].abs());
                worst[i] = worst[i].max((x64[i] - f64::from(x32[i])).abs());
            }
        }
        for i in 0..12 {
            let tolerance = if i < 6 { 1e-4 * fig.initial_angle } else { 1e-4 * (1.0 + magnitude[i]) };
            assert!(
                worst[i] <= tolerance,
                "figure {}: x{} differs by {:e} > {tolerance:e}",
                fig.figure,
                i + 1,
                worst[i]
            );
        }
        let attitude = worst[..6].iter().fold(0.0f64, |m, &d| m.max(d)) / fig.initial_angle;
        let translation = (6..12).map(|i| worst[i] / (1.0 + magnitude[i])).fold(0.0f64, f64::max);
        eprintln!("figure {:2}: attitude {attitude:.1e}·q0, translation {translation:.1e}·(1 + M)", fig.figure);
    }
}
