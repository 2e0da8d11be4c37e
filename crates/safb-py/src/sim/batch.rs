//! `simulate_batch`: M runs in parallel on rayon, their arguments
//! broadcast to M, the calling thread watching for interrupts.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use safb_core::{MetricsSummary, Scenario, State};

use super::buffers::Buffers;
use super::layout::{check_recording, Columns, Layout};
use super::results::{self, fields};
use super::run::{check_signals, record_run, run_error, Run, Stopped};
use super::sink::SliceSink;
use super::{NS, NU, NX};
use crate::convert::{capped_vec, check_cap, matrix, Int};
use crate::errors::{config_error, interrupted, runtime_error, type_error, value_error, CoreResultExt};
use crate::scenario::PyScenario;
use crate::types::{py_float, PyParams};

/// The most runs one batch takes (2²⁰): more are refused before anything
/// per run is built (each run's closed loop takes a few KiB even unrecorded).
pub const MAX_BATCH_RUNS: usize = 1 << 20;

/// How many batch threads per core `threads=` may ask for.
const THREADS_PER_CORE: usize = 4;

/// M runs in parallel, recorded: the fields of a `BatchResult` as a dict,
/// with `metrics` (one dict per run). `safb.simulate_batch` wraps it and
/// documents `scenarios`, `initial_states`, `params`, `every`, `threads`,
/// `record` and `max_values`.
#[pyfunction]
#[pyo3(name = "_simulate_batch")]
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    scenarios: &Bound<'_, PyAny>,
    initial_states: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
    every: Int,
    threads: Option<Int>,
    record: bool,
    max_values: Int,
) -> PyResult<Bound<'py, PyDict>> {
    let runs = batch_scenarios(scenarios, initial_states, params)?;
    let first = runs.first().ok_or_else(|| value_error("simulate_batch needs at least one run"))?;
    let steps = first.steps().py()?;
    let dt = first.dt;
    let law = first.controller.law;
    let mut sims = capped_vec(runs.len(), "the number of runs", "MAX_BATCH_RUNS", MAX_BATCH_RUNS)?;
    for (i, s) in runs.iter().enumerate() {
        sims.push(Run::new(s).map_err(|e| config_error(format!("run {i}: {e}")))?);
        if s.steps().py()? != steps || s.dt != dt {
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
            let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
            let cap = THREADS_PER_CORE * cores;
            if n > cap {
                return Err(value_error(format!(
                    "threads is {n}: at most {cap} ({THREADS_PER_CORE} × the {cores} cores), or None for all cores"
                )));
            }
            Some(rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(|e| runtime_error(e.to_string()))?)
        }
    };
    let layout = Layout::new(steps, &every)?;
    // Without recording, every block has 0 rows: only the scores are kept.
    let r = if record { layout.rows } else { 0 };
    let m = runs.len();
    let (ne, nr, (nq, nw), na) = (columns.ne(), columns.nr(), columns.nb(), columns.na());
    check_recording(m, r, &columns, &max_values)?;
    let mut b = Buffers::zeroed(m, r, &columns)?;
    let outcome = {
        let Buffers { t, x, u, estimates, reference, quaternion, body_rates, attitude_setpoint, omega_r, saturation } =
            &mut b;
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
            .zip(per_run(quaternion, m, r * nq).into_iter().zip(per_run(body_rates, m, r * nw)))
            .zip(per_run(attitude_setpoint, m, r * na))
            .zip(per_run(omega_r, m, r))
            .zip(per_run(saturation, m, r * NS))
            .map(|((((((((s, x), u), e), rf), (q, br)), a), w), sat)| {
                (s, SliceSink::new(t0.take().unwrap_or_default(), x, u, e, rf, [q, br], a, w, sat, &columns))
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
                        if let Err(e) = check_signals() {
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
    let results = results.map_err(|_| runtime_error("a batch worker failed"))?;
    let mut metrics = Vec::with_capacity(results.len());
    let mut was_interrupted = false;
    for (i, res) in results.into_iter().enumerate() {
        match res {
            Ok(m) => metrics.push(m),
            Err(Stopped::Failed(e)) if !was_interrupted && raised.is_none() => {
                return Err(run_error(&format!("run {i}: "), &e))
            }
            // Interrupted, or failed after an interrupt (the interrupt is what the caller sees).
            Err(Stopped::Interrupted | Stopped::Failed(_)) => was_interrupted = true,
        }
    }
    if was_interrupted || raised.is_some() {
        return Err(interrupted(raised));
    }
    let ticks = if record { layout.ticks() } else { Vec::new() };
    let d = fields(py, b, columns, Some(m), r, ticks)?;
    let metrics = metrics.iter().map(|m| results::metrics(py, Some(m))).collect::<PyResult<Vec<_>>>()?;
    d.set_item("metrics", metrics)?;
    Ok(d)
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

/// The M scenarios of a batch: `scenarios` broadcast to the length of
/// `initial_states` and `params`, each laid over its run.
fn batch_scenarios(
    scenarios: &Bound<'_, PyAny>,
    initial_states: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<Scenario<f64>>> {
    // The cap before anything is copied: a long list of one Scenario would become that many clones.
    for (arg, name) in [(Some(scenarios), "scenarios"), (initial_states, "initial_states"), (params, "params")] {
        if let Some(n) = arg.filter(|a| a.cast::<PyScenario>().is_err()).and_then(|a| a.len().ok()) {
            check_cap(n, &format!("len({name})"), "MAX_BATCH_RUNS", MAX_BATCH_RUNS)?;
        }
    }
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
    let mut out = capped_vec(m, "the number of runs", "MAX_BATCH_RUNS", MAX_BATCH_RUNS)?;
    for i in 0..m {
        out.push({
            let mut s = base.get(i).or(base.first()).cloned().ok_or_else(|| value_error("no scenario"))?;
            if let Some(x) = states.as_ref().and_then(|v| v.get(i)) {
                s.initial_state = State::from_paper_array(*x);
            }
            if let Some(p) = params.as_ref().and_then(|v| v.get(i)) {
                s.params = p.inner;
            }
            s
        });
    }
    Ok(out)
}
