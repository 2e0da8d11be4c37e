//! A run described (`Scenario`), the paper's nine (`PaperFigure`), and
//! scenario files in TOML or JSON, read through the core's serde derives.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::{Estimates, PaperFigure, Params, Scenario};
use serde_json::{Map, Value};

use crate::convert::{array1, state, vector, Int};
use crate::errors::{config_error, type_error, value_error, CoreResultExt};
use crate::types::{py_float, py_list, PyGains, PyParams, PySetpoint, PyState};

/// Everything a closed-loop run needs: parameters (with the rotor limit
/// `params.max_rotor_speed`), gains, initial state, set-points, initial
/// estimates (None: the true values of `params`), duration [s] and dt [s].
/// Validated on construction.
#[pyclass(name = "Scenario", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    /// Validated: `closed_loop()` succeeds.
    pub inner: Scenario<f64>,
}

impl PyScenario {
    /// Validates (the whole closed loop is built once) and wraps.
    pub fn new_checked(inner: Scenario<f64>) -> PyResult<Self> {
        inner.closed_loop().py()?;
        Ok(Self { inner })
    }

    /// N, the number of ticks (validated on construction).
    pub fn steps(&self) -> PyResult<usize> {
        self.inner.steps().py()
    }
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (
        *,
        params = None,
        gains = None,
        initial_state = None,
        setpoint = None,
        initial_estimates = None,
        duration = 10.0,
        dt = 1e-3,
    ))]
    fn new(
        params: Option<PyParams>,
        gains: Option<PyGains>,
        initial_state: Option<&Bound<'_, PyAny>>,
        setpoint: Option<PySetpoint>,
        initial_estimates: Option<&Bound<'_, PyAny>>,
        duration: f64,
        dt: f64,
    ) -> PyResult<Self> {
        let d = Scenario::<f64>::default();
        Self::new_checked(Scenario {
            params: params.map_or(d.params, |p| p.inner),
            gains: gains.map_or(d.gains, |g| g.inner),
            initial_state: match initial_state {
                Some(x) => state(x, "initial_state")?,
                None => d.initial_state,
            },
            setpoint: setpoint.map_or(d.setpoint, |s| s.inner),
            initial_estimates: match initial_estimates {
                Some(e) => Some(Estimates { phi: vector::<10>(e, "initial_estimates")? }),
                None => None,
            },
            duration,
            dt,
        })
    }

    /// The scenario of the paper's figure 2…10 (MODEL.md §5).
    #[staticmethod]
    fn paper(figure: Int) -> PyResult<Self> {
        figure
            .value()
            .and_then(|f| u8::try_from(f).ok())
            .and_then(Scenario::paper)
            .map(|inner| Self { inner })
            .ok_or_else(|| value_error(format!("the paper has figures 2 to 10, not {figure}")))
    }

    /// A scenario from TOML text (unknown keys are refused, every key optional).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Self::new_checked(from_toml(text).map_err(config_error)?)
    }

    /// A scenario from JSON text (unknown keys are refused, every key optional).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Self::new_checked(from_json(text).map_err(config_error)?)
    }

    /// A scenario from a `.toml` or `.json` file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", path.display())))?;
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let parsed = match ext.as_deref() {
            Some("toml") => from_toml(&text),
            Some("json") => from_json(&text),
            _ => return Err(value_error(format!("{}: a scenario file must end in .toml or .json", path.display()))),
        };
        let scenario = parsed.map_err(|e| config_error(format!("{}: {e}", path.display())))?;
        scenario.closed_loop().map_err(|e| config_error(format!("{}: {e}", path.display())))?;
        Ok(Self { inner: scenario })
    }

    /// The scenario as TOML text (`Scenario.from_toml` reads it back).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(|e| value_error(e.to_string()))
    }

    /// The scenario as JSON text (`Scenario.from_json` reads it back).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner).map_err(|e| value_error(e.to_string()))
    }

    /// A copy with the given fields replaced (same keywords as the constructor).
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = self.inner;
        if let Some(changes) = changes {
            for (key, value) in changes.iter() {
                let name: String = key.extract()?;
                match name.as_str() {
                    "params" => s.params = value.extract::<PyParams>()?.inner,
                    "gains" => s.gains = value.extract::<PyGains>()?.inner,
                    "initial_state" => s.initial_state = state(&value, "initial_state")?,
                    "setpoint" => s.setpoint = value.extract::<PySetpoint>()?.inner,
                    "initial_estimates" => {
                        s.initial_estimates = if value.is_none() {
                            None
                        } else {
                            Some(Estimates { phi: vector::<10>(&value, "initial_estimates")? })
                        }
                    }
                    "duration" => s.duration = value.extract()?,
                    "dt" => s.dt = value.extract()?,
                    _ => {
                        return Err(type_error(format!(
                            "Scenario has no field {name:?}; fields: params, gains, initial_state, setpoint, \
                             initial_estimates, duration, dt"
                        )))
                    }
                }
            }
        }
        Self::new_checked(s)
    }

    /// The plant's parameters (`params.max_rotor_speed` is the rotor limit).
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { inner: self.inner.params }
    }
    /// The controller's gains.
    #[getter]
    fn gains(&self) -> PyGains {
        PyGains { inner: self.inner.gains }
    }
    /// x_0.
    #[getter]
    fn initial_state(&self) -> PyState {
        PyState { inner: self.inner.initial_state }
    }
    /// The constant set-points.
    #[getter]
    fn setpoint(&self) -> PySetpoint {
        PySetpoint { inner: self.inner.setpoint }
    }
    /// φ̂_0 as given, or None for the true values of `params`.
    #[getter]
    fn initial_estimates<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.initial_estimates.map(|e| array1(py, &e.phi))
    }
    /// T [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
    /// dt [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }
    /// N = round(T/dt), the number of ticks; a run records N + 1 rows.
    #[getter]
    #[pyo3(name = "steps")]
    fn py_steps(&self) -> PyResult<usize> {
        self.steps()
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = PyDict::new(py);
        d.set_item("params", self.params())?;
        d.set_item("gains", self.gains())?;
        d.set_item("initial_state", self.initial_state())?;
        d.set_item("setpoint", self.setpoint())?;
        d.set_item("initial_estimates", self.inner.initial_estimates.map(|e| e.phi.to_vec()))?;
        d.set_item("duration", self.inner.duration)?;
        d.set_item("dt", self.inner.dt)?;
        Ok((PyTuple::empty(py), d))
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scenario(params={}, gains={}, initial_state={}, setpoint={}, initial_estimates={}, duration={}, dt={})",
            self.params().__repr__(),
            self.gains().__repr__(),
            self.initial_state().__repr__(),
            self.setpoint().__repr__(),
            s.initial_estimates.map_or("None".into(), |e| py_list(&e.phi)),
            py_float(s.duration),
            py_float(s.dt)
        )
    }
}

