//! A run's scores (the core's `MetricsSummary`) as a Python dict and back,
//! through its serde derive (pythonize).
//!
//! Every key is the core's field name, in SI units (m, rad, s): floats,
//! the counts as int, `overshoot_percent` and `last_window_mean` as
//! 3-tuples (x, y, z), `estimate_excursion_index` an int or None, `reference_lag` a float or None,
//! `finite` a bool. NaN stays NaN (`peak_rotor_fraction` without Ωmax).
//! The names, units and kinds are the core's table
//! (`MetricsSummary::FIELDS`), exposed as `safb.METRIC_FIELDS`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::{MetricKind, MetricsSummary};

use crate::errors::{type_error, value_error};

/// `m` as a new dict (see the module's documentation).
pub fn to_dict<'py>(py: Python<'py>, m: &MetricsSummary) -> PyResult<Bound<'py, PyDict>> {
    crate::types::to_dict(py, m)
}

/// The scores that must stay finite, each component under its field's
/// name, in the core's order (`MetricsSummary::scores`).
#[must_use]
pub fn scores(m: &MetricsSummary) -> Vec<(&'static str, f64)> {
    m.scores().to_vec()
}

/// `MetricKind` as the word `safb.METRIC_FIELDS` spells it.
fn kind_name(kind: MetricKind) -> &'static str {
    match kind {
        MetricKind::Score => "score",
        MetricKind::MaybeNan => "maybe_nan",
        MetricKind::Optional => "optional",
        MetricKind::Xyz => "xyz",
        MetricKind::Count => "count",
        MetricKind::Index => "index",
        MetricKind::Flag => "flag",
        _ => "other",
    }
}

/// The core's table as a tuple of `(name, unit, kind)` tuples (`safb.METRIC_FIELDS`).
pub fn fields(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    let rows = MetricsSummary::FIELDS
        .iter()
        .map(|f| PyTuple::new(py, [f.name, f.unit, kind_name(f.kind)]))
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, rows)
}

/// A metrics dict (as [`to_dict`] makes it: every key, no other) back
/// as the core's summary. `TypeError` for a non-dict or a wrong value
/// type, `ValueError` for a missing or unknown key.
pub fn from_dict(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<MetricsSummary> {
    let d = obj.cast::<PyDict>().map_err(|_| type_error(format!("{what} must be a dict of a run's metrics")))?;
    let names = || MetricsSummary::FIELDS.map(|f| f.name);
    for key in d.keys() {
        let k: String = key.extract().map_err(|_| type_error(format!("{what}: keys must be str")))?;
        if !names().contains(&k.as_str()) {
            return Err(value_error(format!("{what}: unknown metric {k:?}; metrics: {}", names().join(", "))));
        }
    }
    if let Some(key) = names().into_iter().find(|k| !d.contains(k).unwrap_or(false)) {
        return Err(value_error(format!("{what}: missing metric {key:?}")));
    }
    // pythonize reads a bool as any object's truth: a flag must be a bool.
    for f in MetricsSummary::FIELDS.iter().filter(|f| f.kind == MetricKind::Flag) {
        if !d.get_item(f.name)?.is_some_and(|v| v.is_instance_of::<pyo3::types::PyBool>()) {
            return Err(type_error(format!("{what}: metric {:?} has the wrong type (not a bool)", f.name)));
        }
    }
    serde_path_to_error::deserialize(&mut pythonize::Depythonizer::from_object(d.as_any())).map_err(|e| {
        type_error(format!("{what}: metric {:?} has the wrong type ({})", e.path().to_string(), e.inner()))
    })
}
