//! Closed-loop runs: `simulate`, `simulate_batch` and their result objects.
//!
//! A run of N ticks records rows k = 0, every, 2·every, … and always the
//! final row k = N, each row as in the core's `ClosedLoop::run` (and the
//! reproduction CSV): t_k, x_k, the applied inputs Ū_k, Ωr_k, the
//! controller's estimates (named by its `estimate_names`: 10 for the
//! paper law, 13 for the tracking law), the unshaped reference position
//! (tracking law only) and whether the rotors clipped. Any law runs
//! (`Scenario::simulation`). Rows are written straight into preallocated
//! buffers with the GIL released; the batch runs on rayon.
//!
//! Interrupts: `simulate` re-attaches every [`CHECK_EVERY`] ticks to run
//! Python's signal handlers (`Python::check_signals`); a batch's calling
//! thread checks them every 5 ms while the runs go on, and stops every
//! run through a shared flag. Either way the handler's exception
//! (`KeyboardInterrupt`) is raised within milliseconds and nothing is
//! returned. A recording over `max_values` values ([`DEFAULT_MAX_VALUES`])
//! is refused before anything is allocated.

use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use numpy::ndarray::{Array2, Array3, ArrayView1, ArrayView2, Axis};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;
use safb_core::{AnyController, ClosedLoop, Controller, Error, Law, MetricsSummary, Scenario, State, Tick};

use crate::convert::{matrix, Int};
use crate::errors::{config_error, core_error, type_error, value_error};
use crate::scenario::PyScenario;
use crate::types::{py_float, py_list, PyParams, PyState};

/// Widths of a row's blocks (the estimates' is the controller's).
const NX: usize = 12;
const NU: usize = 4;
/// The reference position's.
const NR: usize = 3;

/// How many ticks a run goes between checks for an interrupt (Ctrl-C):
/// a few milliseconds of work for any law.
const CHECK_EVERY: usize = 4096;

/// The default cap on the values a recording holds (`max_values=`):
/// 2·10⁸ float64s, about 1.6 GB.
pub const DEFAULT_MAX_VALUES: i64 = 200_000_000;

/// How many batch threads per core `threads=` may ask for.
const THREADS_PER_CORE: usize = 4;

/// The paper law's estimate names (a result's default).
const PAPER_NAMES: [&str; 10] = ["phi1", "phi2", "phi3", "phi4", "phi5", "phi6", "phi7", "phi8", "phi9", "phi10"];

/// What a run records besides x, u: the estimates' names (their width)
/// and whether the law tracks a reference (then `reference` is recorded).
#[derive(Clone)]
struct Columns {
    names: Vec<String>,
    reference: bool,
}

impl Columns {
    fn of(run: &Run) -> Self {
        fn of<C: Controller<f64>>(c: &C) -> Columns {
            Columns {
                names: c.estimate_names().iter().map(|n| n.to_string()).collect(),
                reference: c.reference_position(0.0).is_some(),
            }
        }
        match run {
            Run::Paper(sim) => of(sim.controller()),
            Run::Any(sim) => of(sim.controller()),
        }
    }
    fn ne(&self) -> usize {
        self.names.len()
    }
    fn nr(&self) -> usize {
        if self.reference {
            NR
        } else {
            0
        }
    }
}

/// Which ticks a run records.
#[derive(Clone, Copy)]
struct Layout {
    steps: usize,
    every: usize,
    rows: usize,
}

impl Layout {
    fn new(steps: usize, every: &Int) -> PyResult<Self> {
        let every = every.count("every", "")?;
        let rows = steps / every + 1 + usize::from(steps % every != 0);
        Ok(Self { steps, every, rows })
    }

    fn records(&self, k: usize) -> bool {
        k % self.every == 0 || k == self.steps
    }

    /// The recorded tick indices.
    fn ticks(&self) -> Vec<i64> {
        let mut k: Vec<i64> = (0..=self.steps).step_by(self.every).map(|k| k as i64).collect();
        if self.steps % self.every != 0 {
            k.push(self.steps as i64);
        }
        k
    }
}

/// The recorded blocks of one run or of M runs, flat, zeroed.
///
/// Zeroed by the allocator (`calloc`, through `vec!`): a large buffer is fresh
/// pages that the kernel zeroes on first touch — by the worker writing its
/// rows, in parallel, not in a pass here. Rust-owned rather than
/// `numpy.zeros`: numpy asks for transparent huge pages above 4 MiB, and on
/// the development KVM guest faulting those in cost ~0.5 s of kernel time per
/// 217 MB batch, against ~0.1 s for 4 KiB pages.
struct Buffers {
    t: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    estimates: Vec<f64>,
    reference: Vec<f64>,
    omega_r: Vec<f64>,
    saturated: Vec<bool>,
}

impl Buffers {
    /// `t` of `rows` rows (shared by a batch) and the rest of `runs × rows`,
    /// or `MemoryError` (never an abort).
    fn zeroed(runs: usize, rows: usize, columns: &Columns) -> PyResult<Self> {
        let (ne, nr) = (columns.ne(), columns.nr());
        let too_big = || {
            pyo3::exceptions::PyMemoryError::new_err(
                "the recording does not fit in memory: record fewer ticks (every=...) or fewer runs",
            )
        };
        let n = runs.checked_mul(rows).ok_or_else(too_big)?;
        let f64s = n.checked_mul(NX + NU + ne + nr + 1).and_then(|v| v.checked_add(rows)).ok_or_else(too_big)?;
        let bytes = f64s.checked_mul(size_of::<f64>()).and_then(|b| b.checked_add(n)).ok_or_else(too_big)?;
        // `vec!` aborts when an allocation fails, so first ask fallibly for the
        // whole recording at once (not touched, given back at once). Under
        // glibc, freeing that mmap'd block also raises its dynamic mmap/trim
        // thresholds to the recording's size (up to 32 MiB), so the heap keeps
        // a freed recording for the next call instead of trimming it and
        // faulting it in again: ~530 page faults, ~0.4 ms, per figure-2
        // `simulate`. Allocator behaviour, not a guarantee.
        let mut probe = Vec::<u8>::new();
        probe.try_reserve_exact(bytes).map_err(|_| too_big())?;
        drop(std::hint::black_box(probe)); // not optimised away
        Ok(Self {
            t: vec![0.0; rows],
            x: vec![0.0; n * NX],
            u: vec![0.0; n * NU],
            estimates: vec![0.0; n * ne],
            reference: vec![0.0; n * nr],
            omega_r: vec![0.0; n],
            saturated: vec![false; n],
        })
    }
}

