//! The configuration values: `Params`, `Gains`, `Setpoint`, `State`.
//!
//! Each is a frozen wrapper around the core type, validated on
//! construction, with keyword-only constructors, `__repr__`, `__eq__` and
//! pickling through `__getnewargs_ex__` (the constructor's keywords).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::{Gains, Params, Setpoint, State};

use crate::convert::{array1, finite_vector, vector, Float};
use crate::errors::{type_error, CoreResultExt};

/// A float as Python's `repr` writes it (`6.5e-05`, `1e+16`, `0.65`).
#[must_use]
pub fn py_float(v: f64) -> String {
    let s = format!("{v:?}");
    match s.split_once('e') {
        None => s,
        Some((mantissa, exp)) => {
            let (sign, digits) = match exp.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exp),
            };
            format!("{mantissa}e{sign}{digits:0>2}")
        }
    }
}

/// `[a, b, c]` with Python float reprs.
#[must_use]
pub fn py_list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|&v| py_float(v)).collect();
    format!("[{}]", items.join(", "))
}

/// `((), kwargs)`, what `__getnewargs_ex__` returns: the constructor's
/// keywords are `value`'s serde fields.
fn newargs<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
    Ok((PyTuple::empty(py), crate::convert::section_dict(py, value)?.cast_into::<PyDict>()?))
}

// --------------------------------------------------------------------------------------------
// Params

/// The physical parameters of a plus-configuration quadrotor (SI units),
/// validated on construction; frozen, compared by value, picklable.
///
/// Every keyword defaults to the paper's Table 1 (`Params.paper()`, the
/// core's `Params::default()`).
///
/// Parameters
/// ----------
/// gravity : float, default 9.81
///     g, the gravitational acceleration, m/s².
/// mass : float, default 0.65
///     m, kg.
/// arm_length : float, default 0.23
///     L, from a rotor to the centre of mass, m.
/// inertia_x, inertia_y, inertia_z : float, default 7.5e-3, 7.5e-3, 1.3e-3
///     Ix, Iy, Iz, the moments of inertia, kg·m².
/// rotor_inertia : float, default 6.5e-5
///     Jr, a rotor's moment of inertia, kg·m².
/// thrust_factor : float, default 3.13e-5
///     b, N·s²: a rotor at speed Ω gives thrust b·Ω².
/// drag_factor : float, default 7.5e-7
///     d, N·m·s²: a rotor at speed Ω gives drag moment d·Ω².
/// max_rotor_speed : float, optional
///     Ωmax, rad/s, above the hover speed; None for no rotor limit.
///
/// Raises
/// ------
/// SafbError
///     A value outside its domain (each finite and > 0), or one whose model
///     constants leave the floats.
/// TypeError
///     A value that is not a float (a bool included).
#[pyclass(name = "Params", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyParams {
    /// Validated.
    pub inner: Params<f64>,
}

impl PyParams {
    /// Validates (`Params::validate`) and wraps.
    pub fn new_checked(inner: Params<f64>) -> PyResult<Self> {
        inner.validate().py()?;
        Ok(Self { inner })
    }
}

