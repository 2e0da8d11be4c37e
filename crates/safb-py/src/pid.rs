//! The PX4-style cascade (MODEL.md §7): `Pid` and its `PidCommand`, driven
//! tick by tick like `Tracking` (a per-tick `reference=`, the command's
//! outputs for an autopilot's inner loops).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use safb_core::{AnyReference, Controller, Params, Pid, PidCommand, PidGains, ReferencePoint, ReferenceSpec, State};

use crate::convert::{array1, finite_scalar, overlay, section_dict, to_json, FloatArg};
use crate::errors::{type_error, value_error, CoreResultExt};
use crate::tracking::{
    adapt_law, command_outputs, kinematics_arg, kinematics_name, law_reference, tick_command, CoreResult, PointLaw,
};
use crate::types::{py_float, PyParams};

impl PointLaw for Pid<f64, AnyReference<f64>> {
    fn command_to(&mut self, t: f64, x: &State<f64>, omega_r: f64, point: &ReferencePoint<f64>) -> CoreResult<Self> {
        Pid::command_to(self, t, x, omega_r, point)
    }
}

/// `fields` (a dict of `PidGains` fields) laid over the defaults, validated.
fn pid_gains(fields: &Bound<'_, PyAny>) -> PyResult<PidGains<f64>> {
    if !fields.is_instance_of::<PyDict>() {
        return Err(type_error("gains must be a dict of PidGains fields (position_p, velocity_p, …)"));
    }
    let mut value = serde_json::to_value(PidGains::<f64>::default()).map_err(|e| value_error(e.to_string()))?;
    overlay(&mut value, to_json(fields, "")?, "")?;
    let gains: PidGains<f64> = serde_json::from_value(value).map_err(|e| type_error(format!("PidGains: {e}")))?;
    gains.validate().map_err(|e| crate::errors::safb_error(format!("gains: {e}")))?;
    Ok(gains)
}

/// The PX4-style cascaded PID of MODEL.md §7 (nominal parameters only, no
/// adaptation), tick by tick.
///
/// Parameters
/// ----------
/// params : Params, optional
///     The nominal parameters (default: the paper's Table 1).
/// gains : dict, optional
///     `PidGains` fields laid over the defaults (`{"position_p": [1, 1, 1.2]}`).
/// reference : safb.reference object or dict, optional
///     What to follow (default: hold `initial_position`).
/// dt : float, default 1e-3
///     The control period, seconds.
/// initial_position : array_like of shape (3,), optional
///     Where the vehicle starts, metres.
/// kinematics : {"small_rate", "body_rates"}, default "small_rate"
///     "body_rates" for a rigid body whose gyro measures ω.
///
/// Raises
/// ------
/// SafbError
///     Parameters, gains, a reference or dt the core refuses.
/// TypeError, ValueError
///     A value of the wrong type or shape.
#[pyclass(name = "Pid", module = "safb")]
pub struct PyPid {
    inner: Pid<f64, AnyReference<f64>>,
    spec: ReferenceSpec<f64>,
}