/// Refuses, before anything is allocated, a recording of `runs × rows`
/// rows over `max_values` values (every recorded number, flag included).
fn check_recording(runs: usize, rows: usize, columns: &Columns, max_values: &Int) -> PyResult<()> {
    let cap = max_values.count("max_values", "")?;
    let width = NX + NU + columns.ne() + columns.nr() + 2;
    let values = (runs as u128) * (rows as u128) * (width as u128) + rows as u128;
    if values > cap as u128 {
        let gb = values as f64 * 8.0 / 1e9;
        return Err(value_error(format!(
            "the recording would hold {values} values ({runs} run(s) × {rows} rows × {width}, about {gb:.1} GB), \
             over max_values = {cap}: record fewer ticks (every=...), fewer runs (or record=False), \
             or pass a larger max_values"
        )));
    }
    Ok(())
}

impl Buffers {
    /// Keeps one run's first `rows` rows.
    fn truncate(&mut self, rows: usize, columns: &Columns) {
        self.t.truncate(rows);
        self.x.truncate(rows * NX);
        self.u.truncate(rows * NU);
        self.estimates.truncate(rows * columns.ne());
        self.reference.truncate(rows * columns.nr());
        self.omega_r.truncate(rows);
        self.saturated.truncate(rows);
    }
}

fn shape_error(e: numpy::ndarray::ShapeError) -> PyErr {
    value_error(e.to_string())
}

/// One run's slices of the output arrays: each recorded row is written
/// straight into them. `t` may be empty (a batch keeps run 0's only).
struct SliceSink<'a> {
    t: std::slice::IterMut<'a, f64>,
    x: std::slice::ChunksExactMut<'a, f64>,
    u: std::slice::ChunksExactMut<'a, f64>,
    estimates: std::slice::ChunksExactMut<'a, f64>,
    reference: std::slice::ChunksExactMut<'a, f64>,
    omega_r: std::slice::IterMut<'a, f64>,
    saturated: std::slice::IterMut<'a, bool>,
    /// The rows written so far.
    rows: usize,
}

impl<'a> SliceSink<'a> {
    #[allow(clippy::too_many_arguments)]
    fn new(
        t: &'a mut [f64],
        x: &'a mut [f64],
        u: &'a mut [f64],
        estimates: &'a mut [f64],
        reference: &'a mut [f64],
        omega_r: &'a mut [f64],
        saturated: &'a mut [bool],
        columns: &Columns,
    ) -> Self {
        Self {
            t: t.iter_mut(),
            x: x.chunks_exact_mut(NX),
            u: u.chunks_exact_mut(NU),
            estimates: estimates.chunks_exact_mut(columns.ne().max(1)),
            reference: reference.chunks_exact_mut(NR),
            omega_r: omega_r.iter_mut(),
            saturated: saturated.iter_mut(),
            rows: 0,
        }
    }

    /// Records one row (the slices have exactly one row per recorded tick).
    #[inline]
    fn push<E: AsRef<[f64]>>(&mut self, tick: &Tick<f64, E>) {
        self.rows += 1;
        if let Some(t) = self.t.next() {
            *t = tick.time;
        }
        if let Some(x) = self.x.next() {
            x.copy_from_slice(&tick.state.to_paper_array());
        }
        if let Some(u) = self.u.next() {
            u.copy_from_slice(&tick.input.to_array());
        }
        if let Some(e) = self.estimates.next() {
            e.iter_mut().zip(tick.estimates.as_ref()).for_each(|(d, s)| *d = *s);
        }
        if let (Some(r), Some(p)) = (self.reference.next(), tick.reference) {
            r.copy_from_slice(p.as_slice());
        }
        if let Some(w) = self.omega_r.next() {
            *w = tick.omega_r;
        }
        if let Some(s) = self.saturated.next() {
            *s = tick.saturated;
        }
    }
}

/// Where a run stopped, for the error message.
struct RunError {
    /// The core's error (or the scores' overflow), as text.
    error: String,
    /// A tick failed (the rows before it can be kept), not the configuration.
    truncatable: bool,
    tick: usize,
    dt: f64,
    /// The scores up to the failing tick (None: the run never started).
    metrics: Option<MetricsSummary>,
}

impl RunError {
    fn message(&self) -> String {
        format!("the run stopped at tick {} (t = {} s): {}", self.tick, py_float(self.time()), self.error)
    }
    fn time(&self) -> f64 {
        self.tick as f64 * self.dt
    }
}

/// Why a run did not finish.
enum Stopped {
    /// A tick (or the configuration) failed.
    Failed(Box<RunError>),
    /// The caller's `stop` said so (an interrupt).
    Interrupted,
}

/// A scenario's closed loop, ready to run: the paper law as the core's
/// `Scenario::closed_loop` builds it (statically dispatched, as fast as
/// before the tracking law existed), any other law through
/// `Scenario::simulation`. For the paper law the two are the same loop.
/// One value per run, moved once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Run {
    Paper(ClosedLoop<f64>),
    Any(ClosedLoop<f64, AnyController<f64>>),
}

impl Run {
    fn new(scenario: &Scenario<f64>) -> Result<Self, Error> {
        Ok(match scenario.controller.law {
            Law::Paper => Run::Paper(scenario.closed_loop()?),
            _ => Run::Any(scenario.simulation()?),
        })
    }
}

