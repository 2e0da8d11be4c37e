//! A run described (`Scenario`) and the paper's nine (`PaperFigure`).
//! Scenario files (TOML, JSON) are the core's (`Scenario::from_toml`, …).

use std::fmt::Write as _;
use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::{Estimates, FileError, GainRule, PaperFigure, Scenario};

use crate::convert::{array1, named, section, section_dict, state, vector, Float, Int};
use crate::errors::{config_error, type_error, value_error, CoreResultExt};
use crate::tracking::{reference_object, reference_spec, PyTrackingGains};
use crate::types::{py_float, py_list, PyGains, PyParams, PySetpoint, PyState};

/// The keywords of `Scenario(...)` and `Scenario.replace(...)`, in order,
/// each also an attribute: pickling goes through this list.
const FIELDS: [&str; 17] = [
    "params",
    "gains",
    "initial_state",
    "setpoint",
    "initial_estimates",
    "duration",
    "dt",
    "controller",
    "tracking_gains",
    "pid_gains",
    "reference",
    "plant",
    "disturbance",
    "noise",
    "metrics",
    "airframe",
    "gain_rule",
];

/// Everything a closed-loop run needs; validated on construction (the
/// whole closed loop of its law is built once), frozen, compared by
/// value, picklable. Every keyword is optional; a section given as a dict
/// is laid over its default and may be partial, in the scenario file's
/// layout.
///
/// Parameters
/// ----------
/// params : Params, optional
///     The nominal parameters: what the controller believes, and the plant
///     unless `plant` overrides (`params.max_rotor_speed` is the rotor
///     limit). Default: the paper's Table 1.
/// gains : Gains, optional
///     The paper law's gains (default `Gains()`).
/// initial_state : State or array_like of shape (12,), optional
///     x_0 (default: level, at rest, at the origin).
/// setpoint : Setpoint, optional
///     The paper law's constant set-points (default all zero).
/// initial_estimates : array_like of shape (10,), optional
///     φ̂_0 (default: the true values of `params`).
/// duration : float, default 10.0
///     T, seconds.
/// dt : float, default 1e-3
///     The control period and RK4 step, seconds.
/// controller : {"paper", "tracking", "pid"}, optional
///     The law (default "paper").
/// tracking_gains : TrackingGains or dict, optional
///     The tracking law's gains (MODEL.md §6.4).
/// pid_gains : dict, optional
///     The PID's gains (MODEL.md §7).
/// reference : safb.reference object or dict, optional
///     What the tracking law and the PID follow (default: hold the
///     initial position).
/// plant : dict, optional
///     The true vehicle where it differs from `params`: mass, arm_length,
///     inertia_x/y/z, rotor_inertia, thrust_factor, drag_factor,
///     thrust_to_weight (> 1), motor_time_constant; `model` "paper" (the
///     default) or "rigid_body" (MODEL.md §9: the vehicle of `airframe`);
///     `schedule` (start, duration, mass, inertia, thrust_coefficient,
///     moment_coefficient: the true vehicle changing in flight).
/// disturbance : dict, optional
///     External force and torque: force, torque, start_time, gust.
/// noise : dict, optional
///     Measurement noise: angle, rate, position, velocity, seed.
/// metrics : dict, optional
///     How runs are scored: settle_band_fraction, settle_band,
///     last_window, late_from.
/// airframe : dict, optional
///     The nominal airframe of a rigid-body scenario: `preset` ("paper",
///     "crazyflie", "quadx_1kg") and any field laid over it (mass,
///     inertia, rotor_inertia, rotor: four {"position", "spin"},
///     thrust_coefficient, moment_coefficient, min/max_rotor_speed,
///     motor_time_constant, rotor_drag, induced_drag, translational_lift,
///     flapping, parasitic_drag).
/// gain_rule : {"auto", "given", "airframe"}, optional
///     Where the tracking and PID gains come from: "auto" (default) takes
///     MODEL.md §9.4's rule of the airframe on a rigid body for gains left
///     at their defaults.
///
/// Raises
/// ------
/// SafbError
///     A value the core refuses (the message names it).
/// TypeError
///     An unknown keyword or field, or a value of the wrong type.
#[pyclass(name = "Scenario", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    /// Validated: `simulation()` succeeds.
    pub inner: Scenario<f64>,
}

/// A `FileError` of the core as `safb.SafbError`.
fn file_error(e: FileError) -> PyErr {
    config_error(e.0)
}