#[pymethods]
impl PyPid {
    #[new]
    #[pyo3(
        signature = (*, params = None, gains = None, reference = None, dt = FloatArg::new(1e-3), initial_position = None, kinematics = "small_rate"),
        text_signature = "(*, params=None, gains=None, reference=None, dt=1e-3, initial_position=None, kinematics='small_rate')"
    )]
    fn new(
        params: Option<PyParams>,
        gains: Option<&Bound<'_, PyAny>>,
        reference: Option<&Bound<'_, PyAny>>,
        dt: FloatArg,
        initial_position: Option<&Bound<'_, PyAny>>,
        kinematics: &str,
    ) -> PyResult<Self> {
        let kinematics = kinematics_arg(kinematics)?;
        let params = params.map_or_else(Params::paper, |p| p.inner);
        let gains = match gains {
            Some(g) if !g.is_none() => pid_gains(g)?,
            _ => PidGains::default(),
        };
        let (spec, built) = law_reference(reference, initial_position)?;
        Ok(Self { inner: Pid::new(params, gains, built, dt.get("dt")?).py()?.with_kinematics(kinematics), spec })
    }

    /// U_k from the measured state `x` at time `t` [s], with `omega_r` (Ωr,
    /// rad/s; the cascade does not use it) and this tick's set-point
    /// `reference`, each as in `Tracking.command` (which says what is
    /// raised); advances the cascade's filters and reference by one tick (not
    /// its integrators), then `adapt`. Returns a `PidCommand`.
    #[pyo3(
        signature = (t, x, *, omega_r = FloatArg::new(0.0), reference = None),
        text_signature = "($self, t, x, *, omega_r=0.0, reference=None)"
    )]
    fn command(
        &mut self,
        t: FloatArg,
        x: &Bound<'_, PyAny>,
        omega_r: FloatArg,
        reference: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyPidCommand> {
        Ok(PyPidCommand { inner: tick_command(&mut self.inner, t, x, omega_r, reference)? })
    }

    /// Advances the integrators with what the plant really got: this tick's
    /// `command`, U1…U4 as `applied` (default: the command's) and which
    /// channels saturated (`saturation`, as in `Tracking.adapt`).
    #[pyo3(signature = (command, applied = None, saturation = None))]
    fn adapt(
        &mut self,
        command: &PyPidCommand,
        applied: Option<&Bound<'_, PyAny>>,
        saturation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        adapt_law(&mut self.inner, &command.inner, applied, saturation)
    }

    /// `command(t, x, omega_r=…, reference=…)` then `adapt` with U_k, no
    /// saturation; returns U1…U4, shape (4,).
    #[pyo3(
        signature = (t, x, *, omega_r = FloatArg::new(0.0), reference = None),
        text_signature = "($self, t, x, *, omega_r=0.0, reference=None)"
    )]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: FloatArg,
        x: &Bound<'py, PyAny>,
        omega_r: FloatArg,
        reference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let cmd = self.command(t, x, omega_r, reference)?;
        adapt_law(&mut self.inner, &cmd.inner, None, None)?;
        Ok(array1(py, &cmd.inner.input.to_array()))
    }

    /// The errors, inner-loop errors and integrators after the last tick, as a dict.
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.diagnostics())
    }

    /// The unshaped reference position at time `t` (seconds), metres, shape (3,).
    fn reference_position<'py>(&self, py: Python<'py>, t: FloatArg) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = finite_scalar(t.get("t")?, "t")?;
        Ok(array1(py, self.inner.reference_position(t).unwrap_or_default().as_slice()))
    }

    /// The velocity integrators i_v (x, y, z) [m/s²].
    #[getter]
    fn velocity_integral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.velocity_integral())
    }

    /// The rate integrators i_ω (roll, pitch, yaw) [rad/s²].
    #[getter]
    fn rate_integral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.rate_integral())
    }

    /// The nominal parameters.
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { inner: *self.inner.nominal() }
    }

    /// The gains, as a dict of `PidGains` fields.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, self.inner.gains())
    }

    /// The reference, as a `safb.reference` object.
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::tracking::reference_object(py, &self.spec)
    }

    /// The control period dt [s].
    #[getter]
    fn dt(&self) -> f64 {
        Controller::dt(&self.inner)
    }

    /// "small_rate" or "body_rates".
    #[getter]
    fn kinematics(&self) -> &'static str {
        kinematics_name(self.inner.kinematics())
    }

    fn __copy__(&self) -> Self {
        Self { inner: self.inner.clone(), spec: self.spec.clone() }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Pid(params={}, reference={}, dt={}, kinematics={:?})",
            self.params().__repr__(),
            self.reference(py)?.repr()?,
            py_float(self.dt()),
            self.kinematics()
        ))
    }
}

/// One tick's command of the cascade, with what `Pid.adapt` needs and what
/// an autopilot reads off it (as on `TrackingCommand`).
#[pyclass(name = "PidCommand", module = "safb", frozen)]
pub struct PyPidCommand {
    inner: PidCommand<f64>,
}

command_outputs!(PyPidCommand, "PidCommand");
