//! A `#![no_std]`, heap-free consumer of safb-core: the closed loop of the
//! paper's figure 2 in `f32`, exported with the C ABI so the linker keeps
//! the whole control path (controller, rotor map, model, RK4).
#![no_std]

use core::panic::PanicInfo;

use safb_core::{Channel, PaperFigure};

/// Runs figure 2 (φ(0) = 0.1 rad) for `steps` ticks at 1 kHz in `f32` and
/// returns the final roll angle [rad], or NaN if the run stops on an error.
#[no_mangle]
pub extern "C" fn safb_fig2_final_roll_f32(steps: u32) -> f32 {
    let figure = PaperFigure { figure: 2, channel: Channel::Roll, initial_angle: 0.1, claimed_residual_percent: 0.4 };
    let Ok(mut sim) = figure.scenario::<f32>().closed_loop() else {
        return f32::NAN;
    };
    for _ in 0..steps {
        if sim.tick().is_err() {
            return f32::NAN;
        }
    }
    sim.state().attitude.x
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