/// `p` with the fields in `changes` (the constructor's keywords) laid over
/// it: a `TypeError` names an unknown field or one that is not a float.
fn with_fields(p: Params<f64>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Params<f64>> {
    let Some(changes) = changes else { return Ok(p) };
    let fields = to_dict(changes.py(), &p)?;
    for (key, value) in changes.iter() {
        let name: String = key.extract()?;
        if !fields.contains(&name)? {
            let names: Vec<String> = fields.keys().iter().map(|k| k.to_string()).collect();
            return Err(type_error(format!("Params has no field {name:?}; fields: {}", names.join(", "))));
        }
        let none = value.is_none() && name == "max_rotor_speed";
        fields.set_item(&name, if none { None } else { Some(Float::from_any(&value, &name)?) })?;
    }
    pythonize::depythonize(&fields).map_err(|e| type_error(format!("Params: {e}")))
}

/// `value`'s fields as a new dict, in declaration order (pythonize).
pub fn to_dict<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyDict>> {
    Ok(pythonize::pythonize(py, value).map_err(|e| type_error(e.to_string()))?.cast_into::<PyDict>()?)
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(
        signature = (**fields),
        text_signature = "(*, gravity=9.81, mass=0.65, arm_length=0.23, inertia_x=7.5e-3, inertia_y=7.5e-3, \
                          inertia_z=1.3e-3, rotor_inertia=6.5e-5, thrust_factor=3.13e-5, drag_factor=7.5e-7, \
                          max_rotor_speed=None)"
    )]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        // Each field read by name, so a wrong type names it (`mass must be a float, got bool`).
        Self::new_checked(with_fields(Params::default(), fields)?)
    }

    /// The paper's Table 1 as printed (Iz = 1.3e-3 kg·m²), no rotor limit.
    #[staticmethod]
    fn paper() -> Self {
        Self { inner: Params::paper() }
    }

    /// The OS4 values of the paper's ref. [13] (Iz = 1.3e-2 kg·m²).
    #[staticmethod]
    fn os4() -> Self {
        Self { inner: Params::os4() }
    }

    /// A copy with `max_rotor_speed` set for a thrust-to-weight ratio
    /// (4 b Ωmax² = ratio · m g); MODEL.md's default where a limit is needed is 2.
    ///
    /// Parameters
    /// ----------
    /// ratio : float
    ///     The thrust-to-weight ratio, finite and > 1.
    ///
    /// Returns
    /// -------
    /// Params
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     A ratio that is not finite and > 0.
    /// SafbError
    ///     A ratio of 1 or less (the vehicle could not hover).
    fn with_thrust_to_weight(&self, ratio: &Bound<'_, PyAny>) -> PyResult<Self> {
        let ratio = Float::from_any(ratio, "ratio")?;
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(crate::errors::value_error(format!("ratio is {ratio}: it must be finite and > 0")));
        }
        Self::new_checked(self.inner.with_thrust_to_weight(ratio))
    }

    /// A copy with the given fields replaced.
    ///
    /// Parameters
    /// ----------
    /// **changes : float or None
    ///     The constructor's keywords (`mass=0.8`, `max_rotor_speed=None`, …).
    ///
    /// Returns
    /// -------
    /// Params
    ///
    /// Raises
    /// ------
    /// TypeError
    ///     An unknown field, or a value that is not a float.
    /// SafbError
    ///     A value outside its domain.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Self::new_checked(with_fields(self.inner, changes)?)
    }

    /// Ω at hover, √(m g / 4b) [rad/s].
    #[getter]
    fn hover_rotor_speed(&self) -> f64 {
        self.inner.hover_rotor_speed()
    }

    /// g [m/s²].
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity
    }
    /// m [kg].
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }
    /// L [m].
    #[getter]
    fn arm_length(&self) -> f64 {
        self.inner.arm_length
    }
    /// Ix [kg·m²].
    #[getter]
    fn inertia_x(&self) -> f64 {
        self.inner.inertia_x
    }
    /// Iy [kg·m²].
    #[getter]
    fn inertia_y(&self) -> f64 {
        self.inner.inertia_y
    }
    /// Iz [kg·m²].
    #[getter]
    fn inertia_z(&self) -> f64 {
        self.inner.inertia_z
    }
    /// Jr [kg·m²].
    #[getter]
    fn rotor_inertia(&self) -> f64 {
        self.inner.rotor_inertia
    }
    /// b [N·s²].
    #[getter]
    fn thrust_factor(&self) -> f64 {
        self.inner.thrust_factor
    }
    /// d [N·m·s²].
    #[getter]
    fn drag_factor(&self) -> f64 {
        self.inner.drag_factor
    }
    /// Ωmax [rad/s], or None for no limit.
    #[getter]
    fn max_rotor_speed(&self) -> Option<f64> {
        self.inner.max_rotor_speed
    }

    /// The fields as a dict of the constructor's keywords:
    /// `Params(**p.to_dict()) == p`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        to_dict(py, &self.inner)
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        newargs(py, &self.inner)
    }

    /// `repr(self)`: the constructor call that rebuilds it.
    #[must_use]
    pub fn __repr__(&self) -> String {
        let p = &self.inner;
        let values = [p.gravity, p.mass, p.arm_length, p.inertia_x, p.inertia_y, p.inertia_z];
        let [g, m, l, ix, iy, iz] = values.map(py_float);
        let [jr, b, d] = [p.rotor_inertia, p.thrust_factor, p.drag_factor].map(py_float);
        format!(
            "Params(gravity={g}, mass={m}, arm_length={l}, inertia_x={ix}, inertia_y={iy}, inertia_z={iz}, \
             rotor_inertia={jr}, thrust_factor={b}, drag_factor={d}, max_rotor_speed={})",
            p.max_rotor_speed.map_or("None".into(), py_float)
        )
    }
}

// --------------------------------------------------------------------------------------------
// Gains