/// `value` as the pyclass `T`, else a `TypeError` naming the field and the class.
fn extract_as<T: Clone + for<'a, 'py> FromPyObject<'a, 'py>>(
    value: &Bound<'_, PyAny>,
    field: &str,
    class: &str,
) -> PyResult<T> {
    value.extract::<T>().map_err(|_| {
        let got = value.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string());
        type_error(format!("{field} must be a safb.{class}, got {got}"))
    })
}

/// Sets the field `name` of `s` from a Python value (None: the default but
/// for `duration` and `dt`).
fn apply(s: &mut Scenario<f64>, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    let d = Scenario::<f64>::default();
    let none = value.is_none();
    match name {
        "params" => s.params = if none { d.params } else { extract_as::<PyParams>(value, "params", "Params")?.inner },
        "gains" => s.gains = if none { d.gains } else { extract_as::<PyGains>(value, "gains", "Gains")?.inner },
        "initial_state" => s.initial_state = if none { d.initial_state } else { state(value, "initial_state")? },
        "setpoint" => {
            s.setpoint = if none { d.setpoint } else { extract_as::<PySetpoint>(value, "setpoint", "Setpoint")?.inner }
        }
        "initial_estimates" => {
            s.initial_estimates =
                if none { None } else { Some(Estimates { values: vector::<10>(value, "initial_estimates")? }) }
        }
        "duration" => s.duration = Float::from_any(value, "duration")?,
        "dt" => s.dt = Float::from_any(value, "dt")?,
        "controller" => s.controller.law = if none { d.controller.law } else { named(value, "controller")? },
        "tracking_gains" => {
            s.controller.tracking = if none { d.controller.tracking } else { PyTrackingGains::from_any(value)? }
        }
        "pid_gains" => s.controller.pid = section(value, d.controller.pid, "pid_gains")?,
        "metrics" => s.metrics = section(value, d.metrics, "metrics")?,
        "reference" => s.reference = if none { d.reference } else { reference_spec(value)? },
        "plant" => s.plant = section(value, d.plant, "plant")?,
        "disturbance" => s.disturbance = section(value, d.disturbance, "disturbance")?,
        "noise" => s.noise = section(value, d.noise, "noise")?,
        "airframe" => s.airframe = section(value, d.airframe, "airframe")?,
        "gain_rule" => s.controller.gain_rule = if none { GainRule::Auto } else { named(value, "gain_rule")? },
        _ => return Err(type_error(format!("Scenario has no field {name:?}; fields: {}", FIELDS.join(", ")))),
    }
    Ok(())
}

impl PyScenario {
    /// Validates (`Scenario::validate`) and wraps.
    pub fn new_checked(inner: Scenario<f64>) -> PyResult<Self> {
        inner.validate().py()?;
        Ok(Self { inner })
    }

    /// N, the number of ticks (validated on construction).
    pub fn steps(&self) -> PyResult<usize> {
        self.inner.steps().py()
    }
}

#[pymethods]
impl PyScenario {
    /// The scenario's fields, its keywords in order: the one list that
    /// pickling, ``replace``, error messages and :mod:`safb.sweep` use.
    #[classattr]
    #[pyo3(name = "FIELDS")]
    fn fields_attr(py: Python<'_>) -> PyResult<Py<pyo3::types::PyTuple>> {
        Ok(pyo3::types::PyTuple::new(py, FIELDS)?.unbind())
    }

