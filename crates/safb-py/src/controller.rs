//! The paper's controller: `AdaptiveBackstepping` and its `Command`.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use pyo3::IntoPyObjectExt;
use safb_core::{AdaptiveBackstepping, Command, Estimates, Quadrotor};

use crate::convert::{array1, finite_vector, input, state, vector, FloatArg};
use crate::errors::{type_error, CoreResultExt};
use crate::plant::PyQuadrotor;
use crate::types::{py_float, py_list, PyGains, PyParams, PySetpoint};

/// The paper's adaptive backstepping law (MODEL.md §4, sign-corrected): a
/// PD with unit position gain plus adaptive cancellation of the couplings,
/// four decoupled channels, ten estimates φ̂1…φ̂10 adapted by forward Euler
/// at the control period `dt`.
///
/// Copies and pickles keep everything: gains, estimates, set-points and dt
/// (in f64 the core adapts with plain sums, so there is no hidden rounding
/// carry to lose); `==` compares those.
///
/// Parameters
/// ----------
/// gains : Gains, optional
///     The gains (default `Gains()`).
/// params : Params, optional
///     The parameters whose true values start the estimates (default: the
///     paper's Table 1). Not with `estimates`.
/// estimates : Params, Quadrotor or array_like of shape (10,), optional
///     φ̂1…φ̂10 at the start, or the parameters or plant whose true values
///     they are. Not with `params`.
/// setpoint : Setpoint, optional
///     The constant set-points (default all zero).
/// dt : float, default 1e-3
///     The control period, seconds, > 0.
///
/// Raises
/// ------
/// SafbError
///     A gain, set-point, estimate or dt outside its domain.
/// TypeError
///     Both `estimates` and `params`, or a value of the wrong type.
#[pyclass(name = "AdaptiveBackstepping", module = "safb")]
pub struct PyAdaptiveBackstepping {
    inner: AdaptiveBackstepping<f64>,
}

/// The true φ1…φ10 of a `Params` or a `Quadrotor`; `None` for anything else.
pub fn true_estimates(obj: &Bound<'_, PyAny>) -> PyResult<Option<Estimates<f64>>> {
    if let Ok(p) = obj.cast::<PyParams>() {
        return Ok(Some(Estimates::true_values(&Quadrotor::new(p.get().inner).py()?)));
    }
    Ok(obj.cast::<PyQuadrotor>().ok().map(|q| Estimates::true_values(&q.get().inner)))
}

/// The ten estimates from a `Params`/`Quadrotor` (their true values) or a 10-vector.
fn estimates_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Estimates<f64>> {
    match true_estimates(obj)? {
        Some(e) => Ok(e),
        None => Ok(Estimates { values: vector::<10>(obj, what)? }),
    }
}

impl PyAdaptiveBackstepping {
    /// Refuses (and undoes) an adaptation that left the estimates non-finite.
    fn keep_finite(&mut self, before: &AdaptiveBackstepping<f64>) -> PyResult<()> {
        if self.inner.estimates().values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            self.inner = *before;
            Err(crate::errors::safb_error("the adaptation overflowed: the estimates would not be finite (the errors or the inputs too large); the law is left as it was"))
        }
    }
}