/// Runs one scenario's closed loop through the core's `Scenario::run_loop`
/// (every tick scored), writing the recorded rows into `sink`, and returns
/// the run's scores. `simulate` and `simulate_batch` share this one
/// function, so the core's loop is instantiated once per law in the extension.
/// Every [`CHECK_EVERY`] ticks it asks `stop` whether to give up (an
/// interrupt), and then returns [`Stopped::Interrupted`] at once.
fn record_run(
    scenario: &Scenario<f64>,
    run: Run,
    layout: Layout,
    sink: &mut SliceSink<'_>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<MetricsSummary, Stopped> {
    match run {
        Run::Paper(sim) => record(scenario, sim, layout, sink, stop),
        Run::Any(sim) => record(scenario, sim, layout, sink, stop),
    }
}

fn record<C: Controller<f64> + Clone>(
    scenario: &Scenario<f64>,
    sim: ClosedLoop<f64, C>,
    layout: Layout,
    sink: &mut SliceSink<'_>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<MetricsSummary, Stopped> {
    let dt = sim.controller().dt();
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
    let [ox, oy, oz] = m.overshoot_percent;
    let [lx, ly, lz] = m.last_window_mean;
    [
        ("position_rms", m.position_rms),
        ("position_rms_late", m.position_rms_late),
        ("position_max", m.position_max),
        ("attitude_rms", m.attitude_rms),
        ("attitude_max", m.attitude_max),
        ("yaw_rms", m.yaw_rms),
        ("yaw_max", m.yaw_max),
        ("settling_time_fraction", m.settling_time_fraction),
        ("settling_time_band", m.settling_time_band),
        ("overshoot_percent", ox),
        ("overshoot_percent", oy),
        ("overshoot_percent", oz),
        ("last_window_mean", lx),
        ("last_window_mean", ly),
        ("last_window_mean", lz),
        ("effort", m.effort),
        ("attitude_effort", m.attitude_effort),
        ("saturated_fraction", m.saturated_fraction),
        ("max_tilt", m.max_tilt),
        ("min_altitude", m.min_altitude),
        ("estimate_excursion", m.estimate_excursion),
        ("position_max_late", m.position_max_late),
        ("position_mean_late", m.position_mean_late),
        ("angle_max_late", m.angle_max_late),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
}

/// `KeyboardInterrupt` (or whatever the signal handler raised), for a run
/// its caller stopped.
fn interrupted(raised: Option<PyErr>) -> PyErr {
    raised.unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err(()))
}

// --------------------------------------------------------------------------------------------
// simulate

/// A scenario's closed loop, any law (validated when the scenario was built).
fn closed_loop(scenario: &Scenario<f64>) -> PyResult<Run> {
    Run::new(scenario).map_err(core_error)
}

/// An (R, W) block as a new array.
fn block2(py: Python<'_>, rows: usize, width: usize, values: Vec<f64>) -> PyResult<Py<PyArray2<f64>>> {
    Ok(Array2::from_shape_vec((rows, width), values).map_err(shape_error)?.into_pyarray(py).unbind())
}

/// Runs a scenario in Rust (GIL released) and returns its recorded rows.
/// Checks for Ctrl-C every few milliseconds (`KeyboardInterrupt`);
/// refuses a recording over `max_values` values before allocating it; a
/// failing tick raises `SafbError` (`on_error="raise"`) or returns the
/// rows recorded before it with `result.stopped` set (`"truncate"`).
#[pyfunction]
#[pyo3(
    signature = (scenario, *, every = Int::Fits(1), on_error = "raise", max_values = Int::Fits(DEFAULT_MAX_VALUES)),
    text_signature = "(scenario, *, every=1, on_error='raise', max_values=200000000)"
)]
pub fn simulate(
    py: Python<'_>,
    scenario: &PyScenario,
    every: Int,
    on_error: &str,
    max_values: Int,
) -> PyResult<PySimulationResult> {
    let truncate = match on_error {
        "raise" => false,
        "truncate" => true,
        other => {
            return Err(value_error(format!("on_error is {other:?}: it must be \"raise\" or \"truncate\"")));
        }
    };
    let layout = Layout::new(scenario.inner.steps().map_err(core_error)?, &every)?;
    let sim = closed_loop(&scenario.inner)?;
    let columns = Columns::of(&sim);
    check_recording(1, layout.rows, &columns, &max_values)?;
    let r = layout.rows;
    let mut b = Buffers::zeroed(1, r, &columns)?;
    let (outcome, rows, raised) = {
        let Buffers { t, x, u, estimates, reference, omega_r, saturated } = &mut b;
        let mut sink = SliceSink::new(t, x, u, estimates, reference, omega_r, saturated, &columns);
        let scenario = &scenario.inner;
        let mut raised: Option<PyErr> = None;
        let outcome = py.detach(|| {
            // Back on the interpreter for a moment, every few milliseconds.
            let mut stop = || match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    raised = Some(e);
                    true
                }
            };
            record_run(scenario, sim, layout, &mut sink, &mut stop)
        });
        (outcome, sink.rows, raised)
    };
    let (metrics, stopped, r) = match outcome {
        Ok(m) => (Some(m), None, r),
        Err(Stopped::Interrupted) => return Err(interrupted(raised)),
        Err(Stopped::Failed(e)) if truncate && e.truncatable => {
            let stop = RunStop { tick: e.tick, time: e.time(), error: e.error.clone() };
            (e.metrics, Some(stop), rows)
        }
        Err(Stopped::Failed(e)) => return Err(core_error_message(&e)),
    };
    b.truncate(r, &columns);
    let mut ticks = layout.ticks();
    ticks.truncate(r);
    let reference = if columns.reference { Some(block2(py, r, NR, b.reference)?) } else { None };
    Ok(PySimulationResult {
        t: b.t.into_pyarray(py).unbind(),
        k: ticks.into_pyarray(py).unbind(),
        x: block2(py, r, NX, b.x)?,
        u: block2(py, r, NU, b.u)?,
        estimates: block2(py, r, columns.ne(), b.estimates)?,
        omega_r: b.omega_r.into_pyarray(py).unbind(),
        saturated: b.saturated.into_pyarray(py).unbind(),
        estimate_names: columns.names,
        reference,
        metrics,
        stopped,
    })
}