    #[new]
    #[pyo3(
        signature = (**fields),
        text_signature = "(*, params=None, gains=None, initial_state=None, setpoint=None, initial_estimates=None, \
                          duration=10.0, dt=1e-3, controller=None, tracking_gains=None, pid_gains=None, \
                          reference=None, plant=None, disturbance=None, noise=None, metrics=None, \
                          airframe=None, gain_rule=None)"
    )]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self { inner: Scenario::default() }.replace(fields)
    }

    /// The scenario of one of the paper's figures (MODEL.md §5).
    ///
    /// Parameters
    /// ----------
    /// figure : int
    ///     2…10.
    ///
    /// Returns
    /// -------
    /// Scenario
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     Another figure number.
    #[staticmethod]
    fn paper(figure: Int) -> PyResult<Self> {
        figure
            .value()
            .and_then(|f| u8::try_from(f).ok())
            .and_then(Scenario::paper)
            .map(|inner| Self { inner })
            .ok_or_else(|| value_error(format!("the paper has figures 2 to 10, not {figure}")))
    }

    /// A scenario from TOML `text` (every key optional, unknown keys
    /// refused by dotted path); `SafbError` for a bad file.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Scenario::from_toml(text).map(|inner| Self { inner }).map_err(file_error)
    }

    /// A scenario from JSON `text` (every key optional, unknown keys
    /// refused by dotted path); `SafbError` for a bad file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Scenario::from_json(text).map(|inner| Self { inner }).map_err(file_error)
    }

    /// A scenario from a `.toml` or `.json` file at `path`: `OSError` when
    /// it cannot be read, `SafbError` for a bad file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        std::fs::metadata(&path).map_err(|e| crate::errors::os_error(&path, e))?;
        Scenario::load(&path).map(|inner| Self { inner }).map_err(file_error)
    }

    /// The scenario as TOML text (`Scenario.from_toml` reads it back).
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(|e| value_error(e.0))
    }

    /// The scenario as JSON text (`Scenario.from_json` reads it back).
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json().map_err(|e| value_error(e.0))
    }

    /// A copy with the given fields replaced.
    ///
    /// Parameters
    /// ----------
    /// **changes
    ///     The constructor's keywords; None restores a section's default.
    ///
    /// Returns
    /// -------
    /// Scenario
    ///
    /// Raises
    /// ------
    /// SafbError, TypeError
    ///     As the constructor.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = self.inner.clone();
        if let Some(changes) = changes {
            for (key, value) in changes.iter() {
                let name: String = key.extract()?;
                apply(&mut s, &name, &value)?;
            }
        }
        Self::new_checked(s)
    }

    /// The nominal parameters: what the controller believes, and the plant
    /// unless `plant` overrides (`params.max_rotor_speed` is the rotor limit).
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { inner: self.inner.params }
    }
    /// The true vehicle's parameters: `params` with `plant` laid over (its
    /// `max_rotor_speed` is the limit the rotors really have).
    #[getter]
    fn plant_params(&self) -> PyResult<PyParams> {
        Ok(PyParams { inner: self.inner.plant.params(&self.inner.params).py()? })
    }
    /// The paper law's gains.
    #[getter]
    fn gains(&self) -> PyGains {
        PyGains { inner: self.inner.gains }
    }
    /// x_0.
    #[getter]
    fn initial_state(&self) -> PyState {
        PyState { inner: self.inner.initial_state }
    }
    /// The paper law's constant set-points.
    #[getter]
    fn setpoint(&self) -> PySetpoint {
        PySetpoint { inner: self.inner.setpoint }
    }
    /// φ̂_0 as given, or None for the true values of `params`.
    #[getter]
    fn initial_estimates<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.initial_estimates.map(|e| array1(py, &e.values))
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
    /// The law: "paper", "tracking" or "pid".
    #[getter]
    fn controller(&self) -> &'static str {
        self.inner.controller.law.name()
    }
    /// The tracking law's gains.
    #[getter]
    fn tracking_gains(&self) -> PyTrackingGains {
        PyTrackingGains { inner: self.inner.controller.tracking }
    }
    /// What the tracking law follows, as a `safb.reference` object.
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        reference_object(py, &self.inner.reference)
    }
    /// The true vehicle where it differs from `params` (a dict; None: as nominal).
    #[getter]
    fn plant<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.plant)
    }
    /// The external force and torque (a dict).
    #[getter]
    fn disturbance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.disturbance)
    }
    /// The nominal airframe of a `plant={"model": "rigid_body"}` scenario
    /// (the `[airframe]` section, MODEL.md §9.2; a dict: `preset` and the
    /// fields laid over it).
    #[getter]
    fn airframe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.airframe)
    }
    /// Where the tracking and PID gains come from: `"auto"` (as given on the
    /// paper plant, MODEL.md §9.4's rule of the airframe on a rigid body
    /// for gains left at their defaults), `"given"` or `"airframe"`.
    #[getter]
    fn gain_rule(&self) -> &'static str {
        match self.inner.controller.gain_rule {
            GainRule::Given => "given",
            GainRule::Airframe => "airframe",
            GainRule::Auto => "auto",
        }
    }
    /// The true values φ1…φ10 of the vehicle the scenario flies (its
    /// `plant`, or the true airframe of a rigid body), then the tracking
    /// law's disturbance terms' 0, 0, 0: what the estimates are scored against.
    #[getter]
    fn true_estimates(&self) -> PyResult<Vec<f64>> {
        let truth = self.inner.metrics_config().py()?.truth.unwrap_or([f64::NAN; 13]);
        Ok(truth.to_vec())
    }
    /// The measurement noise (a dict).
    #[getter]
    fn noise<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.noise)
    }
    /// The PID's gains (MODEL.md §7; a dict).
    #[getter]
    fn pid_gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.controller.pid)
    }
    /// How runs are scored (the `[metrics]` section; a dict): settling
    /// bands, the last window, where the late scores start.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.metrics)
    }
    /// N = round(T/dt), the number of ticks; a run records N + 1 rows.
    #[getter]
    #[pyo3(name = "steps")]
    fn py_steps(&self) -> PyResult<usize> {
        self.steps()
    }

    fn __getnewargs_ex__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = PyDict::new(slf.py());
        for name in FIELDS {
            d.set_item(name, slf.getattr(name)?)?;
        }
        Ok((PyTuple::empty(slf.py()), d))
    }

    /// The constructor call; the sections beyond the paper's only when they differ from the default.
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = &self.inner;
        let d = Scenario::<f64>::default();
        let mut text = format!(
            "Scenario(params={}, gains={}, initial_state={}, setpoint={}, initial_estimates={}, duration={}, dt={}",
            self.params().__repr__(),
            self.gains().__repr__(),
            self.initial_state().__repr__(),
            self.setpoint().__repr__(),
            s.initial_estimates.map_or("None".into(), |e| py_list(&e.values)),
            py_float(s.duration),
            py_float(s.dt)
        );
        if s.controller.law != d.controller.law {
            let _ = write!(text, ", controller='{}'", self.controller());
        }
        if s.controller.tracking != d.controller.tracking {
            let _ = write!(text, ", tracking_gains={}", self.tracking_gains().__repr__(py)?);
        }
        if s.reference != d.reference {
            let _ = write!(text, ", reference={}", self.reference(py)?.repr()?);
        }
        if s.plant != d.plant {
            let _ = write!(text, ", plant={}", self.plant(py)?.repr()?);
        }
        if s.disturbance != d.disturbance {
            let _ = write!(text, ", disturbance={}", self.disturbance(py)?.repr()?);
        }
        if s.noise != d.noise {
            let _ = write!(text, ", noise={}", self.noise(py)?.repr()?);
        }
        if s.controller.pid != d.controller.pid {
            let _ = write!(text, ", pid_gains={}", self.pid_gains(py)?.repr()?);
        }
        if s.metrics != d.metrics {
            let _ = write!(text, ", metrics={}", self.metrics(py)?.repr()?);
        }
        if s.airframe != d.airframe {
            let _ = write!(text, ", airframe={}", self.airframe(py)?.repr()?);
        }
        if s.controller.gain_rule != d.controller.gain_rule {
            let _ = write!(text, ", gain_rule='{}'", self.gain_rule());
        }
        text.push(')');
        Ok(text)
    }
}

