//! The studies of MODEL.md §8 (`std`): the scenarios S1–S8, for any law,
//! on the paper's plant or on a rigid-body airframe (§9), and how a Monte
//! Carlo run counts as a success.
//!
//! Each at dt = 1 ms, starting at rest in hover at (0, 0, 1), position
//! errors against the unshaped reference. On the paper's plant the rotors
//! are limited at T/W 2 of the nominal vehicle; on an airframe the thrust
//! limit, the motor lag and the default gains (§9.4) are the airframe's,
//! and S4's wind force and torque are scaled to the vehicle (see
//! [`scenario_on`]). The paper's law flies them with c = 2 in every
//! channel (it holds attitude and altitude only).

use std::vec::Vec;

use nalgebra::Vector3;
use crate::control::Gains;
use crate::disturbance::Disturbance;
use crate::gaussian::{Distribution, NormalStream};
use crate::metrics::MetricsSummary;
use crate::noise::NoiseLevels;
use crate::params::Params;
use crate::reference::Shaping;
use crate::rigid_loop::ParameterSchedule;
use crate::scenario::{AirframePreset, Law, PlantModel, ReferenceSpec, Scenario};

/// The single-run studies, in order.
pub const CASES: [&str; 8] = ["S1", "S2", "S3", "S3b", "S4", "S5", "S7", "S8"];

/// The design noise of S5: 0.5°, 0.05 rad/s, 0.01 m, 0.05 m/s.
#[must_use]
pub fn design_noise(seed: u64) -> NoiseLevels<f64> {
    NoiseLevels { angle: 0.5f64.to_radians(), rate: 0.05, position: 0.01, velocity: 0.05, seed }
}

fn setpoint(x: f64, y: f64, z: f64) -> ReferenceSpec<f64> {
    ReferenceSpec::Setpoint { position: Some([x, y, z]), yaw: 0.0, shaping: Shaping::default() }
}

/// The common ground: the paper's vehicle with rotors at T/W 2, hover at
/// (0, 0, 1), the law, and the paper's law at c = 2 in every channel
/// holding altitude `altitude`.
fn base(law: Law, duration: f64, reference: ReferenceSpec<f64>, altitude: f64) -> Scenario<f64> {
    let mut s = Scenario::<f64> {
        params: Params::paper().with_thrust_to_weight(2.0),
        gains: Gains::from_vectors([0.0, 2.0, 0.0, 2.0, 0.0, 2.0, 0.0, 2.0], [0.01; 10]),
        duration,
        reference,
        ..Scenario::default()
    };
    s.controller.law = law;
    s.initial_state.position.z = 1.0;
    s.setpoint.altitude = altitude;
    s
}

/// Study `case` (`"S1"` … `"S8"`, `"S3b"`) for `law` on the paper's
/// plant; S5 lasts `s5_duration` seconds (600 in the full study). `None`
/// for an unknown case.
#[must_use]
pub fn scenario(case: &str, law: Law, s5_duration: f64) -> Option<Scenario<f64>> {
    scenario_on(case, law, s5_duration, None)
}

/// The paper vehicle's weight and weight × arm, against which S4's wind
/// (0.3 N, 0.005 N·m) is scaled to another airframe.
const PAPER_WEIGHT: f64 = 0.65 * 9.81;
const PAPER_ARM: f64 = 0.23;

/// Study `case` on the rigid body of `airframe` (`None`: the paper's
/// plant). On an airframe the vehicle is the preset's: S1's and S7's
/// masses are of its mass, S4's force is 0.3 N × its weight over the
/// paper vehicle's and its torque 0.005 N·m × its weight·arm over the
/// paper vehicle's (0.3 N is more than a Crazyflie weighs).
#[must_use]
pub fn scenario_on(case: &str, law: Law, s5_duration: f64, airframe: Option<AirframePreset>) -> Option<Scenario<f64>> {
    let mut s = paper_plant_case(case, law, s5_duration)?;
    if let Some(preset) = airframe {
        s.plant.model = PlantModel::RigidBody;
        s.airframe.preset = preset;
        let nominal = s.nominal_airframe().ok()?;
        let weight = nominal.mass * nominal.gravity;
        match case {
            "S1" => s.plant.mass = Some(1.3 * nominal.mass),
            "S4" => {
                s.disturbance.force *= weight / PAPER_WEIGHT;
                s.disturbance.torque *= weight * nominal.roll_lever() / (PAPER_WEIGHT * PAPER_ARM);
            }
            _ => {}
        }
        // The paper plant's rotor limit (T/W 2 of `params`) is not the airframe's.
        s.plant.thrust_to_weight = None;
    }
    Some(s)
}