// --------------------------------------------------------------------------------------------
// Configuration files

/// Parses TOML into a scenario.
pub fn from_toml(text: &str) -> Result<Scenario<f64>, String> {
    let table: toml::Table = toml::from_str(text).map_err(|e| format!("invalid TOML: {e}"))?;
    for (key, value) in &table {
        non_finite_float(value, key)?;
    }
    let value = serde_json::to_value(&table).map_err(|e| format!("invalid TOML: {e}"))?;
    from_value(value)
}

/// TOML can spell `nan` and `inf`, JSON (the intermediate form) cannot:
/// refuse them here, by path.
fn non_finite_float(value: &toml::Value, path: &str) -> Result<(), String> {
    match value {
        toml::Value::Float(f) if !f.is_finite() => Err(format!("`{path}` is {f}: every value must be finite")),
        toml::Value::Array(items) => {
            items.iter().enumerate().try_for_each(|(i, v)| non_finite_float(v, &format!("{path}[{i}]")))
        }
        toml::Value::Table(t) => t.iter().try_for_each(|(k, v)| non_finite_float(v, &format!("{path}.{k}"))),
        _ => Ok(()),
    }
}

/// Parses JSON into a scenario.
pub fn from_json(text: &str) -> Result<Scenario<f64>, String> {
    let value: Value = serde_json::from_str(text).map_err(|e| format!("invalid JSON: {e}"))?;
    from_value(value)
}

/// Every key of `user` that `reference` (the serialized default) lacks, as
/// dotted paths, with the keys that were possible there.
fn unknown_keys(user: &Map<String, Value>, reference: &Map<String, Value>, prefix: &str, out: &mut Vec<String>) {
    for (key, value) in user {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match reference.get(key) {
            None => {
                let known: Vec<&str> = reference.keys().map(String::as_str).collect();
                out.push(format!("`{path}` (expected one of: {})", known.join(", ")));
            }
            Some(Value::Object(sub_ref)) => {
                if let Value::Object(sub_user) = value {
                    unknown_keys(sub_user, sub_ref, &path, out);
                }
            }
            Some(_) => {}
        }
    }
}

/// `user` laid over `base`, table by table.
fn merge(base: &mut Value, user: Value) {
    match (base, user) {
        (Value::Object(b), Value::Object(u)) => {
            for (key, value) in u {
                match b.get_mut(&key) {
                    Some(slot @ Value::Object(_)) if value.is_object() => merge(slot, value),
                    Some(slot) => *slot = value,
                    None => {
                        b.insert(key, value);
                    }
                }
            }
        }
        (b, u) => *b = u,
    }
}

