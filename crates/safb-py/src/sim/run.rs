//! A scenario's closed loop run through the core, its rows into a sink:
//! the one function `simulate` and `simulate_batch` share, stopped by an
//! interrupt, its failures explained.

use std::ops::ControlFlow;

use pyo3::prelude::*;
use safb_core::{
    AnyController, AnyReference, ClosedLoop, Controller, Error, Law, MetricsSummary, PlantModel, RigidBodyLoop,
    Scenario, Simulation, Tracking,
};

use super::layout::Layout;
use super::sink::SliceSink;
use super::CHECK_EVERY;
use crate::errors::safb_error;
use crate::types::py_float;

/// Where a run stopped, for the error message.
pub(super) struct RunError {
    /// The core's error (or the scores' overflow), as text.
    pub(super) error: String,
    /// A tick failed (the rows before it can be kept), not the configuration.
    pub(super) truncatable: bool,
    /// The tick that failed, k.
    pub(super) tick: usize,
    /// The control period [s].
    dt: f64,
    /// The scores up to the failing tick (None: the run never started).
    pub(super) metrics: Option<MetricsSummary>,
}

impl RunError {
    /// "the run stopped at tick k (t = … s): why".
    pub(super) fn message(&self) -> String {
        format!("the run stopped at tick {} (t = {} s): {}", self.tick, py_float(self.time()), self.error)
    }
    /// k·dt [s], when the failing tick began.
    pub(super) fn time(&self) -> f64 {
        self.tick as f64 * self.dt
    }
}

/// Why a run did not finish.
pub(super) enum Stopped {
    /// A tick (or the configuration) failed.
    Failed(Box<RunError>),
    /// The caller's `stop` said so (an interrupt).
    Interrupted,
}

/// A scenario's closed loop, ready to run: the paper law as the core's
/// `Scenario::closed_loop` builds it and the tracking law as
/// `Scenario::tracking_loop` does (statically dispatched, no
/// `AnyController` match per tick), any other law through
/// `Scenario::simulation`. For those two laws the loops are the same.
/// One value per run, moved once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub(super) enum Run {
    /// The paper law, statically dispatched.
    Paper(ClosedLoop<f64>),
    /// The tracking law, statically dispatched.
    Tracking(ClosedLoop<f64, Tracking<f64, AnyReference<f64>>>),
    /// Any other law.
    Any(ClosedLoop<f64, AnyController<f64>>),
    /// The tracking law on a rigid body (MODEL.md §9), statically dispatched.
    RigidTracking(RigidBodyLoop<f64, Tracking<f64, AnyReference<f64>>>),
    /// Any other law on a rigid body.
    RigidAny(RigidBodyLoop<f64, AnyController<f64>>),
}

impl Run {
    pub(super) fn new(scenario: &Scenario<f64>) -> Result<Self, Error> {
        Ok(match (scenario.plant.model, scenario.controller.law) {
            (PlantModel::Paper, Law::Paper) => Run::Paper(scenario.closed_loop()?),
            (PlantModel::Paper, Law::Tracking) => Run::Tracking(scenario.tracking_loop()?),
            (PlantModel::Paper, Law::Pid) => Run::Any(scenario.simulation()?),
            (PlantModel::RigidBody, Law::Tracking) => Run::RigidTracking(scenario.rigid_tracking_loop()?),
            (PlantModel::RigidBody, _) => Run::RigidAny(scenario.rigid_body_loop()?),
        })
    }
}

/// Runs one scenario's closed loop through the core's `Scenario::run_loop`
/// (every tick scored), writing the recorded rows into `sink`, and returns
/// the run's scores. `simulate` and `simulate_batch` share this one
/// function, so the core's loop is instantiated once per law in the extension.
/// Every [`CHECK_EVERY`] ticks it asks `stop` whether to give up (an
/// interrupt), and then returns [`Stopped::Interrupted`] at once.
pub(super) fn record_run(
    scenario: &Scenario<f64>,
    run: Run,
    layout: Layout,
    sink: &mut SliceSink<'_>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<MetricsSummary, Stopped> {
    match run {
        Run::Paper(sim) => record(scenario, sim, layout, sink, stop),
        Run::Tracking(sim) => record(scenario, sim, layout, sink, stop),
        Run::Any(sim) => record(scenario, sim, layout, sink, stop),
        Run::RigidTracking(sim) => record(scenario, sim, layout, sink, stop),
        Run::RigidAny(sim) => record(scenario, sim, layout, sink, stop),
    }
}

fn record<S: Simulation<f64>>(
    scenario: &Scenario<f64>,
    sim: S,
    layout: Layout,
    sink: &mut SliceSink<'_>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<MetricsSummary, Stopped> {
    let dt = Simulation::controller(&sim).dt();
    let mut next_tick = 0usize;
    let flow = scenario
        .run_loop_until(sim, |tick| {
            next_tick = tick.k + 1;
            if layout.records(tick.k) {
                sink.push(tick);
            }
            if tick.k % CHECK_EVERY == CHECK_EVERY - 1 && stop() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .map_err(|error| {
            Stopped::Failed(Box::new(RunError {
                error: error.to_string(),
                truncatable: false,
                tick: 0,
                dt,
                metrics: None,
            }))
        })?;
    match flow {
        ControlFlow::Break(()) => Err(Stopped::Interrupted),
        ControlFlow::Continue(outcome) => match outcome.stopped {
            Some(error) => Err(Stopped::Failed(Box::new(RunError {
                error: error.to_string(),
                truncatable: true,
                tick: next_tick,
                dt,
                metrics: overflowed(&outcome.metrics).is_none().then_some(outcome.metrics),
            }))),
            None => match overflowed(&outcome.metrics) {
                None => Ok(outcome.metrics),
                Some((name, v)) => Err(Stopped::Failed(Box::new(RunError {
                    error: format!(
                        "its score {name} = {v} overflowed float64 (the state grew too large to score); \
                         the rows are finite (on_error=\"truncate\" keeps them, without scores)"
                    ),
                    truncatable: true,
                    tick: next_tick.saturating_sub(1),
                    dt,
                    metrics: None,
                }))),
            },
        },
    }
}

/// The first of a run's scores that is not finite, if any:
/// `peak_rotor_fraction` aside, NaN by definition without a rotor limit.
/// A plant driven to ~1e154 and beyond stays finite but its squared
/// errors do not.
fn overflowed(m: &MetricsSummary) -> Option<(&'static str, f64)> {
    crate::metrics::scores(m).into_iter().find(|(_, v)| !v.is_finite())
}

/// A failed run's `SafbError`, `prefix` before the message (`"run 3: "` in a batch).
pub(super) fn run_error(prefix: &str, e: &RunError) -> PyErr {
    safb_error(format!("{prefix}{}", e.message()))
}

/// Runs Python's signal handlers from a thread that released the GIL,
/// attaching for the moment: the handler's exception, if any.
#[allow(clippy::redundant_closure_for_method_calls)] // `attach` takes a closure generic over the lifetime
pub(super) fn check_signals() -> PyResult<()> {
    Python::attach(|py| py.check_signals())
}
