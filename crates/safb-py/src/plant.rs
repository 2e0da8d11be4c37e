//! The plant: `Quadrotor` (ẋ = f(x, U, Ωr), RK4 step, rotor map) and `Actuation`.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::{Estimates, Quadrotor};

use crate::convert::{array1, check_finite, finite_scalar, finite_state, finite_vector, input, FloatArg};
use crate::errors::{value_error, CoreResultExt};
use crate::types::{py_float, py_list, PyParams};

/// `values` (what a method computed from finite arguments) all finite,
/// else `SafbError` naming `what`: an overflow is refused, never returned.
fn finite_out(values: &[f64], what: &str) -> PyResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(crate::errors::safb_error(format!("{what} is not finite (the arguments too large for float64)")))
    }
}

/// The validated quadrotor model (MODEL.md §2): ẋ = f(x, U, Ωr), its RK4
/// step and the rotor map. All arrays float64; states in the paper's
/// order x1…x12 (a `safb.State` is accepted too), inputs U1…U4.
/// Non-finite arguments are refused with `ValueError`. Frozen, compared
/// by value, picklable.
///
/// Parameters
/// ----------
/// params : Params, optional
///     The physical parameters (default: the paper's Table 1).
///
/// Raises
/// ------
/// SafbError
///     Parameters the model refuses.
#[pyclass(name = "Quadrotor", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyQuadrotor {
    /// The core model.
    pub inner: Quadrotor<f64>,
}

#[pymethods]
impl PyQuadrotor {
    #[new]
    #[pyo3(signature = (params = None))]
    fn new(params: Option<PyParams>) -> PyResult<Self> {
        let params = params.map_or_else(safb_core::Params::paper, |p| p.inner);
        Ok(Self { inner: Quadrotor::new(params).py()? })
    }