/// Where and why a run kept with `on_error="truncate"` stopped.
#[derive(Clone, Debug)]
struct RunStop {
    tick: usize,
    time: f64,
    error: String,
}

fn core_error_message(e: &RunError) -> PyErr {
    crate::errors::SafbError::new_err(e.message())
}

// --------------------------------------------------------------------------------------------
// simulate_batch

/// Runs M scenarios in parallel in Rust (GIL released) and stacks them,
/// each scored (`metrics`, one dict per run). The runs must share dt,
/// duration and the law (a batch of one law has one estimate width);
/// mixing laws is refused. `record=False` keeps no rows (every array has
/// 0 rows), only the scores: a Monte Carlo's path. `threads` is at most
/// 4 × the cores; a recording over `max_values` values is refused before
/// it is allocated; Ctrl-C stops every run within milliseconds
/// (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(
    signature = (scenarios, *, initial_states = None, params = None, every = Int::Fits(1), threads = None, record = true, max_values = Int::Fits(DEFAULT_MAX_VALUES)),
    text_signature = "(scenarios, *, initial_states=None, params=None, every=1, threads=None, record=True, max_values=200000000)"
)]
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch(
    py: Python<'_>,
    scenarios: &Bound<'_, PyAny>,
    initial_states: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
    every: Int,
    threads: Option<Int>,
    record: bool,
    max_values: Int,
) -> PyResult<PyBatchResult> {
    let runs = batch_scenarios(scenarios, initial_states, params)?;
    let first = runs.first().ok_or_else(|| value_error("simulate_batch needs at least one run"))?;
    let steps = first.steps().map_err(core_error)?;
    let dt = first.dt;
    let law = first.controller.law;
    let mut sims = Vec::with_capacity(runs.len());
    for (i, s) in runs.iter().enumerate() {
        sims.push(Run::new(s).map_err(|e| config_error(format!("run {i}: {e}")))?);
        if s.steps().map_err(core_error)? != steps || s.dt != dt {
            return Err(value_error(format!(
                "run {i} has dt = {} and {} ticks, run 0 has dt = {} and {steps}: runs must share dt and duration to stack",
                py_float(s.dt),
                s.steps().unwrap_or(0),
                py_float(dt)
            )));
        }
        if s.controller.law != law {
            return Err(value_error(format!(
                "run {i} flies the {} law, run 0 the {} law: a batch stacks runs of one law \
                 (their estimates differ in number); run them in two batches",
                s.controller.law.name(),
                law.name()
            )));
        }
    }
    let columns = sims.first().map(Columns::of).ok_or_else(|| value_error("no run"))?;
    let pool = match threads {
        None => None,
        Some(n) => {
            let n = n.count("threads", " (or None for all cores)")?;
            let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
            let cap = THREADS_PER_CORE * cores;
            if n > cap {
                return Err(value_error(format!(
                    "threads is {n}: at most {cap} ({THREADS_PER_CORE} × the {cores} cores), or None for all cores"
                )));
            }
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
            )
        }
    };
    let layout = Layout::new(steps, &every)?;
    // Without recording, every block has 0 rows: only the scores are kept.
    let r = if record { layout.rows } else { 0 };
    let m = runs.len();
    let (ne, nr) = (columns.ne(), columns.nr());
    check_recording(m, r, &columns, &max_values)?;
    let mut b = Buffers::zeroed(m, r, &columns)?;
    let outcome = {
        let Buffers { t, x, u, estimates, reference, omega_r, saturated } = &mut b;
        // One sink per run over its rows of the (M, R, ·) blocks; `t` is
        // shared, so only run 0 writes it. An empty block (no reference,
        // no estimates, nothing recorded) gives each run an empty slice.
        let mut t0 = Some(t.as_mut_slice());
        let sinks: Vec<((&Scenario<f64>, Run), SliceSink<'_>)> = runs
            .iter()
            .zip(sims)
            .zip(per_run(x, m, r * NX))
            .zip(per_run(u, m, r * NU))
            .zip(per_run(estimates, m, r * ne))
            .zip(per_run(reference, m, r * nr))
            .zip(per_run(omega_r, m, r))
            .zip(per_run(saturated, m, r))
            .map(|((((((s, x), u), e), rf), w), sat)| {
                (s, SliceSink::new(t0.take().unwrap_or_default(), x, u, e, rf, w, sat, &columns))
            })
            .collect();
        let cancel = AtomicBool::new(false);
        let cancel = &cancel;
        let work = move || {
            let results: Vec<Result<MetricsSummary, Stopped>> = sinks
                .into_par_iter()
                .map(|((scenario, s), mut sink)| {
                    let mut stop = || cancel.load(Ordering::Relaxed);
                    if stop() {
                        return Err(Stopped::Interrupted);
                    }
                    record_run(scenario, s, layout, &mut sink, &mut stop)
                })
                .collect();
            results
        };
        // The runs go on on the pool while this thread, the caller's, checks
        // for signals every few milliseconds (only the main thread can) and
        // tells the runs to stop through `cancel`.
        py.detach(|| {
            std::thread::scope(|scope| {
                let (done, finished) = std::sync::mpsc::channel::<()>();
                let worker = scope.spawn(move || {
                    let results = match &pool {
                        Some(pool) => pool.install(work),
                        None => work(),
                    };
                    let _ = done.send(());
                    results
                });
                let mut raised: Option<PyErr> = None;
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    finished.recv_timeout(Duration::from_millis(5))
                {
                    if raised.is_none() {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            raised = Some(e);
                            cancel.store(true, Ordering::Relaxed);
                        }
                    }
                }
                (worker.join(), raised)
            })
        })
    };
    let (results, raised) = outcome;
    let results = results.map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("a batch worker failed"))?;
    let mut metrics = Vec::with_capacity(results.len());
    let mut was_interrupted = false;
    for (i, res) in results.into_iter().enumerate() {
        match res {
            Ok(m) => metrics.push(m),
            Err(Stopped::Interrupted) => was_interrupted = true,
            Err(Stopped::Failed(e)) if !was_interrupted && raised.is_none() => {
                return Err(crate::errors::SafbError::new_err(format!("run {i}: {}", e.message())))
            }
            Err(Stopped::Failed(_)) => was_interrupted = true,
        }
    }
    if was_interrupted || raised.is_some() {
        return Err(interrupted(raised));
    }
    let block3 = |width: usize, values: Vec<f64>| -> PyResult<Py<PyArray3<f64>>> {
        Ok(Array3::from_shape_vec((m, r, width), values).map_err(shape_error)?.into_pyarray(py).unbind())
    };
    let reference = if columns.reference { Some(block3(NR, b.reference)?) } else { None };
    let ticks = if record { layout.ticks() } else { Vec::new() };
    Ok(PyBatchResult {
        t: b.t.into_pyarray(py).unbind(),
        k: ticks.into_pyarray(py).unbind(),
        x: block3(NX, b.x)?,
        u: block3(NU, b.u)?,
        estimates: block3(ne, b.estimates)?,
        omega_r: Array2::from_shape_vec((m, r), b.omega_r).map_err(shape_error)?.into_pyarray(py).unbind(),
        saturated: Array2::from_shape_vec((m, r), b.saturated).map_err(shape_error)?.into_pyarray(py).unbind(),
        estimate_names: columns.names,
        reference,
        metrics: metrics.into_iter().map(Some).collect(),
    })
}

