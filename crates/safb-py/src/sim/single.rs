//! `simulate`: one scenario's run, recorded.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::buffers::Buffers;
use super::layout::{check_recording, Columns, Layout};
use super::results::{self, fields};
use super::run::{check_signals, record_run, run_error, Run, Stopped};
use super::sink::SliceSink;
use crate::convert::Int;
use crate::errors::{interrupted, CoreResultExt};
use crate::scenario::PyScenario;

/// One run of `scenario`, recording every `every`-th tick in at most
/// `max_values` values: the fields of a `SimulationResult` as a dict, with
/// `metrics` (empty when the scores were lost) and `stopped` (None, or
/// where a run kept by `truncate` stopped: `tick`, `t`, `error`).
/// `safb.simulate` wraps it.
#[pyfunction]
#[pyo3(name = "_simulate")]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    every: Int,
    truncate: bool,
    max_values: Int,
) -> PyResult<Bound<'py, PyDict>> {
    let layout = Layout::new(scenario.inner.steps().py()?, &every)?;
    let sim = Run::new(&scenario.inner).py()?;
    let columns = Columns::of(&sim);
    check_recording(1, layout.rows, &columns, &max_values)?;
    let r = layout.rows;
    let mut b = Buffers::zeroed(1, r, &columns)?;
    let (outcome, rows, raised) = {
        let Buffers { t, x, u, estimates, reference, quaternion, body_rates, attitude_setpoint, omega_r, saturation } =
            &mut b;
        let body = [quaternion.as_mut_slice(), body_rates.as_mut_slice()];
        let mut sink =
            SliceSink::new(t, x, u, estimates, reference, body, attitude_setpoint, omega_r, saturation, &columns);
        let scenario = &scenario.inner;
        let mut raised: Option<PyErr> = None;
        let outcome = py.detach(|| {
            // Back on the interpreter for a moment, every few milliseconds.
            let mut stop = || match check_signals() {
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
            let stop = PyDict::new(py);
            stop.set_item("tick", e.tick)?;
            stop.set_item("t", e.time())?;
            stop.set_item("error", &e.error)?;
            (e.metrics, Some(stop), rows)
        }
        Err(Stopped::Failed(e)) => return Err(run_error("", &e)),
    };
    b.truncate(r, &columns);
    let mut ticks = layout.ticks();
    ticks.truncate(r);
    let d = fields(py, b, columns, None, r, ticks)?;
    d.set_item("metrics", results::metrics(py, metrics.as_ref())?)?;
    d.set_item("stopped", stopped)?;
    Ok(d)
}
