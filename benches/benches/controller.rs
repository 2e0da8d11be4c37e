//! `controller/paper_update/{f32,f64}`: one update of the paper's law
//! (MODEL.md §4): the command U_k and the adaptation of φ̂, on the states of
//! a moving closed-loop trajectory.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use safb_benches::{moving_closed_loop, time_cycling, trajectory};
use safb_core::Real;

mod common;

fn paper_update<T: Real>(c: &mut Criterion, name: &str) {
    let (Ok(samples), Ok(sim)) = (trajectory::<T>(), moving_closed_loop::<T>()) else {
        eprintln!("controller/paper_update/{name}: the bench scenario failed to build");
        return;
    };
    let fresh = *sim.controller();
    c.benchmark_group("controller").bench_function(BenchmarkId::new("paper_update", name), |b| {
        b.iter_custom(|iters| {
            time_cycling(iters, &samples, &fresh, |ctrl, s| {
                let _ = black_box(ctrl.update(&s.state, s.omega_r));
            })
        });
    });
}

fn benches(c: &mut Criterion) {
    paper_update::<f32>(c, "f32");
    paper_update::<f64>(c, "f64");
}

criterion_group! { name = group; config = common::config(); targets = benches }
criterion_main!(group);
