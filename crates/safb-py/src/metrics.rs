//! A run's scores (the core's `MetricsSummary`) as a Python dict and back.
//!
//! Every key is the core's field name, in SI units (m, rad, s): floats,
//! the counts as int, `overshoot_percent` and `last_window_mean` as
//! 3-tuples (x, y, z), `estimate_excursion_index` an int or None,
//! `finite` a bool. NaN stays NaN (`peak_rotor_fraction` without Ωmax).

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::MetricsSummary;

use crate::errors::{type_error, value_error};

/// The keys of a metrics dict, in the core's order.
pub const NAMES: [&str; 26] = [
    "ticks",
    "position_rms",
    "position_rms_late",
    "position_max",
    "attitude_rms",
    "attitude_max",
    "yaw_rms",
    "yaw_max",
    "settling_time_fraction",
    "settling_time_band",
    "overshoot_percent",
    "last_window_mean",
    "effort",
    "attitude_effort",
    "saturated_fraction",
    "saturated_ticks",
    "peak_rotor_fraction",
    "max_tilt",
    "min_altitude",
    "estimate_excursion",
    "estimate_excursion_index",
    "bound_hits",
    "finite",
    "position_max_late",
    "position_mean_late",
    "angle_max_late",
];

/// `m` as a new dict (see the module's documentation).
pub fn to_dict<'py>(py: Python<'py>, m: &MetricsSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ticks", m.ticks)?;
    d.set_item("position_rms", m.position_rms)?;
    d.set_item("position_rms_late", m.position_rms_late)?;
    d.set_item("position_max", m.position_max)?;
    d.set_item("attitude_rms", m.attitude_rms)?;
    d.set_item("attitude_max", m.attitude_max)?;
    d.set_item("yaw_rms", m.yaw_rms)?;
    d.set_item("yaw_max", m.yaw_max)?;
    d.set_item("settling_time_fraction", m.settling_time_fraction)?;
    d.set_item("settling_time_band", m.settling_time_band)?;
    d.set_item("overshoot_percent", PyTuple::new(py, m.overshoot_percent)?)?;
    d.set_item("last_window_mean", PyTuple::new(py, m.last_window_mean)?)?;
    d.set_item("effort", m.effort)?;
    d.set_item("attitude_effort", m.attitude_effort)?;
    d.set_item("saturated_fraction", m.saturated_fraction)?;
    d.set_item("saturated_ticks", m.saturated_ticks)?;
    d.set_item("peak_rotor_fraction", m.peak_rotor_fraction)?;
    d.set_item("max_tilt", m.max_tilt)?;
    d.set_item("min_altitude", m.min_altitude)?;
    d.set_item("estimate_excursion", m.estimate_excursion)?;
    d.set_item("estimate_excursion_index", m.estimate_excursion_index)?;
    d.set_item("bound_hits", m.bound_hits)?;
    d.set_item("finite", m.finite)?;
    d.set_item("position_max_late", m.position_max_late)?;
    d.set_item("position_mean_late", m.position_mean_late)?;
    d.set_item("angle_max_late", m.angle_max_late)?;
    Ok(d)
}

/// A metrics dict (as [`to_dict`] makes it: every key, no other) back
/// as the core's summary. `TypeError` for a non-dict or a wrong value
/// type, `ValueError` for a missing or unknown key.
pub fn from_dict(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<MetricsSummary> {
    fn get<'py, T: for<'a> FromPyObject<'a, 'py>>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<T> {
        let v = d.get_item(key)?.ok_or_else(|| value_error(format!("{what}: missing metric {key:?}")))?;
        v.extract::<T>().map_err(|_| type_error(format!("{what}: metric {key:?} has the wrong type")))
    }
    let d = obj.cast::<PyDict>().map_err(|_| type_error(format!("{what} must be a dict of a run's metrics")))?;
    for key in d.keys() {
        let k: String = key.extract().map_err(|_| type_error(format!("{what}: keys must be str")))?;
        if !NAMES.contains(&k.as_str()) {
            return Err(value_error(format!("{what}: unknown metric {k:?}; metrics: {}", NAMES.join(", "))));
        }
    }
    let m = MetricsSummary {
        ticks: get(d, "ticks", what)?,
        position_rms: get(d, "position_rms", what)?,
        position_rms_late: get(d, "position_rms_late", what)?,
        position_max: get(d, "position_max", what)?,
        attitude_rms: get(d, "attitude_rms", what)?,
        attitude_max: get(d, "attitude_max", what)?,
        yaw_rms: get(d, "yaw_rms", what)?,
        yaw_max: get(d, "yaw_max", what)?,
        settling_time_fraction: get(d, "settling_time_fraction", what)?,
        settling_time_band: get(d, "settling_time_band", what)?,
        overshoot_percent: get(d, "overshoot_percent", what)?,
        last_window_mean: get(d, "last_window_mean", what)?,
        effort: get(d, "effort", what)?,
        attitude_effort: get(d, "attitude_effort", what)?,
        saturated_fraction: get(d, "saturated_fraction", what)?,
        saturated_ticks: get(d, "saturated_ticks", what)?,
        peak_rotor_fraction: get(d, "peak_rotor_fraction", what)?,
        max_tilt: get(d, "max_tilt", what)?,
        min_altitude: get(d, "min_altitude", what)?,
        estimate_excursion: get(d, "estimate_excursion", what)?,
        estimate_excursion_index: get(d, "estimate_excursion_index", what)?,
        bound_hits: get(d, "bound_hits", what)?,
        finite: get(d, "finite", what)?,
        position_max_late: get(d, "position_max_late", what)?,
        position_mean_late: get(d, "position_mean_late", what)?,
        angle_max_late: get(d, "angle_max_late", what)?,
    };
    Ok(m)
}
