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
pub fn py_list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|&v| py_float(v)).collect();
    format!("[{}]", items.join(", "))
}

/// `((), kwargs)`, what `__getnewargs_ex__` returns.
fn newargs<'py>(kwargs: Bound<'py, PyDict>) -> (Bound<'py, PyTuple>, Bound<'py, PyDict>) {
    (PyTuple::empty(kwargs.py()), kwargs)
}

// --------------------------------------------------------------------------------------------
// Params

/// The physical parameters of a plus-configuration quadrotor (SI units).
///
/// Every keyword defaults to the paper's Table 1 (`Params.paper()`);
/// `max_rotor_speed=None` means no rotor limit.
#[pyclass(name = "Params", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyParams {
    /// Validated.
    pub inner: Params<f64>,
}

const PARAM_NAMES: [&str; 9] = [
    "gravity",
    "mass",
    "arm_length",
    "inertia_x",
    "inertia_y",
    "inertia_z",
    "rotor_inertia",
    "thrust_factor",
    "drag_factor",
];

fn param_values(p: &Params<f64>) -> [f64; 9] {
    [
        p.gravity,
        p.mass,
        p.arm_length,
        p.inertia_x,
        p.inertia_y,
        p.inertia_z,
        p.rotor_inertia,
        p.thrust_factor,
        p.drag_factor,
    ]
}

fn param_mut<'a>(p: &'a mut Params<f64>, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "gravity" => &mut p.gravity,
        "mass" => &mut p.mass,
        "arm_length" => &mut p.arm_length,
        "inertia_x" => &mut p.inertia_x,
        "inertia_y" => &mut p.inertia_y,
        "inertia_z" => &mut p.inertia_z,
        "rotor_inertia" => &mut p.rotor_inertia,
        "thrust_factor" => &mut p.thrust_factor,
        "drag_factor" => &mut p.drag_factor,
        _ => return None,
    })
}

impl PyParams {
    /// Validates and wraps.
    pub fn new_checked(inner: Params<f64>) -> PyResult<Self> {
        inner.validate().py()?;
        finite_model(&inner)?;
        Ok(Self { inner })
    }
}

/// Refuses parameters each finite but whose model constants (a1…a5,
/// b1…b3, MODEL.md §2) or true estimates φ1…φ10 overflow — e.g. an arm of
/// 1e308 m, b1 = L/Ix = inf — or underflow to subnormals (a mass of
/// 1e308 kg, φ10 = 1/m ≈ 1e-308, whose ratios then overflow), so no method
/// returns a non-finite value.
pub fn finite_model(p: &Params<f64>) -> PyResult<()> {
    let q = safb_core::Quadrotor::new(*p).py()?;
    let k = q.coefficients();
    let constants = [
        ("a1", k.a1),
        ("a2", k.a2),
        ("a3", k.a3),
        ("a4", k.a4),
        ("a5", k.a5),
        ("b1", k.b1),
        ("b2", k.b2),
        ("b3", k.b3),
    ];
    if let Some((name, v)) = constants.iter().find(|(_, v)| !v.is_finite()) {
        return Err(crate::errors::safb_error(format!(
            "the parameters give the model constant {name} = {v} (MODEL.md §2): every one must be finite"
        )));
    }
    let phi = safb_core::Estimates::true_values(&q).values;
    let representable = |v: &f64| *v == 0.0 || v.is_normal();
    if let Some((name, v)) = constants.iter().find(|(_, v)| !representable(v)) {
        return Err(crate::errors::safb_error(format!(
            "the parameters give the model constant {name} = {v:e} (MODEL.md §2), below the normal floats"
        )));
    }
    if let Some(i) = phi.iter().position(|v| !representable(v)) {
        return Err(crate::errors::safb_error(format!(
            "the parameters give the true estimate phi{} = {:e}: every one must be a finite, normal float",
            i + 1,
            phi.get(i).copied().unwrap_or(f64::NAN)
        )));
    }
    Ok(())
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(
        signature = (
            *,
            gravity = Float(9.81),
            mass = Float(0.65),
            arm_length = Float(0.23),
            inertia_x = Float(7.5e-3),
            inertia_y = Float(7.5e-3),
            inertia_z = Float(1.3e-3),
            rotor_inertia = Float(6.5e-5),
            thrust_factor = Float(3.13e-5),
            drag_factor = Float(7.5e-7),
            max_rotor_speed = None,
        ),
        text_signature = "(*, gravity=9.81, mass=0.65, arm_length=0.23, inertia_x=7.5e-3, inertia_y=7.5e-3, \
                          inertia_z=1.3e-3, rotor_inertia=6.5e-5, thrust_factor=3.13e-5, drag_factor=7.5e-7, \
                          max_rotor_speed=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gravity: Float,
        mass: Float,
        arm_length: Float,
        inertia_x: Float,
        inertia_y: Float,
        inertia_z: Float,
        rotor_inertia: Float,
        thrust_factor: Float,
        drag_factor: Float,
        max_rotor_speed: Option<Float>,
    ) -> PyResult<Self> {
        Self::new_checked(Params {
            gravity: gravity.0,
            mass: mass.0,
            arm_length: arm_length.0,
            inertia_x: inertia_x.0,
            inertia_y: inertia_y.0,
            inertia_z: inertia_z.0,
            rotor_inertia: rotor_inertia.0,
            thrust_factor: thrust_factor.0,
            drag_factor: drag_factor.0,
            max_rotor_speed: max_rotor_speed.map(f64::from),
        })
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
    fn with_thrust_to_weight(&self, ratio: Float) -> PyResult<Self> {
        let ratio = ratio.0;
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(crate::errors::value_error(format!("ratio is {ratio}: it must be finite and > 0")));
        }
        Self::new_checked(self.inner.with_thrust_to_weight(ratio))
    }

    /// A copy with the given fields replaced (same keywords as the constructor).
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = self.inner;
        if let Some(changes) = changes {
            for (key, value) in changes.iter() {
                let name: String = key.extract()?;
                if name == "max_rotor_speed" {
                    p.max_rotor_speed =
                        if value.is_none() { None } else { Some(Float::from_any(&value, "max_rotor_speed")?) };
                } else if let Some(slot) = param_mut(&mut p, &name) {
                    *slot = Float::from_any(&value, &name)?;
                } else {
                    return Err(type_error(format!(
                        "Params has no field {name:?}; fields: {}, max_rotor_speed",
                        PARAM_NAMES.join(", ")
                    )));
                }
            }
        }
        Self::new_checked(p)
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

    /// The fields as a dict (the constructor's keywords).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, value) in PARAM_NAMES.iter().zip(param_values(&self.inner)) {
            d.set_item(name, value)?;
        }
        d.set_item("max_rotor_speed", self.inner.max_rotor_speed)?;
        Ok(d)
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok(newargs(self.to_dict(py)?))
    }

    /// `repr(self)`: the constructor call that rebuilds it.
    pub fn __repr__(&self) -> String {
        let mut parts: Vec<String> =
            PARAM_NAMES.iter().zip(param_values(&self.inner)).map(|(n, v)| format!("{n}={}", py_float(v))).collect();
        parts.push(format!("max_rotor_speed={}", self.inner.max_rotor_speed.map_or("None".into(), py_float)));
        format!("Params({})", parts.join(", "))
    }
}

