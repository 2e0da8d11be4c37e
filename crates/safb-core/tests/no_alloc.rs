//! A tick allocates nothing: a counting global allocator around the
//! system one, and zero allocations, reallocations and deallocations over
//! many closed-loop ticks (and a whole `run`), for f32 and f64.
//!
//! The counters are process-wide, so this binary runs without libtest's
//! harness (`harness = false`): one thread, its own, and no harness thread
//! to allocate inside the measured region (with the harness, one sometimes
//! did). It first checks that the counter sees a deliberate allocation, so
//! the zero cannot pass vacuously.

#![allow(clippy::expect_used)]

use std::alloc::System;
use std::hint::black_box;

use safb_core::{
    AdaptiveBackstepping, ClosedLoop, Controller, Disturbance, Estimates, Gains, Hold, Lissajous, Metrics,
    MetricsConfig, NoiseLevels, Params, Pid, PidGains, Quadrotor, Real, Scenario, Setpoint, ShapedSetpoint, Shaping,
    State, Tracking, TrackingGains,
};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Ticks per measured stretch: 10 s at 1 kHz.
const TICKS: usize = 10_000;

/// A moving closed loop (all three angles and the altitude off their
/// set-points, rotors limited so the clip path runs) and figure 2.
fn scenarios<T: Real>() -> [Scenario<T>; 2] {
    let lit = |x: f64| -> T { nalgebra::convert(x) };
    let mut moving = Scenario::<T> {
        params: Params::paper().with_thrust_to_weight(lit(2.0)),
        gains: Gains::paper_pitch_yaw(),
        ..Scenario::default()
    };
    moving.initial_state.attitude = nalgebra::Vector3::new(lit(0.3), lit(-0.2), lit(0.25));
    moving.initial_state.position.z = lit(-0.5);
    [moving, Scenario::paper(2).unwrap_or_default()]
}

/// Allocations, reallocations and deallocations while `f` runs.
fn heap_ops<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let region = Region::new(GLOBAL);
    let out = f();
    let s = region.change();
    (s.allocations + s.reallocations + s.deallocations, out)
}

