//! A `#![no_std]`, heap-free consumer of safb-core: the closed loop of the
//! paper's figure 2 in `f32`, exported with the C ABI so the linker keeps
//! the whole control path (controller, rotor map, model, RK4).
#![no_std]

use core::panic::PanicInfo;

/// The flight code of safb-core's `examples/autopilot.rs`, the same file,
/// built here for targets without `std` (thumbv7em-none-eabihf in CI).
#[path = "../../safb-core/examples/autopilot/flight.rs"]
#[allow(dead_code)]
mod autopilot;

use safb_core::{
    AdaptiveBackstepping, ClosedLoop, Estimates, Gains, Lissajous, Params, Quadrotor, Setpoint, State, Tracking,
    TrackingGains,
};

/// Runs figure 2 (φ(0) = 0.1 rad) for `steps` ticks at 1 kHz in `f32` and
/// returns the final roll angle [rad], or NaN if the run stops on an error.
/// Built from the parts an autopilot would hold (model, controller, closed
/// loop), so its code is the control path and its set-up.
#[no_mangle]
pub extern "C" fn safb_fig2_final_roll_f32(steps: u32) -> f32 {
    let quad = Quadrotor::<f32>::paper();
    let Ok(ctrl) =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &Gains::paper_roll(), Setpoint::default(), 1e-3)
    else {
        return f32::NAN;
    };
    let mut x0 = State::zeros();
    x0.attitude.x = 0.1;
    let Ok(mut sim) = ClosedLoop::new(quad, ctrl, x0) else {
        return f32::NAN;
    };
    for _ in 0..steps {
        if sim.tick().is_err() {
            return f32::NAN;
        }
    }
    sim.state().attitude.x
}

/// Flies the tracking law (MODEL.md §6, §6.4's gains) along the figure-8 of
/// MODEL.md §8 S2 for `steps` ticks at 1 kHz in `f32`, from hover at
/// (0, 0, 1) with rotors at T/W 2, and returns the final distance to the
/// reference [m], or NaN if the run stops on an error.
#[no_mangle]
pub extern "C" fn safb_figure8_error_f32(steps: u32) -> f32 {
    let nominal = Params::<f32>::paper().with_thrust_to_weight(2.0);
    let Ok(quad) = Quadrotor::new(nominal) else {
        return f32::NAN;
    };
    let Ok(figure8) = Lissajous::figure8(1.0, core::f32::consts::FRAC_1_SQRT_2, 1.0) else {
        return f32::NAN;
    };
    let Ok(ctrl) = Tracking::new(nominal, TrackingGains::default(), figure8, 1e-3) else {
        return f32::NAN;
    };
    let mut x0 = State::zeros();
    x0.position.z = 1.0;
    let Ok(mut sim) = ClosedLoop::new(quad, ctrl, x0) else {
        return f32::NAN;
    };
    let mut error = f32::NAN;
    for _ in 0..steps {
        match sim.tick() {
            Ok(row) => error = row.reference.map_or(f32::NAN, |r| (row.state.position - r).norm()),
            Err(_) => return f32::NAN,
        }
    }
    error
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// Flies `examples/autopilot.rs`'s autopilot (the tracking law, the
/// Crazyflie's mixer, the planner) for `ticks` ticks at 500 Hz on a
/// Crazyflie 30 % heavier than it believes; the final distance to the
/// set-point [m], or NaN on an error.
#[no_mangle]
pub extern "C" fn safb_autopilot_final_distance_f32(ticks: u32) -> f32 {
    let nominal = safb_core::Airframe::<f32>::crazyflie();
    let plant = safb_core::Airframe { mass: 1.3 * nominal.mass, ..nominal };
    autopilot::fly(&nominal, plant, ticks, |_| ()).unwrap_or(f32::NAN)
}
