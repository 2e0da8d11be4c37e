//! A run's scores (the core's `MetricsSummary`) as a Python dict and back.
//!
//! Every key is the core's field name, in SI units (m, rad, s): floats,
//! the counts as int, `overshoot_percent` and `last_window_mean` as
//! 3-tuples (x, y, z), `estimate_excursion_index` an int or None, `reference_lag` a float or None,
//! `finite` a bool. NaN stays NaN (`peak_rotor_fraction` without Ωmax).
//!
//! The names, units and kinds are the core's table
//! (`MetricsSummary::FIELDS`), exposed as `safb.METRIC_FIELDS`. The field
//! accessors are listed in `metrics_fields!` (a macro needs the
//! identifiers), checked at compile time against that table;
//! [`NAMES`], [`to_dict`], [`from_dict`] and [`scores`] are made from that
//! list.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::{MetricKind, MetricsSummary};

use crate::errors::{type_error, value_error};

/// The fields of `MetricsSummary` in the core's order, each with its kind:
/// `score` a float that must stay finite, `xyz` three of them (a tuple in
/// Python), `value` anything else (a count, an index, a flag, or
/// `peak_rotor_fraction`, NaN by definition without a rotor limit).
macro_rules! metrics_fields {
    ($($field:ident: $kind:ident),* $(,)?) => {
        /// The keys of a metrics dict, in the core's order.
        pub const NAMES: &[&str] = &[$(stringify!($field)),*];

        // The list is the core's table, name for name and kind for kind.
        const _: () = assert!(same_as_core(NAMES, &[$(metrics_fields!(@kind $kind)),*]));

        /// `m` as a new dict (see the module's documentation).
        pub fn to_dict<'py>(py: Python<'py>, m: &MetricsSummary) -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            $(metrics_fields!(@set $kind, d, py, stringify!($field), m.$field);)*
            Ok(d)
        }

        /// The summary of a dict that has every key (checked by the caller).
        fn summary(d: &Bound<'_, PyDict>, what: &str) -> PyResult<MetricsSummary> {
            Ok(MetricsSummary { $($field: get(d, stringify!($field), what)?,)* })
        }

        /// The scores that must stay finite, each component under its
        /// field's name, in the core's order.
        #[must_use]
        pub fn scores(m: &MetricsSummary) -> Vec<(&'static str, f64)> {
            let mut scores = Vec::with_capacity(NAMES.len() + 4);
            $(metrics_fields!(@score $kind, scores, stringify!($field), m.$field);)*
            scores
        }
    };
    (@set xyz, $d:ident, $py:ident, $name:expr, $value:expr) => {
        $d.set_item($name, PyTuple::new($py, $value)?)?
    };
    (@set $kind:ident, $d:ident, $py:ident, $name:expr, $value:expr) => {
        $d.set_item($name, $value)?
    };
    (@score score, $scores:ident, $name:expr, $value:expr) => {
        $scores.push(($name, $value))
    };
    (@score xyz, $scores:ident, $name:expr, $value:expr) => {
        $scores.extend($value.map(|v| ($name, v)))
    };
    (@score value, $scores:ident, $name:expr, $value:expr) => {};
    (@kind score) => { Shape::Score };
    (@kind xyz) => { Shape::Xyz };
    (@kind value) => { Shape::Value };
}

/// How the macro converts a field: what `MetricKind` it must be.
#[derive(Clone, Copy)]
enum Shape {
    Score,
    Xyz,
    Value,
}

/// `names` and `shapes` are the core's `MetricsSummary::FIELDS`, in order.
const fn same_as_core(names: &[&str], shapes: &[Shape]) -> bool {
    let (mut names, mut shapes, mut core) = (names, shapes, MetricsSummary::FIELDS.as_slice());
    loop {
        match (names.split_first(), shapes.split_first(), core.split_first()) {
            (Some((name, names_rest)), Some((shape, shapes_rest)), Some((field, core_rest))) => {
                let shape_ok = matches!(
                    (shape, field.kind),
                    (Shape::Score, MetricKind::Score)
                        | (Shape::Xyz, MetricKind::Xyz)
                        | (
                            Shape::Value,
                            MetricKind::MaybeNan
                                | MetricKind::Optional
                                | MetricKind::Count
                                | MetricKind::Index
                                | MetricKind::Flag
                        )
                );
                if !shape_ok || !same_str(name, field.name) {
                    return false;
                }
                (names, shapes, core) = (names_rest, shapes_rest, core_rest);
            }
            (None, None, None) => return true,
            _ => return false,
        }
    }
}

/// `a == b`, in a `const`.
const fn same_str(a: &str, b: &str) -> bool {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.split_first(), b.split_first()) {
            (Some((x, a_rest)), Some((y, b_rest))) => {
                if *x != *y {
                    return false;
                }
                (a, b) = (a_rest, b_rest);
            }
            (None, None) => return true,
            _ => return false,
        }
    }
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

metrics_fields! {
    ticks: value,
    position_rms: score,
    position_rms_late: score,
    position_max: score,
    attitude_rms: score,
    attitude_max: score,
    yaw_rms: score,
    yaw_max: score,
    settling_time_fraction: score,
    settling_time_band: score,
    overshoot_percent: xyz,
    last_window_mean: xyz,
    effort: score,
    attitude_effort: score,
    saturated_fraction: score,
    saturated_ticks: value,
    peak_rotor_fraction: value,
    max_tilt: score,
    min_altitude: score,
    estimate_excursion: score,
    estimate_excursion_index: value,
    bound_hits: value,
    finite: value,
    position_max_late: score,
    position_mean_late: score,
    angle_max_late: score,
    reference_lag: value,
}

/// `d[key]` as a `T`: `ValueError` when missing, `TypeError` when of the wrong type.
fn get<'py, T: for<'a> FromPyObject<'a, 'py>>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<T> {
    let v = d.get_item(key)?.ok_or_else(|| value_error(format!("{what}: missing metric {key:?}")))?;
    v.extract::<T>().map_err(|_| type_error(format!("{what}: metric {key:?} has the wrong type")))
}

/// A metrics dict (as [`to_dict`] makes it: every key, no other) back
/// as the core's summary. `TypeError` for a non-dict or a wrong value
/// type, `ValueError` for a missing or unknown key.
pub fn from_dict(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<MetricsSummary> {
    let d = obj.cast::<PyDict>().map_err(|_| type_error(format!("{what} must be a dict of a run's metrics")))?;
    for key in d.keys() {
        let k: String = key.extract().map_err(|_| type_error(format!("{what}: keys must be str")))?;
        if !NAMES.contains(&k.as_str()) {
            return Err(value_error(format!("{what}: unknown metric {k:?}; metrics: {}", NAMES.join(", "))));
        }
    }
    summary(d, what)
}
