//! # safb-core
//!
//! Sliding-surface adaptive backstepping control of quadrotor UAVs: the
//! plant model, the paper's adaptive controller, the tracking law that
//! flies (MODEL.md §6), a PX4-style PID baseline (§7), a classical RK4
//! stepper and the discrete closed loop. `no_std`, no heap, generic over
//! `f32` and `f64`.
//!
//! The one reading of the equations is the project's `MODEL.md`; the
//! paper's symbols appear in the doc comments, words in the identifiers.
//!
//! | module | what |
//! |---|---|
//! | [`Params`], [`Coefficients`] | physical parameters (paper Table 1) and a1…a5, b1…b3 |
//! | [`State`], [`Input`] | the 12-state (paper order x1…x12 on request) and U1…U4 |
//! | [`Airframe`], [`Mixer`] | a real airframe (MODEL.md §9.2): rotor geometry, validation, allocation matrix and the desaturating mixer |
//! | [`Quadrotor`] | the paper's model (MODEL.md §2): ẋ = f(x, U, Ωr), RK4 step, rotor map |
//! | [`RigidBody`], [`RigidBodyState`] | the rigid-body plant (MODEL.md §9.1): quaternion, body rates, drag, motor lag |
//! | [`EulerKinematics`], [`AttitudeKinematics`] | η̇ = W(η)ω and its inverse; which of the two a law runs on |
//! | [`rk4_step`], [`rk4`] | the stepper |
//! | [`trig`] | safb's own sine and cosine kernels, f32 and f64 |
//! | [`Controller`] | the seam every law implements: command, adapt, estimates, diagnostics |
//! | [`Channel`] | roll, pitch, yaw, altitude: each channel's name, symbol and state index |
//! | [`AdaptiveBackstepping`] | the paper's law (MODEL.md §4): attitude and altitude to set-points |
//! | [`Tracking`], [`TrackingGains`] | the tracking law (MODEL.md §6): position and trajectory tracking |
//! | [`Pid`], [`PidGains`] | the PX4-style cascade (MODEL.md §7), the non-adaptive baseline |
//! | [`Reference`] | what a tracking law follows: [`ShapedSetpoint`], [`TrajectorySetpoint`] (set each tick), [`Waypoints`], [`Circle`], [`Lissajous`], [`Samples`], [`Hold`] |
//! | [`Disturbance`], [`NoiseLevels`], [`MotorLag`] | the plant's realism: wind and gusts, sensor noise, motor lag |
//! | [`ClosedLoop`] | the tick of MODEL.md §4.1, generic over the controller, and a no-allocation run driver |
//! | [`RigidBodyLoop`], [`ParameterSchedule`] | the same tick on a rigid body through the mixer; the true vehicle changing in flight |
//! | [`Metrics`] | a run's scores, accumulated tick by tick (no heap) |
//! | [`Scenario`], [`PaperFigure`] | a run described (TOML/JSON with `files`); the paper's figures 2–10 |
//! | `study` (`std`) | the studies of MODEL.md §8 |
//! | `env` (`std`) | reinforcement-learning environments: reward, termination, action modes, randomisation, auto-reset |
//! | [`CSV_HEADER`], [`write_csv_row`] | the recorded-run CSV format |
//!
//! # Layers
//! Modules import only downward, bottom first (`scripts/layers.py` checks
//! it in CI):
//! 1. math: the float trait, the trig and atan kernels, RK4, random draws
//!    (`real`, `trig`, `atan`, `rk4`, `gaussian`);
//! 2. vocabulary: `state`, `params`, `error`, `channel` (the channels and
//!    which of them saturated);
//! 3. plant: `model`, `airframe`, `rotor`, `motor`, `disturbance`, `noise`,
//!    `rigid_body`, `kinematics`, `mixer`;
//! 4. references: `reference`;
//! 5. control: `control`;
//! 6. closed loop and metrics: `sim`, `rigid_loop`, `metrics`, `csv`;
//! 7. scenarios, studies, environments: `scenario`, `study`, `env`.
//!
//! # Conventions
//! Inertial frame z up, gravity along −z; Euler angles Z-Y-X (ψ, θ, φ);
//! on the paper's plant body rates are taken equal to Euler-angle rates,
//! on the rigid body η̇ = W(η)ω; every 12-state is the paper's order with
//! Euler-angle rates; SI units throughout.
//!
//! # Features
//! - `std` (default): the platform's float math and [`ClosedLoop::simulate`].
//! - `libm`: pure-Rust float math, for targets without `std`.
//! - `serde`: `Serialize`/`Deserialize` on every configuration and state type.
//! - `files`: scenario files, TOML and JSON (`Scenario::from_toml`, …): `std` + `serde`.
//!
//! One of `std` or `libm` must be enabled.
//!
//! # Example
//! ```
//! use safb_core::{PaperFigure, Scenario};
//! let fig2 = PaperFigure::get(2).unwrap();            // φ(0) = 0.1 rad
//! let mut sim = fig2.scenario::<f64>().closed_loop()?;
//! let mut final_state = *sim.state();
//! sim.run(10_000, |tick| final_state = tick.state)?;  // 10 s at 1 kHz
//! assert!(fig2.residual_percent(&final_state) < 1.0); // the paper's claim
//! # Ok::<(), safb_core::Error>(())
//! ```
#![no_std]
#![deny(missing_docs)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("safb-core needs one of the features `std` or `libm` for its float math");

