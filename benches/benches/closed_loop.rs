//! `closed_loop/tick/{f32,f64}`: one whole tick of MODEL.md §4.1 (command,
//! rotor map with clipping, adaptation, RK4), replaying the first second of
//! a moving closed loop; `closed_loop/tracking_tick/{f32,f64}`: the same
//! for the tracking law (MODEL.md §6: outer loop, filters, law, robust
//! adaptation, rotor map and clip, RK4 with a wind force and torque) on the
//! first second of §8's figure-8; `closed_loop/rigid_tracking_tick/{f32,f64}`:
//! the tracking law on body rates flying the Crazyflie's rigid body (MODEL.md
//! §9: X frame, motor lag, rotor drag in a 1 m/s wind) on the same
//! figure-8; and `closed_loop/sim_10s/{f32,f64}`: the paper's figure 2,
//! 10 s at 1 kHz, nothing recorded.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use safb_benches::{
    moving_closed_loop, rigid_tracking_closed_loop, time_cycling, tracking_closed_loop, TRAJECTORY_TICKS,
};
use safb_core::{Real, Scenario};

mod common;

fn closed_loop<T: Real>(c: &mut Criterion, name: &str) {
    let (Ok(fresh), Some(fig2)) = (moving_closed_loop::<T>(), Scenario::<T>::paper(2)) else {
        eprintln!("closed_loop/*/{name}: the bench scenario failed to build");
        return;
    };
    let Ok(tracking) = tracking_closed_loop::<T>() else {
        eprintln!("closed_loop/tracking_tick/{name}: the tracking scenario failed to build");
        return;
    };
    // One pass of each replay must run clean, or the bench would time errors.
    let mut check = fresh.clone();
    let mut check_tracking = tracking.clone();
    if (0..TRAJECTORY_TICKS).any(|_| check.tick().is_err() || check_tracking.tick().is_err()) {
        eprintln!("closed_loop/*tick/{name}: a bench trajectory fails");
        return;
    }
    let passes = [(); TRAJECTORY_TICKS];
    let mut group = c.benchmark_group("closed_loop");
    group.bench_function(BenchmarkId::new("tick", name), |b| {
        b.iter_custom(|iters| {
            time_cycling(iters, &passes, &fresh, |sim, ()| {
                let _ = black_box(sim.tick());
            })
        });
    });
    group.bench_function(BenchmarkId::new("tracking_tick", name), |b| {
        b.iter_custom(|iters| {
            time_cycling(iters, &passes, &tracking, |sim, ()| {
                let _ = black_box(sim.tick());
            })
        });
    });
    let rigid = rigid_tracking_closed_loop::<T>().ok().filter(|fresh| {
        let mut check = fresh.clone();
        (0..TRAJECTORY_TICKS).all(|_| check.tick().is_ok())
    });
    match rigid {
        Some(rigid) => {
            group.bench_function(BenchmarkId::new("rigid_tracking_tick", name), |b| {
                b.iter_custom(|iters| {
                    time_cycling(iters, &passes, &rigid, |sim, ()| {
                        let _ = black_box(sim.tick());
                    })
                });
            });
        }
        _ => eprintln!("closed_loop/rigid_tracking_tick/{name}: the rigid-body scenario failed"),
    }
    let Ok(steps) = fig2.steps() else { return };
    group.bench_function(BenchmarkId::new("sim_10s", name), |b| {
        b.iter(|| {
            let Ok(mut sim) = black_box(&fig2).closed_loop() else { return None };
            let ran = sim.run(steps, |_| ());
            Some((ran, *sim.state()))
        });
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    closed_loop::<f32>(c, "f32");
    closed_loop::<f64>(c, "f64");
}

criterion_group! { name = group; config = common::config(); targets = benches }
criterion_main!(group);