/// The gains of the paper's law: rate gains c1…c8 and adaptation gains
/// γ1…γ10; validated on construction, frozen, compared by value, picklable.
///
/// `c[0]` is c1 … `c[7]` is c8; the paper's law uses c2 (roll), c4 (pitch),
/// c6 (yaw), c8 (altitude).
///
/// Parameters
/// ----------
/// c : array_like of shape (8,), optional
///     c1…c8 (default: `Gains.paper_pitch_yaw()`'s).
/// gamma : array_like of shape (10,), optional
///     γ1…γ10, each ≥ 0 (default: all 0.01).
///
/// Raises
/// ------
/// SafbError
///     A gain outside its domain.
/// ValueError, TypeError
///     An array of the wrong shape or dtype.
#[pyclass(name = "Gains", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyGains {
    /// Validated.
    pub inner: Gains<f64>,
}

impl PyGains {
    /// Validates and wraps.
    pub fn new_checked(inner: Gains<f64>) -> PyResult<Self> {
        inner.validate().py()?;
        Ok(Self { inner })
    }
}

#[pymethods]
impl PyGains {
    #[new]
    #[pyo3(signature = (*, c = None, gamma = None))]
    fn new(c: Option<&Bound<'_, PyAny>>, gamma: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let d = Gains::<f64>::default();
        let c = c.map_or(Ok(d.c_vector()), |c| vector::<8>(c, "c"))?;
        let gamma = gamma.map_or(Ok(d.adaptation), |g| vector::<10>(g, "gamma"))?;
        Self::new_checked(Gains::from_vectors(c, gamma))
    }

    /// Figures 2–4 (roll): c2 = 2, c4 = c6 = c8 = 0.01, all γ = 0.01.
    #[staticmethod]
    fn paper_roll() -> Self {
        Self { inner: Gains::paper_roll() }
    }

    /// Figures 5–10 (pitch, yaw): c2 = c4 = c6 = 2, c8 = 0.01, all γ = 0.01.
    #[staticmethod]
    fn paper_pitch_yaw() -> Self {
        Self { inner: Gains::paper_pitch_yaw() }
    }

    /// c1…c8, a new float64 array of shape (8,).
    #[getter]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.c_vector())
    }

    /// γ1…γ10, a new float64 array of shape (10,).
    #[getter]
    fn gamma<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.adaptation)
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        newargs(py, &self.inner)
    }

    /// `repr(self)`: the constructor call that rebuilds it.
    #[must_use]
    pub fn __repr__(&self) -> String {
        format!("Gains(c={}, gamma={})", py_list(&self.inner.c_vector()), py_list(&self.inner.adaptation))
    }
}

// --------------------------------------------------------------------------------------------
// Setpoint

/// Constant set-points of the paper's law; frozen, compared by value,
/// picklable.
///
/// Parameters
/// ----------
/// roll, pitch, yaw : float, default 0.0
///     φ_d, θ_d, ψ_d, radians.
/// altitude : float, default 0.0
///     z_d, metres (z up).
///
/// Raises
/// ------
/// SafbError
///     A set-point that is not finite.
#[pyclass(name = "Setpoint", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PySetpoint {
    /// Validated.
    pub inner: Setpoint<f64>,
}

#[pymethods]
impl PySetpoint {
    #[new]
    #[pyo3(
        signature = (*, roll = None, pitch = None, yaw = None, altitude = None),
        text_signature = "(*, roll=0.0, pitch=0.0, yaw=0.0, altitude=0.0)"
    )]
    fn new(
        roll: Option<&Bound<'_, PyAny>>,
        pitch: Option<&Bound<'_, PyAny>>,
        yaw: Option<&Bound<'_, PyAny>>,
        altitude: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        // Each read by name, so a wrong type names it (`roll must be a float, got bool`).
        let read = |v: Option<&Bound<'_, PyAny>>, name: &str| v.map_or(Ok(0.0), |v| Float::from_any(v, name));
        let inner = Setpoint {
            roll: read(roll, "roll")?,
            pitch: read(pitch, "pitch")?,
            yaw: read(yaw, "yaw")?,
            altitude: read(altitude, "altitude")?,
        };
        inner.validate().py()?;
        Ok(Self { inner })
    }

    /// φ_d [rad].
    #[getter]
    fn roll(&self) -> f64 {
        self.inner.roll
    }
    /// θ_d [rad].
    #[getter]
    fn pitch(&self) -> f64 {
        self.inner.pitch
    }
    /// ψ_d [rad].
    #[getter]
    fn yaw(&self) -> f64 {
        self.inner.yaw
    }
    /// z_d [m].
    #[getter]
    fn altitude(&self) -> f64 {
        self.inner.altitude
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        newargs(py, &self.inner)
    }

    /// `repr(self)`: the constructor call that rebuilds it.
    #[must_use]
    pub fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Setpoint(roll={}, pitch={}, yaw={}, altitude={})",
            py_float(s.roll),
            py_float(s.pitch),
            py_float(s.yaw),
            py_float(s.altitude)
        )
    }
}

