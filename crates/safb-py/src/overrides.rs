//! `Scenario.with_overrides`: values set by dotted path, through the core's
//! `Scenario::with_overrides` (what a sweep's axes change).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_json;
use crate::errors::{config_error, type_error};
use crate::scenario::PyScenario;

/// `base` with `changes` ({dotted path: value}) set, validated as a new scenario.
pub(crate) fn with_overrides(base: &PyScenario, changes: &Bound<'_, PyDict>) -> PyResult<PyScenario> {
    let mut pairs = Vec::with_capacity(changes.len());
    for (key, value) in changes.iter() {
        let path: String = key.extract().map_err(|_| type_error("a path must be a str such as \"plant.mass\""))?;
        let value = to_json(&value, &format!("`{path}`"))?;
        pairs.push((path, value));
    }
    let s = base.inner.with_overrides(&pairs).map_err(|e| config_error(e.0))?;
    let paths = || pairs.iter().map(|(p, v)| format!("`{p}` = {v}")).collect::<Vec<_>>().join(", ");
    PyScenario::new_checked(s).map_err(|e| config_error(format!("{}: {e}", paths())))
}
