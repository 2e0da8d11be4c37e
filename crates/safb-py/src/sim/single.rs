//! `simulate`: one scenario's run, recorded.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

use super::buffers::Buffers;
use super::layout::{check_recording, Columns, Layout};
use super::results::{Arrays, PySimulationResult, RunStop};
use super::run::{check_signals, closed_loop, record_run, run_error, Stopped};
use super::sink::SliceSink;
use super::{DEFAULT_MAX_VALUES, NA, NQ, NR, NS, NU, NW, NX};
use crate::convert::Int;
use crate::errors::{interrupted, value_error, CoreResultExt};
use crate::scenario::PyScenario;

/// An (R, W) block as a new array.
fn block2<T: numpy::Element>(
    py: Python<'_>,
    rows: usize,
    width: usize,
    values: Vec<T>,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    Ok(Array2::from_shape_vec((rows, width), values).map_err(|e| value_error(e.to_string()))?.into_pyarray(py))
}

/// Per row, whether any channel saturated, from the rows' flags (`NS` a row).
pub(super) fn saturated(saturation: &[bool]) -> Vec<bool> {
    saturation.chunks_exact(NS).map(|row| row.contains(&true)).collect()
}

/// Runs a scenario's closed loop in Rust (GIL released) and returns its
/// recorded rows.
///
/// Parameters
/// ----------
/// scenario : Scenario
///     The run: parameters, law, initial state, set-points, duration, dt.
/// every : int, default 1
///     Record ticks 0, every, 2·every, … and always the final tick N.
/// on_error : {"raise", "truncate"}, default "raise"
///     What a tick that fails (the law tumbling, the state leaving the
///     floats) does: "raise" raises `SafbError`; "truncate" returns the
///     rows recorded before it, with `result.stopped` saying where and why.
/// max_values : int, default 200000000
///     The most values the recording may hold (2·10⁸ float64s, about
///     1.6 GB); a larger recording is refused before anything is allocated.
///
/// Returns
/// -------
/// SimulationResult
///     The recorded rows, time-major: row r of `t` (R,), `x` (R, 12),
///     `u` (R, 4), `estimates` (R, E), `reference` (R, 3) or None,
///     `quaternion` (R, 4) and `body_rates` (R, 3) or None (a rigid body
///     only), `attitude_setpoint` (R, 3) or None, `omega_r` (R,) and
///     `saturated` (R,) is tick `k[r]`; every run is scored (`metrics`).
///
/// Raises
/// ------
/// SafbError
///     A tick failed, with `on_error="raise"`.
/// ValueError
///     `every` or `max_values` below 1, another `on_error`, or a recording
///     over `max_values` values.
/// MemoryError
///     The recording does not fit in memory.
/// KeyboardInterrupt
///     Ctrl-C during the run (checked every few milliseconds).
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
    let layout = Layout::new(scenario.inner.steps().py()?, &every)?;
    let sim = closed_loop(&scenario.inner)?;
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
            let stop = RunStop { tick: e.tick, time: e.time(), error: e.error.clone() };
            (e.metrics, Some(stop), rows)
        }
        Err(Stopped::Failed(e)) => return Err(run_error("", &e)),
    };
    b.truncate(r, &columns);
    let mut ticks = layout.ticks();
    ticks.truncate(r);
    let reference = if columns.reference { Some(block2(py, r, NR, b.reference)?) } else { None };
    let body =
        if columns.body { Some((block2(py, r, NQ, b.quaternion)?, block2(py, r, NW, b.body_rates)?)) } else { None };
    let attitude_setpoint =
        if columns.attitude_setpoint { Some(block2(py, r, NA, b.attitude_setpoint)?) } else { None };
    PySimulationResult::checked(
        b.t.into_pyarray(py),
        ticks.into_pyarray(py),
        block2(py, r, NX, b.x)?,
        block2(py, r, NU, b.u)?,
        block2(py, r, columns.ne(), b.estimates)?,
        b.omega_r.into_pyarray(py),
        saturated(&b.saturation).into_pyarray(py),
        columns.names,
        reference,
        body,
        attitude_setpoint,
        Some(block2(py, r, NS, b.saturation)?),
        metrics,
        stopped,
        Arrays::Fresh,
    )
}