/// The §8 scenarios on the paper's plant.
fn paper_plant_case(case: &str, law: Law, s5_duration: f64) -> Option<Scenario<f64>> {
    Some(match case {
        "S1" => {
            let mut s = base(law, 20.0, setpoint(0.0, 0.0, 1.0), 1.0);
            s.plant.mass = Some(1.3 * s.params.mass);
            s
        }
        "S2" => {
            let figure8 =
                ReferenceSpec::Figure8 { amplitude: 1.0, omega: core::f64::consts::FRAC_1_SQRT_2, altitude: 1.0 };
            base(law, 30.0, figure8, 1.0)
        }
        "S3" => base(law, 15.0, setpoint(2.0, 0.0, 3.0), 3.0),
        "S3b" => base(law, 15.0, setpoint(10.0, 10.0, 1.0), 1.0),
        "S4" => {
            let mut s = base(law, 60.0, setpoint(0.0, 0.0, 1.0), 1.0);
            s.disturbance = Disturbance {
                force: Vector3::new(0.3, 0.0, 0.0),
                torque: Vector3::new(0.005, 0.0, 0.0),
                ..Disturbance::default()
            };
            s
        }
        "S5" => {
            let mut s = base(law, s5_duration, setpoint(0.0, 0.0, 1.0), 1.0);
            s.noise = design_noise(5);
            s
        }
        "S7" => {
            // Payload pick-up at 10 s: scored over 10–30 s, and the last time
            // the error was beyond 2 cm.
            let mut s = base(law, 30.0, setpoint(0.0, 0.0, 1.0), 1.0);
            s.plant.schedule = ParameterSchedule { start: 10.0, mass: 1.3, inertia: 1.15, ..ParameterSchedule::none() };
            s.metrics.late_from = 10.0;
            s.metrics.settle_band = 0.02;
            s
        }
        "S8" => {
            // Battery sag: b (and d) fall linearly to 0.8 over the 60 s
            // figure-8; the late scores are over the last 10 s.
            let figure8 =
                ReferenceSpec::Figure8 { amplitude: 1.0, omega: core::f64::consts::FRAC_1_SQRT_2, altitude: 1.0 };
            let mut s = base(law, 60.0, figure8, 1.0);
            s.plant.schedule = ParameterSchedule {
                start: 0.0,
                duration: 60.0,
                thrust_coefficient: 0.8,
                moment_coefficient: 0.8,
                ..ParameterSchedule::none()
            };
            s.metrics.late_from = 50.0;
            s
        }
        _ => return None,
    })
}

/// S6: `runs` hover scenarios of 10 s with m, Ix, Iy, Iz, Jr of the plant
/// each uniform in ±30 % of nominal and the initial roll, pitch, yaw each
/// uniform in ±0.3 rad, drawn in that order, run after run, from one
/// [`NormalStream`] of `seed`; scored from 8 s.
#[must_use]
pub fn monte_carlo(law: Law, runs: usize, seed: u64) -> Vec<Scenario<f64>> {
    monte_carlo_on(law, runs, seed, None)
}

/// S6 on the rigid body of `airframe` (`None`: the paper's plant), its
/// physical parameters drawn as [`monte_carlo`] draws the paper vehicle's.
#[must_use]
pub fn monte_carlo_on(law: Law, runs: usize, seed: u64, airframe: Option<AirframePreset>) -> Vec<Scenario<f64>> {
    let mut stream = NormalStream::new(seed);
    let mut uniform = |low: f64, high: f64| Distribution::Uniform { low, high }.sample(&mut stream);
    (0..runs)
        .map(|_| {
            let mut s = base(law, 10.0, setpoint(0.0, 0.0, 1.0), 1.0);
            let mut p = s.params;
            if let Some(preset) = airframe {
                s.plant.model = PlantModel::RigidBody;
                s.airframe.preset = preset;
                s.plant.thrust_to_weight = None;
                if let Ok(a) = s.nominal_airframe() {
                    p = a.params();
                }
            }
            s.plant.mass = Some(p.mass * uniform(0.7, 1.3));
            s.plant.inertia_x = Some(p.inertia_x * uniform(0.7, 1.3));
            s.plant.inertia_y = Some(p.inertia_y * uniform(0.7, 1.3));
            s.plant.inertia_z = Some(p.inertia_z * uniform(0.7, 1.3));
            s.plant.rotor_inertia = Some(p.rotor_inertia * uniform(0.7, 1.3));
            s.initial_state.attitude = Vector3::new(uniform(-0.3, 0.3), uniform(-0.3, 0.3), uniform(-0.3, 0.3));
            s.metrics.late_from = 8.0;
            s
        })
        .collect()
}

/// S6's success: finite to the end, position error < 5 cm and every angle
/// < 1° over 8–10 s.
#[must_use]
pub fn success(m: &MetricsSummary) -> bool {
    m.finite && m.position_max_late < 0.05 && m.angle_max_late < 1f64.to_radians()
}

/// The Wilson score interval's lower bound for `successes` of `n` at 95 %.
#[must_use]
pub fn wilson_lower(successes: usize, n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let (k, n) = (successes as f64, n as f64);
    let z = 1.959_963_984_540_054;
    let p = k / n;
    let z2 = z * z;
    let centre = p + z2 / (2.0 * n);
    let spread = z * libm::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
    (centre - spread) / (1.0 + z2 / n)
}
