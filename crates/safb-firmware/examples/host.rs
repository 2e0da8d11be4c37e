//! The firmware's loop built for the host, with safb-core as the firmware
//! has it (`default-features = false, features = ["libm"]`): prints the same
//! `V` lines as the firmware, for scripts/firmware.sh to compare bit for bit.
//! Also checks that the firmware's hand-written tick gives the bits of
//! safb-core's own `ClosedLoop::tick`, and that the rigid-body loop's
//! controller-only part (`FlightController`) adapts as `RigidBodyLoop::tick` does.
use safb_core::ClosedLoop;
use safb_firmware::{
    crazyflie8, crazyflie8_controller, figure2, figure8, Autopilot, Sink, CRAZYFLIE8_TICKS, FIGURE2_TICKS,
    FIGURE8_TICKS,
};
use std::io::Write;
use std::process::ExitCode;

struct Stdout(std::io::StdoutLock<'static>);

impl Sink for Stdout {
    fn write(&mut self, bytes: &[u8]) {
        self.0.write_all(bytes).expect("stdout");
    }
}

/// The autopilot's state after `ticks` equals ClosedLoop's, bit for bit.
fn agrees<C: safb_core::Controller<f32> + Clone>(start: Autopilot<C>, ticks: u32) -> bool {
    let mut ours = start.clone();
    ours.run(ticks).expect("autopilot run");
    let mut sim = ClosedLoop::new(start.plant, start.controller, start.state).expect("closed loop");
    for _ in 0..ticks {
        sim.tick().expect("closed-loop tick");
    }
    let bits = |s: &safb_core::State<f32>| {
        [s.attitude, s.rates, s.position, s.velocity].map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
    };
    let est = |c: &C| c.estimates().as_ref().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    bits(&ours.state) == bits(sim.state())
        && ours.omega_r.to_bits() == sim.omega_r().to_bits()
        && est(&ours.controller) == est(sim.controller())
}

/// Fed the rigid-body loop's measurement each tick, the flight controller's
/// estimates follow the loop's, bit for bit.
fn flight_controller_agrees(ticks: u32) -> bool {
    let mut sim = crazyflie8().expect("crazyflie8");
    let (mut fc, _) = crazyflie8_controller().expect("flight controller");
    let est = |c: &safb_firmware::RigidLaw| c.estimates().as_ref().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for _ in 0..ticks {
        fc.control(sim.state()).expect("flight controller");
        sim.tick().expect("rigid-body tick");
        if est(&fc.controller) != est(sim.controller()) {
            return false;
        }
    }
    true
}

fn main() -> ExitCode {
    let mut out = Stdout(std::io::stdout().lock());
    if let Err(what) = safb_firmware::run_scenarios(&mut out) {
        eprintln!("{what} stopped on an error");
        return ExitCode::FAILURE;
    }
    let fig2 = figure2().expect("figure 2");
    let f8 = figure8().expect("figure-8");
    if !(agrees(fig2, FIGURE2_TICKS) && agrees(f8, FIGURE8_TICKS)) {
        eprintln!("the firmware's tick and ClosedLoop::tick disagree");
        return ExitCode::FAILURE;
    }
    if !flight_controller_agrees(CRAZYFLIE8_TICKS) {
        eprintln!("the flight controller and RigidBodyLoop::tick disagree");
        return ExitCode::FAILURE;
    }
    eprintln!("host: the firmware's tick gives ClosedLoop::tick's bits on both scenarios; the flight controller RigidBodyLoop's");
    ExitCode::SUCCESS
}