fn ticks_allocate_nothing<T: Real>(name: &str) {
    for scenario in scenarios::<T>() {
        let mut sim = scenario.closed_loop().expect("scenario builds");
        let (ops, ran) = heap_ops(|| {
            (0..TICKS).try_for_each(|_| {
                sim.tick().map(|t| {
                    black_box(t);
                })
            })
        });
        ran.expect("the ticks run");
        assert_eq!(ops, 0, "{name}: {TICKS} ticks of ClosedLoop::tick touched the heap");

        let mut sim = scenario.closed_loop().expect("scenario builds");
        let (ops, ran) = heap_ops(|| {
            sim.run(TICKS, |t| {
                black_box(t);
            })
        });
        ran.expect("the run runs");
        assert_eq!(ops, 0, "{name}: ClosedLoop::run over {TICKS} ticks touched the heap");
    }

    // The pieces a firmware loop calls by hand, with a mixer in between.
    let quad = Quadrotor::<T>::new(Params::paper().with_thrust_to_weight(nalgebra::convert(2.0))).expect("params");
    let dt: T = nalgebra::convert(1e-3);
    let mut ctrl =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &Gains::paper_pitch_yaw(), Setpoint::default(), dt)
            .expect("controller");
    let mut x = State::<T>::zeros();
    x.attitude.x = nalgebra::convert(0.2);
    let mut omega_r = T::zero();
    let (ops, ran) = heap_ops(|| {
        (0..TICKS).try_for_each(|_| {
            let cmd = ctrl.command(&x, omega_r)?;
            let applied = quad.actuate(&cmd.input);
            ctrl.adapt(&cmd, &applied.input)?;
            x = quad.step(&x, &applied.input, applied.omega_r, dt);
            omega_r = applied.omega_r;
            ctrl.update(black_box(&x), omega_r).map(drop)
        })
    });
    ran.expect("the hand-written loop runs");
    assert_eq!(ops, 0, "{name}: command/actuate/adapt/step/update touched the heap");

    // The tracking law: a figure-8 with wind, gusts and sensor noise, and a
    // 10 m shaped step (tilt cone, thrust cap and rotor clip on the path).
    let lit = |x: f64| -> T { nalgebra::convert(x) };
    let nominal = Params::<T>::paper().with_thrust_to_weight(lit(2.0));
    let mut x0 = State::<T>::zeros();
    x0.position.z = lit(1.0);
    let figure8 = Lissajous::figure8(lit(1.0), lit(core::f64::consts::FRAC_1_SQRT_2), lit(1.0)).expect("figure-8");
    let wind = Disturbance {
        force: nalgebra::Vector3::new(lit(0.3), lit(0.0), lit(0.0)),
        gust: Some(safb_core::Gust { force: lit(0.1), torque: lit(0.001), time_constant: lit(0.5), seed: 3 }),
        ..Disturbance::default()
    };
    let noise = NoiseLevels { angle: lit(0.0087), rate: lit(0.05), position: lit(0.01), velocity: lit(0.05), seed: 5 };
    let ctrl = Tracking::new(nominal, TrackingGains::default(), figure8, dt).expect("tracking law");
    let mut sim = ClosedLoop::new(quad, ctrl, x0)
        .and_then(|s| s.with_disturbance(wind))
        .and_then(|s| s.with_noise(noise))
        .and_then(|s| s.with_motor_lag(lit(0.02)))
        .expect("closed loop");
    let (ops, ran) = heap_ops(|| {
        (0..TICKS).try_for_each(|_| {
            sim.tick().map(|t| {
                black_box(t);
            })
        })
    });
    ran.expect("the tracking ticks run");
    assert_eq!(ops, 0, "{name}: {TICKS} tracking-law ticks touched the heap");
    let step =
        ShapedSetpoint::new(nalgebra::Vector3::new(lit(10.0), lit(10.0), lit(1.0)), lit(0.0), Shaping::default())
            .expect("set-point");
    let ctrl = Tracking::new(nominal, TrackingGains::default(), step, dt).expect("tracking law");
    let mut sim = ClosedLoop::new(quad, ctrl, x0).expect("closed loop");
    let (ops, ran) = heap_ops(|| {
        sim.run(TICKS, |t| {
            black_box(t);
        })
    });
    ran.expect("the tracking run runs");
    assert_eq!(ops, 0, "{name}: a tracking-law run touched the heap");

    // The PID baseline on a raw 10 m step (rotors clip), scored by Metrics.
    let nominal = Params::<T>::paper();
    let target = Hold::new(nalgebra::Vector3::new(nalgebra::convert(10.0), T::zero(), T::one()), T::zero());
    let pid = Pid::new(nominal, PidGains::default(), target.expect("hold"), dt).expect("pid");
    let mut x0 = State::<T>::zeros();
    x0.position.z = T::one();
    let mut sim = ClosedLoop::new(quad, pid, x0).expect("loop");
    let mut metrics = Metrics::new(MetricsConfig::new(nalgebra::convert(10.0), x0.position)).expect("metrics");
    let (ops, ran) = heap_ops(|| {
        (0..TICKS).try_for_each(|_| {
            sim.tick().map(|row| metrics.record(&row, &quad, sim.controller().diagnostics().on_bound()))
        })
    });
    ran.expect("the PID runs");
    assert!(black_box(metrics.summary()).finite);
    assert_eq!(ops, 0, "{name}: PID ticks and Metrics::record touched the heap");
}

fn main() {
    // The counter is live: a deliberate allocation is seen.
    let (ops, boxed) = heap_ops(|| black_box(Box::new(1_u64)));
    drop(boxed);
    assert!(ops >= 1, "the counting allocator is not installed");

    ticks_allocate_nothing::<f32>("f32");
    ticks_allocate_nothing::<f64>("f64");
    println!("no_alloc: ticks, runs, the hand-written loop and the tracking law allocate nothing (f32, f64)");
}
