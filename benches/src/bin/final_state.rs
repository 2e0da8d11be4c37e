//! Prints safb's state, Ωr and estimates after figure 2 (10 000 ticks) and
//! after the benches' moving scenario (1 000 ticks), f64 and f32, in the
//! format of `benches/c/tick.c final`, for `benches/c/check.py` to compare:
//!
//! ```text
//! final/<fig2|moving>/<f64|f32> <ticks> x1…x12 (φ θ ψ φ̇ θ̇ ψ̇ x y z ẋ ẏ ż) Ωr φ̂1…φ̂10
//! ```
//!
//! (the state in safb's field order: attitude, rates, position, velocity).

use std::fmt::Write as _;

use safb_benches::{moving_closed_loop, TRAJECTORY_TICKS};
use safb_core::{ClosedLoop, Error, Real, Scenario};

fn line<T: Real>(what: &str, name: &str, sim: &ClosedLoop<T>) -> String {
    let x = sim.state();
    let mut values: Vec<T> = Vec::with_capacity(23);
    for v in [&x.attitude, &x.rates, &x.position, &x.velocity] {
        values.extend([v.x, v.y, v.z]);
    }
    values.push(sim.omega_r());
    values.extend(sim.controller().estimates().values);
    let mut out = format!("final/{what}/{name} {}", sim.tick_index());
    for v in values {
        // Shortest round-trip decimal of the value, widened to f64 exactly.
        let v: f64 = nalgebra::try_convert(v).unwrap_or(f64::NAN);
        let _ = write!(out, " {v:e}");
    }
    out
}

fn print_both<T: Real>(name: &str) -> Result<(), Error> {
    let Some(fig2) = Scenario::<T>::paper(2) else {
        return Err(Error::InvalidParameter { name: "figure", value: 2.0, requirement: "a paper figure" });
    };
    let mut sim = fig2.closed_loop()?;
    for _ in 0..fig2.steps()? {
        sim.tick()?;
    }
    println!("{}", line("fig2", name, &sim));
    let mut moving = moving_closed_loop::<T>()?;
    for _ in 0..TRAJECTORY_TICKS {
        moving.tick()?;
    }
    println!("{}", line("moving", name, &moving));
    Ok(())
}

fn main() -> Result<(), Error> {
    print_both::<f64>("f64")?;
    print_both::<f32>("f32")
}