    /// The parameters.
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { inner: *self.inner.params() }
    }

    /// The derived constants a1…a5, b1…b3 (MODEL.md §2), as a dict.
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::types::to_dict(py, self.inner.coefficients())
    }

    /// The true values of the ten estimates φ1…φ10 for this plant (MODEL.md §4).
    fn true_estimates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &Estimates::true_values(&self.inner).values)
    }

    /// dx/dt in the paper's order.
    ///
    /// Parameters
    /// ----------
    /// x : State or array_like of shape (12,)
    ///     The state, paper order.
    /// u : array_like of shape (4,)
    ///     U1…U4.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr, the residual rotor speed, rad/s.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (12,)
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A derivative that is not finite (inputs too large for float64).
    #[pyo3(signature = (x, u, *, omega_r = FloatArg::new(0.0)), text_signature = "($self, x, u, *, omega_r=0.0)")]
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        omega_r: FloatArg,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = finite_state(x, "x")?;
        let u = input(u, "u")?;
        let omega_r = finite_scalar(omega_r.get("omega_r")?, "omega_r")?;
        let dx = self.inner.derivative(&x, &u, omega_r).to_paper_array();
        finite_out(&dx, "the derivative")?;
        Ok(array1(py, &dx))
    }

    /// One classical RK4 step with the inputs held.
    ///
    /// Parameters
    /// ----------
    /// x : State or array_like of shape (12,)
    ///     The state, paper order.
    /// u : array_like of shape (4,)
    ///     U1…U4, held over the step.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr, rad/s, held over the step.
    /// dt : float, default 1e-3, keyword-only
    ///     The step, seconds, > 0.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (12,)
    ///     The next state, paper order.
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A dt that is not finite and > 0, or a step whose result leaves
    ///     the floats (an input too large).
    #[pyo3(signature = (x, u, *, omega_r = FloatArg::new(0.0), dt = FloatArg::new(1e-3)), text_signature = "($self, x, u, *, omega_r=0.0, dt=1e-3)")]
    fn step<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        omega_r: FloatArg,
        dt: FloatArg,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = finite_state(x, "x")?;
        let u = input(u, "u")?;
        let omega_r = finite_scalar(omega_r.get("omega_r")?, "omega_r")?;
        let next = self.inner.step_checked(&x, &u, omega_r, dt.get("dt")?).py()?;
        Ok(array1(py, &next.to_paper_array()))
    }

    /// The squared rotor speeds Ω1²…Ω4² that give `u` = U1…U4 exactly
    /// (unclipped), rad²/s², shape (4,).
    fn rotor_speeds_squared<'py>(&self, py: Python<'py>, u: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = input(u, "u")?;
        let w = self.inner.rotor_speeds_squared(&u);
        finite_out(w.as_slice(), "the squared rotor speeds")?;
        Ok(array1(py, w.as_slice()))
    }

    /// The squared rotor speeds `speeds_squared` (4,) clipped to
    /// [0, Ωmax²]: `(clipped, saturated)`, saturated True when any was.
    fn clip_speeds_squared<'py>(
        &self,
        py: Python<'py>,
        speeds_squared: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, bool)> {
        let w = finite_vector::<4>(speeds_squared, "speeds_squared")?;
        let (clipped, saturated) = self.inner.clip_speeds_squared(&w.into());
        Ok((array1(py, clipped.as_slice()), saturated))
    }

    /// The inputs U1…U4 and Ωr produced by non-negative squared speeds
    /// `speeds_squared` (4,): `(u, omega_r)`.
    fn rotor_output<'py>(
        &self,
        py: Python<'py>,
        speeds_squared: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
        let w = finite_vector::<4>(speeds_squared, "speeds_squared")?;
        if let Some(i) = w.iter().position(|&v| v < 0.0) {
            return Err(value_error(format!("speeds_squared[{i}] is negative: squared speeds must be >= 0")));
        }
        let (u, omega_r) = self.inner.rotor_output(&w.into());
        finite_out(&u.to_array(), "the rotors' output U")?;
        finite_out(&[omega_r], "omega_r")?;
        Ok((array1(py, &u.to_array()), omega_r))
    }

    /// Command `u` (U1…U4) → squared speeds → clip → what the plant really
    /// gets, an `Actuation`.
    fn actuate(&self, u: &Bound<'_, PyAny>) -> PyResult<PyActuation> {
        let u = input(u, "u")?;
        finite_out(self.inner.rotor_speeds_squared(&u).as_slice(), "the squared rotor speeds")?;
        let inner = self.inner.actuate(&u);
        finite_out(inner.speeds_squared.as_slice(), "the squared rotor speeds")?;
        finite_out(&inner.input.to_array(), "the delivered input")?;
        finite_out(&[inner.omega_r], "omega_r")?;
        let saturation = if inner.saturated {
            safb_core::Saturation::of_rotors(&self.inner.rotor_speeds_squared(&u), &inner.speeds_squared)
        } else {
            safb_core::Saturation::NONE
        };
        Ok(PyActuation { inner, saturation })
    }

    /// The rotor speeds Ω1…Ω4 [rad/s] that give the inputs `u` (U1…U4, or
    /// an (N, 4) array of them): the rotor map's squared speeds, clipped
    /// to [0, Ωmax²], square-rooted. For inputs the rotors really delivered
    /// (a run's `u`) the clip changes nothing.
    fn rotor_speeds<'py>(&self, py: Python<'py>, u: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let speeds = |row: [f64; 4]| -> PyResult<[f64; 4]> {
            check_finite(&row, "u")?;
            let w = self.inner.rotor_speeds_squared(&safb_core::Input::from_array(row));
            let (clipped, _) = self.inner.clip_speeds_squared(&w);
            let speeds = [clipped.x.sqrt(), clipped.y.sqrt(), clipped.z.sqrt(), clipped.w.sqrt()];
            finite_out(&speeds, "the rotor speeds")?;
            Ok(speeds)
        };
        if let Ok(row) = crate::convert::vector::<4>(u, "u") {
            return Ok(array1(py, &speeds(row)?).into_any());
        }
        let rows = crate::convert::matrix::<4>(u, "u")?;
        let out: Vec<Vec<f64>> = rows.into_iter().map(|r| speeds(r).map(|s| s.to_vec())).collect::<PyResult<_>>()?;
        Ok(numpy::PyArray2::from_vec2(py, &out).map_err(|e| value_error(e.to_string()))?.into_any())
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let d = PyDict::new(py);
        d.set_item("params", self.params())?;
        Ok((PyTuple::empty(py), d))
    }

    fn __repr__(&self) -> String {
        format!("Quadrotor(params={})", self.params().__repr__())
    }
}

/// What the rotors really deliver for a command: the clipped squared
/// speeds, the inputs they give, their Ωr and whether anything clipped.
#[pyclass(name = "Actuation", module = "safb", frozen)]
pub struct PyActuation {
    /// The core value.
    pub inner: safb_core::Actuation<f64>,
    /// Which channels the clip touched (`Saturation::of_rotors`).
    pub saturation: safb_core::Saturation,
}

#[pymethods]
impl PyActuation {
    /// Ω1²…Ω4² after clipping [rad²/s²].
    #[getter]
    fn speeds_squared<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.speeds_squared.as_slice())
    }
    /// Ū = U1…U4 that the clipped speeds give.
    #[getter]
    fn input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.input.to_array())
    }
    /// Ωr of the clipped speeds [rad/s].
    #[getter]
    fn omega_r(&self) -> f64 {
        self.inner.omega_r
    }
    /// True when any squared speed was clipped.
    #[getter]
    fn saturated(&self) -> bool {
        self.inner.saturated
    }
    /// Which channels saturated (rotors 2, 4 make roll, 1, 3 pitch, all
    /// thrust and yaw): a dict of `thrust`, `roll`, `pitch`, `yaw` bools, as
    /// `Tracking.adapt(saturation=...)` takes (it takes the Actuation too).
    #[getter]
    fn saturation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::section_dict(py, &self.saturation)
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!(
            "Actuation(speeds_squared={}, input={}, omega_r={}, saturated={})",
            py_list(a.speeds_squared.as_slice()),
            py_list(&a.input.to_array()),
            py_float(a.omega_r),
            if a.saturated { "True" } else { "False" }
        )
    }
}