/// `block` cut into `m` runs of `width` values each (`m` empty slices
/// when `width` is 0: nothing of this block is recorded).
fn per_run<T>(block: &mut [T], m: usize, width: usize) -> Vec<&mut [T]> {
    if width == 0 {
        (0..m).map(|_| Default::default()).collect()
    } else {
        block.chunks_exact_mut(width).collect()
    }
}

fn batch_scenarios(
    scenarios: &Bound<'_, PyAny>,
    initial_states: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<Scenario<f64>>> {
    let base: Vec<Scenario<f64>> = if let Ok(s) = scenarios.cast::<PyScenario>() {
        vec![s.get().inner.clone()]
    } else {
        let list: Vec<PyScenario> = scenarios
            .extract()
            .map_err(|_| type_error("scenarios must be a Scenario or a sequence of Scenario objects".to_string()))?;
        list.into_iter().map(|s| s.inner).collect()
    };
    let states: Option<Vec<[f64; 12]>> = initial_states.map(|x| matrix::<12>(x, "initial_states")).transpose()?;
    let params: Option<Vec<PyParams>> = params
        .map(|p| p.extract().map_err(|_| type_error("params must be a sequence of Params objects")))
        .transpose()?;
    let empty = [
        ("scenarios", Some(base.len())),
        ("initial_states", states.as_ref().map(Vec::len)),
        ("params", params.as_ref().map(Vec::len)),
    ];
    if let Some((name, _)) = empty.iter().find(|(_, n)| *n == Some(0)) {
        return Err(value_error(format!("simulate_batch needs at least one run: {name} is empty")));
    }
    let mut lengths = vec![("scenarios", base.len())];
    if let Some(s) = &states {
        lengths.push(("initial_states", s.len()));
    }
    if let Some(p) = &params {
        lengths.push(("params", p.len()));
    }
    let m = lengths.iter().map(|&(_, n)| n).max().unwrap_or(0);
    for &(name, n) in &lengths {
        if n != m && !(name == "scenarios" && n == 1) {
            let all: Vec<String> = lengths.iter().map(|(k, n)| format!("{k}: {n}")).collect();
            return Err(value_error(format!(
                "batch lengths disagree ({}): give M of each, or one scenario",
                all.join(", ")
            )));
        }
    }
    (0..m)
        .map(|i| {
            let mut s = base.get(i).or(base.first()).cloned().ok_or_else(|| value_error("no scenario"))?;
            if let Some(x) = states.as_ref().and_then(|v| v.get(i)) {
                s.initial_state = State::from_paper_array(*x);
            }
            if let Some(p) = params.as_ref().and_then(|v| v.get(i)) {
                s.params = p.inner;
            }
            Ok(s)
        })
        .collect()
}

// --------------------------------------------------------------------------------------------
// Results

/// A result's `metrics=` argument: None or an empty dict (no scores), or
/// a whole metrics dict.
fn metrics_arg(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<MetricsSummary>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) if o.cast::<PyDict>().is_ok_and(|d| d.is_empty()) => Ok(None),
        Some(o) => crate::metrics::from_dict(o, what).map(Some),
    }
}

/// The estimate names of a result: given (a sequence of str), else the
/// paper law's ten.
fn names_arg(names: Option<Vec<String>>) -> Vec<String> {
    names.unwrap_or_else(|| PAPER_NAMES.iter().map(|n| n.to_string()).collect())
}

/// One run's recorded rows as float64 arrays: `t` (R,), `k` (R,) tick
/// indices, `x` (R, 12) in the paper's order, `u` (R, 4) the applied inputs,
/// `estimates` (R, E) the controller's E estimates named by
/// `estimate_names` (10 for the paper law, 13 for the tracking law),
/// `reference` (R, 3) the unshaped reference position for a law that
/// tracks one (None for the paper law), `omega_r` (R,) and `saturated`
/// (R,). With every tick recorded, R = N + 1 and row k is the CSV's row k.
#[pyclass(name = "SimulationResult", module = "safb", frozen)]
pub struct PySimulationResult {
    /// t_k [s].
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// k, the tick index of each row.
    #[pyo3(get)]
    k: Py<PyArray1<i64>>,
    /// x_k in the paper's order x1…x12.
    #[pyo3(get)]
    x: Py<PyArray2<f64>>,
    /// Ū_k = U1…U4 applied over [t_k, t_k + dt) (on the last row: what the law computes).
    #[pyo3(get)]
    u: Py<PyArray2<f64>>,
    /// The estimates U_k was computed with, in the order of `estimate_names`.
    #[pyo3(get)]
    estimates: Py<PyArray2<f64>>,
    /// Ωr_k, applied over the previous interval [rad/s].
    #[pyo3(get)]
    omega_r: Py<PyArray1<f64>>,
    /// Whether the rotors clipped U_k.
    #[pyo3(get)]
    saturated: Py<PyArray1<bool>>,
    estimate_names: Vec<String>,
    /// The unshaped reference position at t_k [m] (None: the law tracks none).
    #[pyo3(get)]
    reference: Option<Py<PyArray2<f64>>>,
    /// The run's scores over every tick (None: a result built without them).
    metrics: Option<MetricsSummary>,
    /// Where a run kept with `on_error="truncate"` stopped (None: it ran to the end).
    stopped: Option<RunStop>,
}