/// A scenario from a parsed document: unknown keys refused (all of them
/// named), missing keys filled from `Scenario::default()`, then the core's
/// serde derive reads it; a type error is located to its section.
fn from_value(user: Value) -> Result<Scenario<f64>, String> {
    let Value::Object(user_map) = user else {
        return Err("a scenario must be a table (TOML) or an object (JSON)".into());
    };
    let mut merged = serde_json::to_value(Scenario::<f64>::default()).map_err(|e| e.to_string())?;
    if let Value::Object(reference) = &merged {
        let mut unknown = Vec::new();
        unknown_keys(&user_map, reference, "", &mut unknown);
        if !unknown.is_empty() {
            return Err(format!("unknown key{} {}", if unknown.len() > 1 { "s" } else { "" }, unknown.join("; ")));
        }
    }
    merge(&mut merged, Value::Object(user_map));
    serde_json::from_value::<Scenario<f64>>(merged.clone()).map_err(|e| {
        let section = locate_error(&merged);
        match section {
            Some(s) => format!("in `{s}`: {e}"),
            None => e.to_string(),
        }
    })
}

/// The first top-level section that does not read as its type.
fn locate_error(merged: &Value) -> Option<&'static str> {
    fn fails<T: serde::de::DeserializeOwned>(v: Option<&Value>) -> bool {
        v.is_some_and(|v| serde_json::from_value::<T>(v.clone()).is_err())
    }
    let get = |k: &str| merged.get(k);
    if fails::<Params<f64>>(get("params")) {
        Some("params")
    } else if fails::<safb_core::Gains<f64>>(get("gains")) {
        Some("gains")
    } else if fails::<safb_core::State<f64>>(get("initial_state")) {
        Some("initial_state")
    } else if fails::<safb_core::Setpoint<f64>>(get("setpoint")) {
        Some("setpoint")
    } else if fails::<Option<Estimates<f64>>>(get("initial_estimates")) {
        Some("initial_estimates")
    } else if fails::<f64>(get("duration")) {
        Some("duration")
    } else if fails::<f64>(get("dt")) {
        Some("dt")
    } else {
        None
    }
}

// --------------------------------------------------------------------------------------------
// The paper's figures

/// One of the paper's figures 2–10: the excited channel, its initial angle
/// and the paper's claimed residual (MODEL.md §5).
#[pyclass(name = "PaperFigure", module = "safb", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyPaperFigure {
    inner: PaperFigure,
}

#[pymethods]
impl PyPaperFigure {
    #[new]
    fn new(figure: Int) -> PyResult<Self> {
        figure
            .value()
            .and_then(|f| u8::try_from(f).ok())
            .and_then(PaperFigure::get)
            .map(|inner| Self { inner })
            .ok_or_else(|| value_error(format!("the paper has figures 2 to 10, not {figure}")))
    }

    /// The figure number, 2…10.
    #[getter]
    fn figure(&self) -> u8 {
        self.inner.figure
    }
    /// The excited channel: "roll", "pitch" or "yaw".
    #[getter]
    fn channel(&self) -> &'static str {
        self.inner.channel.name()
    }
    /// The excited angle's symbol: "phi", "theta" or "psi".
    #[getter]
    fn angle_name(&self) -> &'static str {
        match self.inner.channel {
            safb_core::Channel::Roll => "phi",
            safb_core::Channel::Pitch => "theta",
            _ => "psi",
        }
    }
    /// The excited angle's column in a paper-order state (x1 → 0, x3 → 2, x5 → 4).
    #[getter]
    fn state_index(&self) -> usize {
        match self.inner.channel {
            safb_core::Channel::Roll => 0,
            safb_core::Channel::Pitch => 2,
            _ => 4,
        }
    }
    /// The initial angle [rad].
    #[getter]
    fn initial_angle(&self) -> f64 {
        self.inner.initial_angle
    }
    /// The paper's claimed residual [% of the initial angle].
    #[getter]
    fn claimed_residual_percent(&self) -> f64 {
        self.inner.claimed_residual_percent
    }

    /// The figure's scenario.
    fn scenario(&self) -> PyScenario {
        PyScenario { inner: self.inner.scenario() }
    }

    /// |excited angle of `x`| as a percentage of the initial angle.
    fn residual_percent(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(self.inner.residual_percent(&crate::convert::finite_state(x, "x")?))
    }

    fn __getnewargs__(&self) -> (u8,) {
        (self.inner.figure,)
    }

    fn __repr__(&self) -> String {
        let f = &self.inner;
        format!(
            "PaperFigure(figure={}, channel='{}', initial_angle={}, claimed_residual_percent={})",
            f.figure,
            f.channel.name(),
            py_float(f.initial_angle),
            py_float(f.claimed_residual_percent)
        )
    }
}

/// The paper's figures 2–10, in order.
#[pyfunction]
pub fn paper_figures() -> Vec<PyPaperFigure> {
    PaperFigure::ALL.iter().map(|&inner| PyPaperFigure { inner }).collect()
}