/// The crate's items, each only with float math (`std` or `libm`): without
/// either, the `compile_error!` above is the one error.
macro_rules! with_float_math {
    ($($item:item)*) => { $( #[cfg(any(feature = "std", feature = "libm"))] $item )* };
}

#[cfg(feature = "std")]
extern crate std;

/// nalgebra, the version safb's types are built from (`safb_core::nalgebra::Vector3`).
pub use nalgebra;

with_float_math! {
    mod airframe;
    pub mod atan;
    mod channel;
    mod control;
    mod csv;
    mod disturbance;
    #[cfg(feature = "std")]
    pub mod env;
    mod error;
    mod gaussian;
    mod kinematics;
    mod metrics;
    mod mixer;
    mod model;
    mod motor;
    mod noise;
    mod params;
    mod real;
    mod reference;
    mod rigid_body;
    mod rigid_loop;
    pub mod rk4;
    mod rotor;
    mod scenario;
    mod sim;
    mod state;
    #[cfg(feature = "std")]
    pub mod study;
    pub mod trig;

    /// The README's Rust examples, compiled and run as doc tests.
    #[cfg(doctest)]
    #[doc = include_str!("../README.md")]
    pub struct ReadmeDoctests;

    /// The Rust examples of docs/rust.md, compiled and run as doc tests.
    #[cfg(doctest)]
    #[doc = include_str!("../../../docs/rust.md")]
    pub struct RustGuideDoctests;

    /// The Rust examples of docs/airframes.md, compiled and run as doc tests.
    #[cfg(doctest)]
    #[doc = include_str!("../../../docs/airframes.md")]
    pub struct AirframesGuideDoctests;

    pub use airframe::{Airframe, Rotor, MAX_ALLOCATION_CONDITION};
    pub use channel::{Channel, Saturation};
    pub use control::{
        design_thrust_to_weight, AdaptiveBackstepping, ChannelStatus, ChannelTuning, Command, Controller, Diagnostics,
        Estimates, Gains, Pid, PidCommand, PidGains, Setpoint, Tracking, TrackingCommand, TrackingEstimates,
        TrackingGains,
    };
    #[cfg(feature = "std")]
    pub use control::{AnyCommand, AnyController, AnyEstimates};
    pub use csv::{write_csv_row, CSV_HEADER};
    pub use disturbance::{Disturbance, DisturbanceProcess, Gust, Wrench};
    pub use error::{Error, ErrorKind, MIN_COS_TILT};
    pub use gaussian::NormalStream;
    pub use kinematics::{
        euler_of_quaternion, quaternion_of_euler, state_of_body_measurement, AttitudeKinematics, EulerKinematics,
    };
    pub use metrics::{MetricField, MetricKind, Metrics, MetricsConfig, MetricsSummary};
    pub use mixer::{Mix, Mixer};
    pub use model::{AttitudeTrig, Quadrotor};
    pub use motor::MotorLag;
    pub use noise::{MeasurementNoise, NoiseLevels};
    pub use params::{Coefficients, Params, DEFAULT_THRUST_TO_WEIGHT};
    pub use real::Real;
    #[cfg(feature = "std")]
    pub use reference::AnyReference;
    pub use reference::{
        Circle, Hold, Lissajous, Reference, ReferencePoint, Sample, Samples, ShapedSetpoint, Shaper, Shaping,
        TrajectorySetpoint, Waypoint, Waypoints,
    };
    pub use rigid_body::{Environment, RigidBody, RigidBodyState};
    pub use rigid_loop::{ParameterSchedule, RigidBodyLoop};
    pub use rk4::rk4_step;
    pub use rotor::Actuation;
    #[cfg(feature = "std")]
    pub use scenario::RunOutcome;
    pub use scenario::{
        AirframePreset, AirframeSpec, ControllerSpec, GainRule, Law, MetricsSpec, PaperFigure, PlantModel, PlantSpec,
        ReferenceSpec, RotorSpec, Scenario,
    };
    #[cfg(feature = "files")]
    pub use scenario::{FileError, MAX_SCENARIO_BYTES};
    pub use sim::{BodyAttitude, ClosedLoop, Simulation, Tick};
    pub use state::{Finite, Input, State};
}