// --------------------------------------------------------------------------------------------
// State

/// The vehicle's state (inertial frame, z up), by name; `State.from_paper`
/// and `to_paper()` give the paper's order x1…x12 =
/// (φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ). `numpy.asarray(state)` is
/// `to_paper()`. Frozen, compared by value, picklable.
///
/// Parameters
/// ----------
/// attitude : array_like of shape (3,), optional
///     (φ, θ, ψ), radians (default zeros).
/// rates : array_like of shape (3,), optional
///     (φ̇, θ̇, ψ̇), rad/s (default zeros).
/// position : array_like of shape (3,), optional
///     (x, y, z), metres (default zeros).
/// velocity : array_like of shape (3,), optional
///     (ẋ, ẏ, ż), m/s (default zeros).
///
/// Raises
/// ------
/// ValueError
///     A vector of the wrong length, or a value that is not finite.
/// TypeError
///     A value that is not a float.
#[pyclass(name = "State", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyState {
    /// Every component finite.
    pub inner: State<f64>,
}

impl PyState {
    /// Checks finiteness and wraps.
    pub fn new_checked(inner: State<f64>) -> PyResult<Self> {
        inner.check_finite().py()?;
        Ok(Self { inner })
    }
}

fn vec3(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<[f64; 3]> {
    match obj {
        None => Ok([0.0; 3]),
        Some(o) => finite_vector::<3>(o, what),
    }
}

#[pymethods]
impl PyState {
    #[new]
    #[pyo3(signature = (*, attitude = None, rates = None, position = None, velocity = None))]
    fn new(
        attitude: Option<&Bound<'_, PyAny>>,
        rates: Option<&Bound<'_, PyAny>>,
        position: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let [phi, theta, psi] = vec3(attitude, "attitude")?;
        let [phi_dot, theta_dot, psi_dot] = vec3(rates, "rates")?;
        let [x, y, z] = vec3(position, "position")?;
        let [x_dot, y_dot, z_dot] = vec3(velocity, "velocity")?;
        let paper = [phi, phi_dot, theta, theta_dot, psi, psi_dot, z, z_dot, x, x_dot, y, y_dot];
        Ok(Self { inner: State::from_paper_array(paper) })
    }

    /// A state from the paper's 12-vector.
    ///
    /// Parameters
    /// ----------
    /// x : array_like of shape (12,)
    ///     x1…x12 in the paper's order.
    ///
    /// Returns
    /// -------
    /// State
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     A vector of the wrong length, or a value that is not finite.
    #[staticmethod]
    fn from_paper(x: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::new_checked(State::from_paper_array(vector::<12>(x, "x")?))
    }

    /// Level, at rest, at the origin.
    #[staticmethod]
    fn zeros() -> Self {
        Self { inner: State::zeros() }
    }

    /// The paper's 12-vector x1…x12, a new float64 array.
    fn to_paper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.to_paper_array())
    }

    #[pyo3(signature = (dtype = None, copy = None))]
    fn __array__<'py>(
        &self,
        py: Python<'py>,
        dtype: Option<&Bound<'py, PyAny>>,
        copy: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if copy == Some(false) {
            return Err(crate::errors::value_error(
                "a State is not an array: numpy.asarray(state) always makes a copy (copy=False is impossible)",
            ));
        }
        let arr = self.to_paper(py).into_any();
        match dtype {
            None => Ok(arr),
            Some(d) => arr.call_method1("astype", (d,)),
        }
    }

    /// (φ, θ, ψ) [rad].
    #[getter]
    fn attitude<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.attitude.as_slice())
    }
    /// (φ̇, θ̇, ψ̇) [rad/s].
    #[getter]
    fn rates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.rates.as_slice())
    }
    /// (x, y, z) [m].
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.position.as_slice())
    }
    /// (ẋ, ẏ, ż) [m/s].
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.velocity.as_slice())
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        newargs(py, &self.inner)
    }

    /// `repr(self)`: the constructor call that rebuilds it.
    #[must_use]
    pub fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "State(attitude={}, rates={}, position={}, velocity={})",
            py_list(s.attitude.as_slice()),
            py_list(s.rates.as_slice()),
            py_list(s.position.as_slice()),
            py_list(s.velocity.as_slice())
        )
    }
}
