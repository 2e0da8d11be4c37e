//! The PX4-style cascade (MODEL.md §7): `Pid` and its `PidCommand`, driven
//! tick by tick like `Tracking` (a per-tick `reference=`, the command's
//! outputs for an autopilot's inner loops).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use safb_core::{AnyReference, Controller, Params, Pid, PidCommand, PidGains, ReferenceSpec, Saturation};

use crate::convert::{array1, finite_scalar, finite_vector, input, overlay, section_dict, to_json, FloatArg};
use crate::errors::{type_error, value_error, CoreResultExt};
use crate::tracking::{kinematics_arg, kinematics_name, reference_point, reference_spec, saturation_arg};
use crate::types::{py_float, PyParams};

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
        let spec = match reference {
            Some(r) if !r.is_none() => reference_spec(r)?,
            _ => ReferenceSpec::default(),
        };
        let p = match initial_position {
            Some(p) => finite_vector::<3>(p, "initial_position")?,
            None => [0.0; 3],
        };
        let built = spec.build(&p.into()).py()?;
        Ok(Self { inner: Pid::new(params, gains, built, dt.get("dt")?).py()?.with_kinematics(kinematics), spec })
    }

    /// U_k from the (measured) state; advances the cascade's filters and
    /// reference by one tick (not its integrators): then `adapt`.
    ///
    /// Parameters
    /// ----------
    /// t : float
    ///     t_k, seconds.
    /// x : State or array_like of shape (12,)
    ///     x_k in the paper's order.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr_k, rad/s (0 when unknown; the cascade does not use it).
    /// reference : mapping, optional, keyword-only
    ///     This tick's set-point, as in `Tracking.command`.
    ///
    /// Returns
    /// -------
    /// PidCommand
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A state the cascade cannot command (left as it was).
    /// ValueError, TypeError
    ///     A bad time or reference point (named).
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
        let t = finite_scalar(t.get("t")?, "t")?;
        let x = crate::convert::state(x, "x")?;
        let inner = match reference {
            Some(r) if !r.is_none() => self.inner.command_to(t, &x, omega_r.get("omega_r")?, &reference_point(r)?),
            _ => self.inner.command(t, &x, omega_r.get("omega_r")?),
        };
        Ok(PyPidCommand { inner: inner.py()? })
    }

    /// Advances the integrators with what the plant really got.
    ///
    /// Parameters
    /// ----------
    /// command : PidCommand
    ///     What `command` returned this tick.
    /// applied : array_like of shape (4,), optional
    ///     U1…U4 as delivered (default: the command's).
    /// saturation : None, bool, Actuation or dict, optional
    ///     Which channels saturated.
    #[pyo3(signature = (command, applied = None, saturation = None))]
    fn adapt(
        &mut self,
        command: &PyPidCommand,
        applied: Option<&Bound<'_, PyAny>>,
        saturation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let applied = match applied {
            Some(a) if !a.is_none() => input(a, "applied")?,
            _ => command.inner.input,
        };
        let saturation = saturation_arg(saturation)?;
        self.inner.adapt(&command.inner, &applied, &saturation).py()
    }

    /// `command` then `adapt` with U_k, no saturation; returns U1…U4.
    ///
    /// Parameters
    /// ----------
    /// t : float
    ///     t_k, seconds.
    /// x : State or array_like of shape (12,)
    ///     x_k in the paper's order.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr_k, rad/s.
    /// reference : mapping, optional, keyword-only
    ///     This tick's set-point.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (4,)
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
        self.inner.adapt(&cmd.inner, &cmd.inner.input, &Saturation::NONE).py()?;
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
        let p = self.inner.reference_position(t).unwrap_or_default();
        Ok(array1(py, p.as_slice()))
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

/// One tick's command of the cascade, with what `Pid.adapt` needs.
#[pyclass(name = "PidCommand", module = "safb", frozen)]
pub struct PyPidCommand {
    inner: PidCommand<f64>,
}

#[pymethods]
impl PyPidCommand {
    /// U1…U4, the commanded inputs.
    #[getter]
    fn input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.input.to_array())
    }
    /// The horizontal thrust was cut to the tilt limit.
    #[getter]
    fn tilt_limited(&self) -> bool {
        self.inner.tilt_limited
    }
    /// The thrust was cut.
    #[getter]
    fn thrust_capped(&self) -> bool {
        self.inner.thrust_capped
    }
    /// (T [N], τx, τy, τz [N·m]) = (U1, L·U2, L·U3, U4).
    #[getter]
    fn wrench<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.wrench().as_slice())
    }
    /// U1 = |F| [N].
    #[getter]
    fn collective_thrust(&self) -> f64 {
        self.inner.collective_thrust()
    }
    /// (φ_d, θ_d, ψ_d) [rad], Z-Y-X.
    #[getter]
    fn attitude_setpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.attitude_setpoint().as_slice())
    }
    /// The attitude set-point as a unit quaternion (w, x, y, z).
    #[getter]
    fn attitude_setpoint_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.inner.attitude_setpoint_quaternion();
        array1(py, &[q.w, q.i, q.j, q.k])
    }
    /// The same quaternion, (x, y, z, w).
    #[getter]
    fn attitude_setpoint_quaternion_xyzw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.inner.attitude_setpoint_quaternion();
        array1(py, &[q.i, q.j, q.k, q.w])
    }
    /// ω_sp [rad/s], the limited rate set-point.
    #[getter]
    fn body_rate_setpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.body_rate_setpoint().as_slice())
    }
    /// α [rad/s²], the rate loop's angular-acceleration demand.
    #[getter]
    fn body_acceleration_setpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.body_acceleration_setpoint().as_slice())
    }

    fn __repr__(&self) -> String {
        format!("PidCommand(input={})", crate::types::py_list(&self.inner.input.to_array()))
    }
}
