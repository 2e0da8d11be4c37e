//! A recording as the dict `safb._results` makes `SimulationResult` and
//! `BatchResult` from: the arrays by field name, the scores, the stop.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use safb_core::MetricsSummary;

use super::buffers::Buffers;
use super::layout::Columns;
use super::{NA, NQ, NR, NS, NU, NW, NX};
use crate::errors::value_error;

/// `values` as a new array of `shape`.
fn block<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    values: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    Ok(ArrayD::from_shape_vec(IxDyn(shape), values).map_err(|e| value_error(e.to_string()))?.into_pyarray(py))
}

/// The arrays of `rows` recorded rows of one run (`runs` None: (R, ·)) or
/// of M runs stacked ((M, R, ·)), `t` and `k` (R,); `reference`,
/// `quaternion`, `body_rates` and `attitude_setpoint` None when not
/// recorded; `estimate_names` a tuple.
pub(super) fn fields<'py>(
    py: Python<'py>,
    b: Buffers,
    columns: Columns,
    runs: Option<usize>,
    rows: usize,
    ticks: Vec<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = |width: Option<usize>| -> Vec<usize> { runs.into_iter().chain([rows]).chain(width).collect() };
    let d = PyDict::new(py);
    d.set_item("t", b.t.into_pyarray(py))?;
    d.set_item("k", ticks.into_pyarray(py))?;
    d.set_item("x", block(py, &shape(Some(NX)), b.x)?)?;
    d.set_item("u", block(py, &shape(Some(NU)), b.u)?)?;
    d.set_item("estimates", block(py, &shape(Some(columns.ne())), b.estimates)?)?;
    d.set_item("omega_r", block(py, &shape(None), b.omega_r)?)?;
    let saturated = b.saturation.chunks_exact(NS).map(|row| row.contains(&true)).collect();
    d.set_item("saturated", block(py, &shape(None), saturated)?)?;
    d.set_item("saturation", block(py, &shape(Some(NS)), b.saturation)?)?;
    d.set_item("estimate_names", pyo3::types::PyTuple::new(py, &columns.names)?)?;
    let optional = |recorded: bool, width: usize, values: Vec<f64>| -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        recorded.then(|| block(py, &shape(Some(width)), values)).transpose()
    };
    d.set_item("reference", optional(columns.reference, NR, b.reference)?)?;
    d.set_item("quaternion", optional(columns.body, NQ, b.quaternion)?)?;
    d.set_item("body_rates", optional(columns.body, NW, b.body_rates)?)?;
    d.set_item("attitude_setpoint", optional(columns.attitude_setpoint, NA, b.attitude_setpoint)?)?;
    Ok(d)
}

/// A run's scores as a dict (empty without them).
pub(super) fn metrics<'py>(py: Python<'py>, m: Option<&MetricsSummary>) -> PyResult<Bound<'py, PyDict>> {
    m.map_or_else(|| Ok(PyDict::new(py)), |m| crate::metrics::to_dict(py, m))
}