// --------------------------------------------------------------------------------------------
// Gains

/// The gains of the paper's law: rate gains c1…c8 and adaptation gains γ1…γ10.
///
/// `c[0]` is c1 … `c[7]` is c8; the paper's law uses c2 (roll), c4 (pitch),
/// c6 (yaw), c8 (altitude). Defaults: `Gains.paper_pitch_yaw()`.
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
        let d = PyDict::new(py);
        d.set_item("c", self.inner.c_vector().to_vec())?;
        d.set_item("gamma", self.inner.adaptation.to_vec())?;
        Ok(newargs(d))
    }

    /// `repr(self)`: the constructor call that rebuilds it.
    pub fn __repr__(&self) -> String {
        format!("Gains(c={}, gamma={})", py_list(&self.inner.c_vector()), py_list(&self.inner.adaptation))
    }
}

// --------------------------------------------------------------------------------------------
// Setpoint

/// Constant set-points φ_d, θ_d, ψ_d [rad] and z_d [m] (default all zero).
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
        signature = (*, roll = Float(0.0), pitch = Float(0.0), yaw = Float(0.0), altitude = Float(0.0)),
        text_signature = "(*, roll=0.0, pitch=0.0, yaw=0.0, altitude=0.0)"
    )]
    fn new(roll: Float, pitch: Float, yaw: Float, altitude: Float) -> PyResult<Self> {
        let inner = Setpoint { roll: roll.0, pitch: pitch.0, yaw: yaw.0, altitude: altitude.0 };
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
        let d = PyDict::new(py);
        let s = &self.inner;
        d.set_item("roll", s.roll)?;
        d.set_item("pitch", s.pitch)?;
        d.set_item("yaw", s.yaw)?;
        d.set_item("altitude", s.altitude)?;
        Ok(newargs(d))
    }

    /// `repr(self)`: the constructor call that rebuilds it.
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
/// (φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ). `numpy.asarray(state)` is `to_paper()`.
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

    /// From the paper's 12-vector x1…x12.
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
        let d = PyDict::new(py);
        let s = &self.inner;
        d.set_item("attitude", s.attitude.as_slice().to_vec())?;
        d.set_item("rates", s.rates.as_slice().to_vec())?;
        d.set_item("position", s.position.as_slice().to_vec())?;
        d.set_item("velocity", s.velocity.as_slice().to_vec())?;
        Ok(newargs(d))
    }

    /// `repr(self)`: the constructor call that rebuilds it.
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
