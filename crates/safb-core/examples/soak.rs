//! One hour of simulated noisy hover with the tracking law (MODEL.md §8 S5's
//! noise, seeded): prints the position error per 10-minute window and
//! whether every estimate stayed inside its projection bounds.
//!
//! ```text
//! cargo run --release -p safb-core --example soak [-- HOURS]
//! ```
#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // step counts from durations, f32 from f64

use nalgebra::Vector3;
use safb_core::{study, ClosedLoop, Error, Params, Quadrotor, ShapedSetpoint, Shaping, State, Tracking, TrackingGains};

fn main() -> Result<(), Error> {
    let hours: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(1.0);
    let nominal = Params::<f64>::paper().with_thrust_to_weight(2.0);
    let target = ShapedSetpoint::new(Vector3::new(0.0, 0.0, 1.0), 0.0, Shaping::default())?;
    let ctrl = Tracking::new(nominal, TrackingGains::default(), target, 1e-3)?;
    let (lower, upper) = ctrl.bounds();
    let mut x0 = State::zeros();
    x0.position.z = 1.0;
    let mut sim = ClosedLoop::new(Quadrotor::new(nominal)?, ctrl, x0)?.with_noise(study::design_noise(5))?;
    let window = 600_000usize; // 10 min at 1 kHz
    let ticks = (hours * 3.6e6) as usize;
    let started = std::time::Instant::now();
    let (mut sum_sq, mut max, mut outside) = (0.0f64, 0.0f64, 0usize);
    let mut excursion = 0.0f64;
    let truth = sim.controller().estimates();
    println!("| window [min] | position RMS [cm] | max [cm] | max estimate excursion |");
    println!("|---|---|---|---|");
    for k in 0..ticks {
        let row = sim.tick()?;
        let e = (row.state.position - Vector3::new(0.0, 0.0, 1.0)).norm();
        sum_sq += e * e;
        max = max.max(e);
        for ((&v, &t), (&lo, &hi)) in row.estimates.iter().zip(truth.iter()).zip(lower.iter().zip(upper.iter())) {
            outside += usize::from(v < lo || v > hi);
            if t != 0.0 {
                excursion = excursion.max((v / t - 1.0).abs());
            }
        }
        if (k + 1) % window == 0 {
            let m = (k + 1) / 60_000;
            println!(
                "| {}–{m} | {:.3} | {:.3} | {:.2e} |",
                m - 10,
                100.0 * (sum_sq / window as f64).sqrt(),
                100.0 * max,
                excursion
            );
            (sum_sq, max, excursion) = (0.0, 0.0, 0.0);
        }
    }
    println!(
        "\n{} ticks ({hours} h simulated) in {:.1} s; estimate-ticks outside their bounds: {outside}",
        ticks,
        started.elapsed().as_secs_f64()
    );
    if outside > 0 {
        eprintln!("soak failed: estimates left their projection bounds");
        std::process::exit(1);
    }
    Ok(())
}
