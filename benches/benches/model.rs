//! `model/derivative/{f32,f64}` (ẋ = f(x, U, Ωr), MODEL.md §2) and
//! `model/rk4_step/{f32,f64}` (one classical RK4 step over 1 ms, U and Ωr
//! held), on the states and inputs of a moving closed-loop trajectory.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use safb_benches::{moving_closed_loop, time_cycling, trajectory};
use safb_core::Real;

mod common;

fn model<T: Real>(c: &mut Criterion, name: &str) {
    let (Ok(samples), Ok(sim)) = (trajectory::<T>(), moving_closed_loop::<T>()) else {
        eprintln!("model/*/{name}: the bench scenario failed to build");
        return;
    };
    let quad = *sim.plant();
    let dt = sim.controller().dt();
    let mut group = c.benchmark_group("model");
    group.bench_function(BenchmarkId::new("derivative", name), |b| {
        b.iter_custom(|iters| {
            time_cycling(iters, &samples, &(), |(), s| {
                black_box(quad.derivative(&s.state, &s.input, s.omega_r));
            })
        });
    });
    group.bench_function(BenchmarkId::new("rk4_step", name), |b| {
        b.iter_custom(|iters| {
            time_cycling(iters, &samples, &(), |(), s| {
                black_box(quad.step(&s.state, &s.input, s.omega_r, black_box(dt)));
            })
        });
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    model::<f32>(c, "f32");
    model::<f64>(c, "f64");
}

criterion_group! { name = group; config = common::config(); targets = benches }
criterion_main!(group);
