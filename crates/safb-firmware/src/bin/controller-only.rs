//! The controller-only image, for the flash figure: the paper's law and the
//! mixer, sensors read from and motor commands written to memory (volatile,
//! as registers would be), no plant, no printing. Runs
//! [`CONTROLLER_TICKS`](safb_firmware::CONTROLLER_TICKS) ticks and exits.
#![no_std]
#![no_main]

use core::ptr::{addr_of, addr_of_mut};

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use nalgebra::Vector3;
use safb_core::State;
use safb_firmware::{figure2, CONTROLLER_TICKS};

/// φ θ ψ, p q r, x y z, vx vy vz: what a sensor driver would leave here.
static mut SENSORS: [f32; 12] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
/// Ω1²…Ω4² for the motor driver.
static mut MOTORS: [f32; 4] = [0.0; 4];

fn read_sensors() -> State<f32> {
    let s = unsafe { core::ptr::read_volatile(addr_of!(SENSORS)) };
    let v = |i: usize| Vector3::new(s[i], s[i + 1], s[i + 2]);
    State { attitude: v(0), rates: v(3), position: v(6), velocity: v(9) }
}

#[entry]
fn main() -> ! {
    let mut status = debug::EXIT_FAILURE;
    if let Ok(mut autopilot) = figure2() {
        status = debug::EXIT_SUCCESS;
        for _ in 0..CONTROLLER_TICKS {
            let sensed = read_sensors();
            match autopilot.control(&sensed) {
                Ok(m) => unsafe {
                    core::ptr::write_volatile(addr_of_mut!(MOTORS), m.speeds_squared.into());
                },
                Err(_) => {
                    status = debug::EXIT_FAILURE;
                    break;
                }
            }
        }
    }
    loop {
        debug::exit(status);
    }
}
