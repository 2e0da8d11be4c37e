//! The tracking law in an autopilot's loop with its own mixer: each tick it
//! reads a measurement (quaternion, body rates, position, velocity), takes
//! a set-point from a planner (a hover, a waypoint, then a velocity-fed
//! circle), writes motor commands and logs the estimates. The flight code
//! is `examples/autopilot/flight.rs` (no `std`; CI builds the same file for
//! `thumbv7em-none-eabihf`); this file is its host `main`, flying a
//! Crazyflie 30 % heavier than the autopilot believes.
//!
//!     cargo run --release -p safb-core --example autopilot

#[path = "autopilot/flight.rs"]
mod flight;

use safb_core::{Airframe, Error};

fn main() -> Result<(), Error> {
    let nominal = Airframe::<f32>::crazyflie();
    let plant = Airframe { mass: 1.3 * nominal.mass, ..nominal };
    println!("     t [s]   set-point [m]          position [m]           m̂ [kg]   d̂φ, d̂θ, d̂ψ               saturated");
    let ticks = 7_000; // 14 s at 500 Hz
    let mut k = 0u32;
    let distance = flight::fly(&nominal, plant, ticks, |l| {
        if k.is_multiple_of(500) {
            let (s, p, [dr, dp, dy]) = (l.setpoint, l.position, l.disturbance_estimates);
            println!(
                "  {:7.2}   ({:5.2}, {:5.2}, {:5.2})   ({:5.2}, {:5.2}, {:5.2})   {:.4}   ({dr:6.2}, {dp:6.2}, {dy:6.2})   {}",
                l.time, s.x, s.y, s.z, p.x, p.y, p.z, l.mass_estimate, l.saturated
            );
        }
        k += 1;
    })?;
    println!(
        "final distance to the set-point: {:.1} mm (true mass {:.4} kg, believed {:.4} kg)",
        distance * 1e3,
        plant.mass,
        nominal.mass
    );
    Ok(())
}