#[pymethods]
impl PyAdaptiveBackstepping {
    #[new]
    #[pyo3(
        signature = (*, gains = None, params = None, estimates = None, setpoint = None, dt = FloatArg::new(1e-3)),
        text_signature = "(*, gains=None, params=None, estimates=None, setpoint=None, dt=1e-3)"
    )]
    fn new(
        gains: Option<PyGains>,
        params: Option<PyParams>,
        estimates: Option<&Bound<'_, PyAny>>,
        setpoint: Option<PySetpoint>,
        dt: FloatArg,
    ) -> PyResult<Self> {
        let dt = dt.get("dt")?;
        let estimates = match (estimates, params) {
            (Some(_), Some(_)) => {
                return Err(type_error(
                    "give either estimates or params (whose true values are the estimates), not both",
                ))
            }
            (Some(e), None) => estimates_arg(e, "estimates")?,
            (None, p) => {
                Estimates::true_values(&Quadrotor::new(p.map_or_else(safb_core::Params::paper, |p| p.inner)).py()?)
            }
        };
        let gains = gains.map_or_else(safb_core::Gains::default, |g| g.inner);
        let setpoint = setpoint.map_or_else(safb_core::Setpoint::default, |s| s.inner);
        Ok(Self { inner: AdaptiveBackstepping::paper(estimates, &gains, setpoint, dt).py()? })
    }

    /// One tick without a mixer: U_k from the state, then the estimates
    /// advanced with U_k.
    ///
    /// Parameters
    /// ----------
    /// x : State or array_like of shape (12,)
    ///     x_k in the paper's order.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr_k, the residual rotor speed, rad/s.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (4,)
    ///     U1…U4.
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A state the law cannot command (non-finite, upside down), or an
    ///     adaptation that would leave the estimates non-finite (the law is
    ///     left as it was).
    #[pyo3(signature = (x, *, omega_r = FloatArg::new(0.0)), text_signature = "($self, x, *, omega_r=0.0)")]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        omega_r: FloatArg,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = state(x, "x")?;
        let before = self.inner;
        let u = self.inner.update(&x, omega_r.get("omega_r")?).py()?;
        self.keep_finite(&before)?;
        Ok(array1(py, &u.to_array()))
    }

    /// U_k from the state and Ωr, changing nothing; pass the result (and
    /// what the rotors really gave) to `adapt`.
    ///
    /// Parameters
    /// ----------
    /// x : State or array_like of shape (12,)
    ///     x_k in the paper's order.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr_k, the residual rotor speed, rad/s.
    ///
    /// Returns
    /// -------
    /// Command
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A state the law cannot command.
    #[pyo3(signature = (x, *, omega_r = FloatArg::new(0.0)), text_signature = "($self, x, *, omega_r=0.0)")]
    fn command(&self, x: &Bound<'_, PyAny>, omega_r: FloatArg) -> PyResult<PyCommand> {
        let x = state(x, "x")?;
        Ok(PyCommand { inner: self.inner.command(&x, omega_r.get("omega_r")?).py()? })
    }

    /// Advances the estimates by one period with the errors of a command
    /// and the inputs the plant really got.
    ///
    /// Parameters
    /// ----------
    /// command : Command
    ///     What `command` returned this tick.
    /// applied : array_like of shape (4,), optional
    ///     U1…U4 as delivered (default: the command's).
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     An adaptation that would leave the estimates non-finite (the law
    ///     is left as it was).
    #[pyo3(signature = (command, applied = None))]
    fn adapt(&mut self, command: &PyCommand, applied: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let applied = match applied {
            Some(a) => input(a, "applied")?,
            None => command.inner.input,
        };
        let before = self.inner;
        self.inner.adapt(&command.inner, &applied).py()?;
        self.keep_finite(&before)
    }

    /// φ̂1…φ̂10, a new float64 array; assign a 10-vector to replace them.
    #[getter]
    fn get_estimates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.estimates().values)
    }

    #[setter]
    fn set_estimates(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let phi = finite_vector::<10>(value, "estimates")?;
        self.inner.set_estimates(Estimates { values: phi }).py()
    }

    /// The constant set-points; assign a `Setpoint` to change them.
    #[getter]
    fn get_setpoint(&self) -> PySetpoint {
        PySetpoint { inner: self.inner.setpoint() }
    }

    #[setter]
    fn set_setpoint(&mut self, value: PySetpoint) -> PyResult<()> {
        self.inner.set_setpoint(value.inner).py()
    }

    /// The gains.
    #[getter]
    fn gains(&self) -> PyGains {
        PyGains { inner: *self.inner.gains() }
    }

    /// The control period dt [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    /// Each channel's Lyapunov value V (roll, pitch, yaw, altitude).
    ///
    /// Parameters
    /// ----------
    /// x : State or array_like of shape (12,)
    ///     The state, paper order.
    /// truth : Params, Quadrotor or array_like of shape (10,), keyword-only
    ///     The true estimates φ1…φ10, or what gives them.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (4,)
    #[pyo3(signature = (x, *, truth))]
    fn lyapunov<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        truth: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = crate::convert::finite_state(x, "x")?;
        let truth = estimates_arg(truth, "truth")?;
        crate::convert::check_finite(&truth.values, "truth")?;
        Ok(array1(py, &self.inner.lyapunov(&x, &truth)))
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = PyDict::new(py);
        d.set_item("gains", self.gains())?;
        d.set_item("estimates", self.inner.estimates().values.to_vec())?;
        d.set_item("setpoint", self.get_setpoint())?;
        d.set_item("dt", self.inner.dt())?;
        Ok((PyTuple::empty(py), d))
    }

    fn __copy__(&self) -> Self {
        Self { inner: self.inner }
    }

    /// Equal when what pickling keeps is: gains, estimates, set-points, dt.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        let Ok(other) = other.cast::<Self>() else { return Ok(py.NotImplemented()) };
        let (a, b) = (&self.inner, &other.try_borrow()?.inner);
        let same = a.gains() == b.gains()
            && a.estimates() == b.estimates()
            && a.setpoint() == b.setpoint()
            && a.dt() == b.dt();
        same.into_py_any(py)
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        Self { inner: self.inner }
    }

    fn __repr__(&self) -> String {
        format!(
            "AdaptiveBackstepping(gains={}, estimates={}, setpoint={}, dt={})",
            self.gains().__repr__(),
            py_list(&self.inner.estimates().values),
            self.get_setpoint().__repr__(),
            py_float(self.inner.dt())
        )
    }
}

/// One tick's command U_k, with what `AdaptiveBackstepping.adapt` needs.
#[pyclass(name = "Command", module = "safb", frozen)]
pub struct PyCommand {
    inner: Command<f64>,
}

#[pymethods]
impl PyCommand {
    /// U1…U4, the commanded inputs.
    #[getter]
    fn input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.input.to_array())
    }

    fn __repr__(&self) -> String {
        format!("Command(input={})", py_list(&self.inner.input.to_array()))
    }
}