/// A result's `stopped=` argument: None, or a dict of `tick`, `t`, `error`.
fn stopped_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<RunStop>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let d = obj.cast::<PyDict>().map_err(|_| type_error("stopped must be None or a dict of tick, t, error"))?;
    let get = |key: &str| {
        d.get_item(key)?.ok_or_else(|| type_error(format!("stopped must have the key {key:?} (tick, t, error)")))
    };
    let tick: usize = get("tick")?.extract().map_err(|_| type_error("stopped[\"tick\"] must be an int >= 0"))?;
    let time = crate::convert::Float::from_any(&get("t")?, "stopped[\"t\"]")?;
    let error: String = get("error")?.extract().map_err(|_| type_error("stopped[\"error\"] must be a str"))?;
    Ok(Some(RunStop { tick, time, error }))
}

fn expect_shape(name: &str, got: &[usize], want: &[usize]) -> PyResult<()> {
    if got == want {
        Ok(())
    } else {
        Err(value_error(format!("{name} must have shape {want:?}, got {got:?}")))
    }
}

#[pymethods]
impl PySimulationResult {
    #[new]
    #[pyo3(signature = (*, t, k, x, u, estimates, omega_r, saturated, estimate_names = None, reference = None, metrics = None, stopped = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        t: Bound<'_, PyArray1<f64>>,
        k: Bound<'_, PyArray1<i64>>,
        x: Bound<'_, PyArray2<f64>>,
        u: Bound<'_, PyArray2<f64>>,
        estimates: Bound<'_, PyArray2<f64>>,
        omega_r: Bound<'_, PyArray1<f64>>,
        saturated: Bound<'_, PyArray1<bool>>,
        estimate_names: Option<Vec<String>>,
        reference: Option<Bound<'_, PyArray2<f64>>>,
        metrics: Option<Bound<'_, PyAny>>,
        stopped: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let metrics = metrics_arg(metrics.as_ref(), "metrics")?;
        let stopped = stopped_arg(stopped.as_ref())?;
        let r = t.len();
        let names = names_arg(estimate_names);
        expect_shape("k", k.shape(), &[r])?;
        expect_shape("x", x.shape(), &[r, NX])?;
        expect_shape("u", u.shape(), &[r, NU])?;
        expect_shape("estimates", estimates.shape(), &[r, names.len()])?;
        expect_shape("omega_r", omega_r.shape(), &[r])?;
        expect_shape("saturated", saturated.shape(), &[r])?;
        if let Some(rf) = &reference {
            expect_shape("reference", rf.shape(), &[r, NR])?;
        }
        Ok(Self {
            t: t.unbind(),
            k: k.unbind(),
            x: x.unbind(),
            u: u.unbind(),
            estimates: estimates.unbind(),
            omega_r: omega_r.unbind(),
            saturated: saturated.unbind(),
            estimate_names: names,
            reference: reference.map(Bound::unbind),
            metrics,
            stopped,
        })
    }

    /// None for a run that reached its end; for one kept with
    /// `simulate(..., on_error="truncate")` after a tick failed, a dict:
    /// `tick` (the tick that failed, k; the rows end at tick k − 1 or
    /// before), `t` (k·dt [s]) and `error` (the core's message). A run
    /// whose rows are finite but whose scores overflowed keeps every row,
    /// `tick` = N, and no `metrics`.
    #[getter]
    fn stopped<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.stopped
            .as_ref()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("tick", s.tick)?;
                d.set_item("t", s.time)?;
                d.set_item("error", &s.error)?;
                Ok(d)
            })
            .transpose()
    }

    /// The run's scores over every tick (recorded or not), as a new dict
    /// keyed by the core's `MetricsSummary` fields in SI units (m, rad, s;
    /// see MODEL.md §8): `position_rms`, `position_max`, `settling_time_band`,
    /// `overshoot_percent` (x, y, z), `effort`, `estimate_excursion`, …
    /// Empty for a result built without them.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.metrics {
            Some(m) => crate::metrics::to_dict(py, m),
            None => Ok(PyDict::new(py)),
        }
    }

    /// The number of recorded rows.
    fn __len__(&self, py: Python<'_>) -> usize {
        self.t.bind(py).len()
    }

    /// The names of the `estimates` columns (phi1…phi10; the tracking law
    /// adds d_phi, d_theta, d_psi).
    #[getter]
    fn estimate_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.estimate_names)
    }

    /// The state of the last recorded row (the final state x_N).
    #[getter]
    fn final_state(&self, py: Python<'_>) -> PyResult<PyState> {
        let x = self.x.bind(py).try_readonly().map_err(|e| value_error(e.to_string()))?;
        let view = x.as_array();
        let last = view.rows().into_iter().next_back().ok_or_else(|| value_error("the result has no rows"))?;
        let mut a = [0.0; 12];
        a.iter_mut().zip(last.iter()).for_each(|(d, s)| *d = *s);
        Ok(PyState { inner: State::from_paper_array(a) })
    }

    /// The rows as CSV (Rust `{:?}` floats): `t,x1,…,x12,U1,…,U4`, then
    /// `ref_x,ref_y,ref_z` when the law tracks a reference, then the
    /// estimates by name (for the paper law exactly the reproduction CSV,
    /// `safb_core::CSV_HEADER`). Written to `path`, or returned as a
    /// string when `path` is None.
    #[pyo3(signature = (path = None))]
    fn to_csv(&self, py: Python<'_>, path: Option<PathBuf>) -> PyResult<Option<String>> {
        let ro = |e: numpy::BorrowError| value_error(e.to_string());
        let t = self.t.bind(py).try_readonly().map_err(ro)?;
        let x = self.x.bind(py).try_readonly().map_err(ro)?;
        let u = self.u.bind(py).try_readonly().map_err(ro)?;
        let e = self.estimates.bind(py).try_readonly().map_err(ro)?;
        let rf = match &self.reference {
            Some(r) => Some(r.bind(py).try_readonly().map_err(ro)?),
            None => None,
        };
        let text = csv(
            t.as_array(),
            x.as_array(),
            u.as_array(),
            rf.as_ref().map(|r| r.as_array()),
            e.as_array(),
            &self.estimate_names,
        );
        match path {
            None => Ok(Some(text)),
            Some(p) => {
                let io = |err: std::io::Error| pyo3::exceptions::PyOSError::new_err(format!("{}: {err}", p.display()));
                let mut f = std::io::BufWriter::new(std::fs::File::create(&p).map_err(io)?);
                f.write_all(text.as_bytes()).map_err(io)?;
                f.flush().map_err(io)?;
                Ok(None)
            }
        }
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = PyDict::new(py);
        d.set_item("t", &self.t)?;
        d.set_item("k", &self.k)?;
        d.set_item("x", &self.x)?;
        d.set_item("u", &self.u)?;
        d.set_item("estimates", &self.estimates)?;
        d.set_item("omega_r", &self.omega_r)?;
        d.set_item("saturated", &self.saturated)?;
        d.set_item("estimate_names", self.estimate_names.clone())?;
        d.set_item("reference", &self.reference)?;
        d.set_item("metrics", self.metrics(py)?)?;
        d.set_item("stopped", self.stopped(py)?)?;
        Ok((PyTuple::empty(py), d))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let t = self.t.bind(py);
        let r = t.len();
        let span = match (t.get_owned(0), r.checked_sub(1).and_then(|i| t.get_owned(i))) {
            (Some(a), Some(b)) => format!("{}..{} s", py_float(a), py_float(b)),
            _ => "empty".into(),
        };
        let final_attitude = self.final_state(py).map(|s| py_list(s.inner.attitude.as_slice())).unwrap_or_default();
        let clipped =
            self.saturated.bind(py).try_readonly().map(|s| s.as_array().iter().filter(|&&v| v).count()).unwrap_or(0);
        let ne = self.estimate_names.len();
        let reference = if self.reference.is_some() { format!(", reference: ({r}, 3)") } else { String::new() };
        let stopped = match &self.stopped {
            Some(s) => format!(", stopped at tick {}", s.tick),
            None => String::new(),
        };
        format!(
            "SimulationResult(rows={r}, t={span}, x: ({r}, 12), u: ({r}, 4), estimates: ({r}, {ne}){reference}, \
             final attitude={final_attitude}, saturated rows={clipped}{stopped})"
        )
    }
}