// --------------------------------------------------------------------------------------------
// The paper's figures

/// One of the paper's figures 2–10: the excited channel, its initial angle
/// and the paper's claimed residual (MODEL.md §5). Frozen, compared by
/// value, picklable.
///
/// Parameters
/// ----------
/// figure : int
///     2…10.
///
/// Raises
/// ------
/// ValueError
///     Another figure number.
#[pyclass(name = "PaperFigure", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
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
    /// The excited angle's symbol: "phi", "theta" or "psi" (its name in
    /// `safb.STATE_NAMES`).
    #[getter]
    fn angle_name(&self) -> &'static str {
        self.inner.channel.ascii_symbol()
    }
    /// The excited angle's symbol as printed: "φ", "θ" or "ψ".
    #[getter]
    fn symbol(&self) -> &'static str {
        self.inner.channel.symbol()
    }
    /// The excited angle's column in a paper-order state (x1 → 0, x3 → 2, x5 → 4).
    #[getter]
    fn state_index(&self) -> usize {
        self.inner.channel.paper_index()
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

    /// |excited angle of the state `x`| (a `State` or paper-order
    /// 12-vector) as a percentage of the initial angle.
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
///
/// Returns
/// -------
/// list of PaperFigure
#[must_use]
#[pyfunction]
pub fn paper_figures() -> Vec<PyPaperFigure> {
    PaperFigure::ALL.iter().map(|&inner| PyPaperFigure { inner }).collect()
}
