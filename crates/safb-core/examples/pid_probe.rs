//! The PX4-style baseline (MODEL.md §7) on the scenarios S1–S5 of §8, set
//! up as in `probe.rs` (plant at thrust-to-weight 2 of the nominal vehicle,
//! starting at rest in hover at (0, 0, 1) m, dt = 1 ms), scored by
//! [`Metrics`]; the steps S3, S3b both shaped (as `probe.rs`) and raw.
//! `cargo run --release -p safb-core --example pid_probe [S1 S2 …]`.

use nalgebra::Vector3;
use safb_core::*;

struct Run {
    plant: Params<f64>,
    secs: f64,
    disturbance: Disturbance<f64>,
    noise: NoiseLevels<f64>,
}

fn run<R: Reference<f64> + Clone>(run: &Run, reference: R) -> Result<MetricsSummary, Error> {
    let nominal = Params::<f64>::paper();
    let plant = Quadrotor::new(run.plant)?;
    let ctrl = Pid::new(nominal, PidGains::default(), reference, 1e-3)?;
    let mut x0 = State::zeros();
    x0.position.z = 1.0;
    let mut sim = ClosedLoop::new(plant, ctrl, x0)?.with_disturbance(run.disturbance)?.with_noise(run.noise)?;
    let steps = (run.secs * 1000.0).round() as usize;
    let mut metrics = Metrics::new(MetricsConfig::new(run.secs, x0.position))?;
    for _ in 0..steps {
        let row = sim.tick()?;
        metrics.record(&row, &plant, sim.controller().diagnostics().on_bound());
    }
    Ok(metrics.summary())
}

fn print(name: &str, s: &MetricsSummary) {
    let cm = |m: f64| 100.0 * m;
    println!(
        "{name}: rms {:.2} cm | rms>10s {:.2} cm | max {:.2} cm | last-10s mean x {:.3} y {:.3} z {:.3} cm",
        cm(s.position_rms),
        cm(s.position_rms_late),
        cm(s.position_max),
        cm(s.last_window_mean[0]),
        cm(s.last_window_mean[1]),
        cm(s.last_window_mean[2]),
    );
    println!(
        "    overshoot x {:.2} y {:.2} z {:.2} % | settle 2% {:.2} s, 5 cm {:.2} s | min z {:.3} m | max tilt {:.1}° \
         | clipped {:.2} % | peak Ω/Ωmax {:.3} | att. effort {:.4} | effort {:.1} | finite {}",
        s.overshoot_percent[0],
        s.overshoot_percent[1],
        s.overshoot_percent[2],
        s.settling_time_fraction,
        s.settling_time_band,
        s.min_altitude,
        s.max_tilt.to_degrees(),
        100.0 * s.saturated_fraction,
        s.peak_rotor_fraction,
        s.attitude_effort,
        s.effort,
        s.finite,
    );
}

fn main() -> Result<(), Error> {
    let nominal = Params::<f64>::paper().with_thrust_to_weight(2.0);
    let heavy = Params { mass: 1.3 * nominal.mass, ..nominal };
    let sp = |p: [f64; 3]| ShapedSetpoint::new(Vector3::from(p), 0.0, Shaping::default());
    let none = Disturbance::default();
    let quiet = NoiseLevels::default();
    let wind =
        Disturbance { force: Vector3::new(0.3, 0.0, 0.0), torque: Vector3::new(0.005, 0.0, 0.0), ..Default::default() };
    let noise = NoiseLevels { angle: 0.5f64.to_radians(), rate: 0.05, position: 0.01, velocity: 0.05, seed: 5 };
    let which: Vec<String> = std::env::args().skip(1).collect();
    let want = |s: &str| which.is_empty() || which.iter().any(|w| w == s);
    let at = |plant, secs, disturbance, noise| Run { plant, secs, disturbance, noise };
    if want("S1") {
        print("S1 hover, plant 30 % heavy", &run(&at(heavy, 20.0, none, quiet), sp([0.0, 0.0, 1.0])?)?);
    }
    if want("S2") {
        let f8 = Lissajous::figure8(1.0, 1.0 / 2f64.sqrt(), 1.0)?;
        print("S2 figure-8", &run(&at(nominal, 30.0, none, quiet), f8)?);
    }
    // The steps also as raw set-points (Hold, unshaped): PX4 has no
    // pre-filter of its own here, and the quoted fair-PID step numbers
    // match this variant (overshoot 3.1 %, S3b −0.1 % and 10.7 s).
    if want("S3") {
        print(
            "S3 raw step (2, 0, 3)",
            &run(&at(nominal, 15.0, none, quiet), Hold::new(Vector3::new(2.0, 0.0, 3.0), 0.0)?)?,
        );
    }
    if want("S3b") {
        print(
            "S3b raw step (10, 10, 1)",
            &run(&at(nominal, 15.0, none, quiet), Hold::new(Vector3::new(10.0, 10.0, 1.0), 0.0)?)?,
        );
    }
    if want("S3") {
        print("S3 step (2, 0, 3)", &run(&at(nominal, 15.0, none, quiet), sp([2.0, 0.0, 3.0])?)?);
    }
    if want("S3b") {
        print("S3b step (10, 10, 1)", &run(&at(nominal, 15.0, none, quiet), sp([10.0, 10.0, 1.0])?)?);
    }
    if want("S4") {
        print("S4 wind 0.3 N + 0.005 N·m", &run(&at(nominal, 60.0, wind, quiet), sp([0.0, 0.0, 1.0])?)?);
    }
    if want("S5") {
        print("S5 noise, 600 s", &run(&at(nominal, 600.0, none, noise), sp([0.0, 0.0, 1.0])?)?);
    }
    Ok(())
}