/// The CSV text of a run's rows: the core's row format
/// ([`safb_core::write_csv_row`]); the header `t,x1…x12,U1…U4`, the
/// reference's columns if any, then the estimates' names.
fn csv(
    t: ArrayView1<'_, f64>,
    x: ArrayView2<'_, f64>,
    u: ArrayView2<'_, f64>,
    reference: Option<ArrayView2<'_, f64>>,
    e: ArrayView2<'_, f64>,
    names: &[String],
) -> String {
    let nr = if reference.is_some() { NR } else { 0 };
    let mut s = String::with_capacity((t.len() + 1) * (1 + NX + NU + nr + names.len()) * 22);
    s.push('t');
    (1..=NX).for_each(|i| s.push_str(&format!(",x{i}")));
    (1..=NU).for_each(|i| s.push_str(&format!(",U{i}")));
    if reference.is_some() {
        s.push_str(",ref_x,ref_y,ref_z");
    }
    names.iter().for_each(|n| {
        s.push(',');
        s.push_str(n);
    });
    s.push('\n');
    let empty = Array2::<f64>::zeros((0, 0));
    let rf = reference.unwrap_or_else(|| empty.view());
    let mut rf_rows = rf.rows().into_iter();
    for (((t, x), u), e) in t.iter().zip(x.rows()).zip(u.rows()).zip(e.rows()) {
        let r = if nr > 0 { rf_rows.next() } else { None };
        let values = x.iter().chain(u.iter()).chain(r.into_iter().flatten()).chain(e.iter()).copied();
        let _ = safb_core::write_csv_row(&mut s, *t, values);
    }
    s
}

/// M runs of one law stacked: `t` (R,) and `k` (R,) shared, `x` (M, R, 12),
/// `u` (M, R, 4), `estimates` (M, R, E) named by `estimate_names`,
/// `reference` (M, R, 3) or None, `omega_r` (M, R), `saturated` (M, R).
/// `batch[i]` is run i as a `SimulationResult`.
#[pyclass(name = "BatchResult", module = "safb", frozen)]
pub struct PyBatchResult {
    /// t_k [s], shared by every run.
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// The recorded tick indices.
    #[pyo3(get)]
    k: Py<PyArray1<i64>>,
    /// x, (M, R, 12).
    #[pyo3(get)]
    x: Py<PyArray3<f64>>,
    /// Ū, (M, R, 4).
    #[pyo3(get)]
    u: Py<PyArray3<f64>>,
    /// The estimates, (M, R, E).
    #[pyo3(get)]
    estimates: Py<PyArray3<f64>>,
    /// Ωr, (M, R).
    #[pyo3(get)]
    omega_r: Py<PyArray2<f64>>,
    /// Clipped, (M, R).
    #[pyo3(get)]
    saturated: Py<PyArray2<bool>>,
    estimate_names: Vec<String>,
    /// The reference position, (M, R, 3), or None.
    #[pyo3(get)]
    reference: Option<Py<PyArray3<f64>>>,
    /// Each run's scores (None: built without them).
    metrics: Vec<Option<MetricsSummary>>,
}

#[pymethods]
impl PyBatchResult {
    #[new]
    #[pyo3(signature = (*, t, k, x, u, estimates, omega_r, saturated, estimate_names = None, reference = None, metrics = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        t: Bound<'_, PyArray1<f64>>,
        k: Bound<'_, PyArray1<i64>>,
        x: Bound<'_, PyArray3<f64>>,
        u: Bound<'_, PyArray3<f64>>,
        estimates: Bound<'_, PyArray3<f64>>,
        omega_r: Bound<'_, PyArray2<f64>>,
        saturated: Bound<'_, PyArray2<bool>>,
        estimate_names: Option<Vec<String>>,
        reference: Option<Bound<'_, PyArray3<f64>>>,
        metrics: Option<Vec<Bound<'_, PyAny>>>,
    ) -> PyResult<Self> {
        let r = t.len();
        let m = x.shape().first().copied().unwrap_or(0);
        let names = names_arg(estimate_names);
        expect_shape("k", k.shape(), &[r])?;
        expect_shape("x", x.shape(), &[m, r, NX])?;
        expect_shape("u", u.shape(), &[m, r, NU])?;
        expect_shape("estimates", estimates.shape(), &[m, r, names.len()])?;
        expect_shape("omega_r", omega_r.shape(), &[m, r])?;
        expect_shape("saturated", saturated.shape(), &[m, r])?;
        if let Some(rf) = &reference {
            expect_shape("reference", rf.shape(), &[m, r, NR])?;
        }
        let metrics = match metrics {
            None => vec![None; m],
            Some(list) if list.len() == m => list
                .iter()
                .enumerate()
                .map(|(i, d)| metrics_arg(Some(d), &format!("metrics[{i}]")))
                .collect::<PyResult<Vec<_>>>()?,
            Some(list) => {
                return Err(value_error(format!("metrics must have {m} dicts (one per run), got {}", list.len())))
            }
        };
        Ok(Self {
            t: t.unbind(),
            k: k.unbind(),
            x: x.unbind(),
            u: u.unbind(),
            estimates: estimates.unbind(),
            omega_r: omega_r.unbind(),
            saturated: saturated.unbind(),
            estimate_names: names,
            reference: reference.map(Bound::unbind),
            metrics,
        })
    }

    /// Each run's scores, a list of M new dicts (as `SimulationResult.metrics`).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.metrics
            .iter()
            .map(|m| match m {
                Some(m) => crate::metrics::to_dict(py, m),
                None => Ok(PyDict::new(py)),
            })
            .collect()
    }

    /// M, the number of runs.
    fn __len__(&self, py: Python<'_>) -> usize {
        self.x.bind(py).shape().first().copied().unwrap_or(0)
    }

    /// The names of the `estimates` columns.
    #[getter]
    fn estimate_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.estimate_names)
    }

    /// Run `i` (negative counts from the end) as a `SimulationResult` (copies).
    fn __getitem__(&self, py: Python<'_>, i: isize) -> PyResult<PySimulationResult> {
        let m = self.__len__(py);
        let idx = if i < 0 { i.checked_add_unsigned(m) } else { Some(i) };
        let idx = idx
            .and_then(|i| usize::try_from(i).ok())
            .filter(|&i| i < m)
            .ok_or_else(|| pyo3::exceptions::PyIndexError::new_err(format!("run {i} out of range for {m} runs")))?;
        let ro = |e: numpy::BorrowError| value_error(e.to_string());
        let x = self.x.bind(py).try_readonly().map_err(ro)?;
        let u = self.u.bind(py).try_readonly().map_err(ro)?;
        let e = self.estimates.bind(py).try_readonly().map_err(ro)?;
        let w = self.omega_r.bind(py).try_readonly().map_err(ro)?;
        let s = self.saturated.bind(py).try_readonly().map_err(ro)?;
        let t = self.t.bind(py).try_readonly().map_err(ro)?;
        let k = self.k.bind(py).try_readonly().map_err(ro)?;
        let reference = match &self.reference {
            Some(rf) => {
                let rf = rf.bind(py).try_readonly().map_err(ro)?;
                Some(rf.as_array().index_axis(Axis(0), idx).to_owned().into_pyarray(py).unbind())
            }
            None => None,
        };
        Ok(PySimulationResult {
            t: t.as_array().to_owned().into_pyarray(py).unbind(),
            k: k.as_array().to_owned().into_pyarray(py).unbind(),
            x: x.as_array().index_axis(Axis(0), idx).to_owned().into_pyarray(py).unbind(),
            u: u.as_array().index_axis(Axis(0), idx).to_owned().into_pyarray(py).unbind(),
            estimates: e.as_array().index_axis(Axis(0), idx).to_owned().into_pyarray(py).unbind(),
            omega_r: w.as_array().index_axis(Axis(0), idx).to_owned().into_pyarray(py).unbind(),
            saturated: s.as_array().index_axis(Axis(0), idx).to_owned().into_pyarray(py).unbind(),
            estimate_names: self.estimate_names.clone(),
            reference,
            metrics: self.metrics.get(idx).copied().flatten(),
            stopped: None,
        })
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = PyDict::new(py);
        d.set_item("t", &self.t)?;
        d.set_item("k", &self.k)?;
        d.set_item("x", &self.x)?;
        d.set_item("u", &self.u)?;
        d.set_item("estimates", &self.estimates)?;
        d.set_item("omega_r", &self.omega_r)?;
        d.set_item("saturated", &self.saturated)?;
        d.set_item("estimate_names", self.estimate_names.clone())?;
        d.set_item("reference", &self.reference)?;
        d.set_item("metrics", self.metrics(py)?)?;
        Ok((PyTuple::empty(py), d))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let m = self.__len__(py);
        let t = self.t.bind(py);
        let r = t.len();
        let ne = self.estimate_names.len();
        let end = r.checked_sub(1).and_then(|i| t.get_owned(i)).map_or("?".into(), py_float);
        let reference = if self.reference.is_some() { format!(", reference: ({m}, {r}, 3)") } else { String::new() };
        format!(
            "BatchResult(runs={m}, rows={r}, t=0.0..{end} s, x: ({m}, {r}, 12), u: ({m}, {r}, 4), \
             estimates: ({m}, {r}, {ne}){reference})"
        )
    }
}
