//! `Airframe` and `Mix`: a real airframe (MODEL.md §9.2), its allocation,
//! the desaturating mixer and the gains of §9.4's rule, for a caller that
//! flies the laws in its own loop (`safb.integrations.rotorpy`).

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use safb_core::{Airframe, AirframeSpec, Mix, Mixer, Params, PidGains, TrackingGains};

use crate::convert::{array1, finite_vector, section, section_dict};
use crate::errors::{runtime_error, CoreResultExt};
use crate::tracking::PyTrackingGains;
use crate::types::{py_float, PyParams};

/// A quadrotor airframe (MODEL.md §9.2): four rotors (position in the body
/// frame, x forward, y left, z up; spin s = ±1, the sign of the rotor's
/// reaction torque s k_m Ω² on the body), k_f, k_m, the rotor-speed
/// limits, the motor time constant, the drag coefficients, mass and
/// inertia. Validated on construction. Frozen, compared by value.
///
/// Parameters
/// ----------
/// **fields
///     The `[airframe]` section of a scenario file: ``preset`` ("paper",
///     "crazyflie" or "quadx_1kg", default "paper") and any field laid over
///     it — gravity, mass, inertia (3), rotor_inertia, rotor (four dicts of
///     position (3) and spin), thrust_coefficient, moment_coefficient,
///     min_rotor_speed, max_rotor_speed, motor_time_constant, rotor_drag,
///     induced_drag, translational_lift, flapping, parasitic_drag (3).
///
/// Raises
/// ------
/// TypeError
///     An unknown field or a value of the wrong type.
/// SafbError
///     A value the core refuses (the message names it): a non-positive mass
///     or inertia, a degenerate rotor geometry, …
#[pyclass(name = "Airframe", module = "safb", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyAirframe {
    /// Validated.
    pub inner: Airframe<f64>,
    /// Built from `inner` (its validation passed).
    mixer: Mixer<f64>,
}

#[pymethods]
impl PyAirframe {
    #[new]
    #[pyo3(signature = (**fields))]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let spec: AirframeSpec<f64> = match fields {
            Some(d) => section(d.as_any(), AirframeSpec::default(), "airframe")?,
            None => AirframeSpec::default(),
        };
        let inner = spec.airframe(&Params::paper()).py()?;
        let mixer = Mixer::new(&inner).py()?;
        Ok(Self { inner, mixer })
    }

    /// Every field, the constructor's keywords: ``Airframe(**a.to_dict()) == a``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &AirframeSpec::of(&self.inner))
    }

    /// What the paper's laws take: mass, inertia, k_f, k_m as b, d, Ωmax,
    /// and the largest roll lever as the arm (U2 = τx/L; a/√2 on an X frame).
    #[getter]
    fn params(&self) -> PyResult<PyParams> {
        PyParams::new_checked(self.inner.params())
    }

    /// MODEL.md §9.4's tracking gains for this airframe (`TrackingGains::for_airframe`).
    fn tracking_gains(&self) -> PyResult<PyTrackingGains> {
        Ok(PyTrackingGains { inner: TrackingGains::for_airframe(&self.inner).py()? })
    }

    /// MODEL.md §9.4's PID gains for this airframe, a dict (`PidGains::for_airframe`).
    fn pid_gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &PidGains::for_airframe(&self.inner).py()?)
    }

    /// A, the 4 × 4 allocation matrix: (T, τx, τy, τz) = A·(Ω1², …, Ω4²);
    /// column i is (k_f, k_f r_i,y, −k_f r_i,x, s_i k_m).
    #[getter]
    fn allocation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = self.mixer.allocation();
        let rows: Vec<Vec<f64>> = (0..4).map(|i| a.row(i).iter().copied().collect()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| runtime_error(e.to_string()))
    }

    /// The largest thrust, 4 k_f Ωmax² [N].
    #[getter]
    fn max_thrust(&self) -> f64 {
        self.inner.max_thrust()
    }

    /// 4 k_f Ωmax² / (m g).
    #[getter]
    fn thrust_to_weight(&self) -> f64 {
        self.inner.thrust_to_weight()
    }

    /// √(m g / 4 k_f) [rad/s].
    #[getter]
    fn hover_rotor_speed(&self) -> f64 {
        self.inner.hover_rotor_speed()
    }

    /// The `wrench` w = (T [N], τx, τy, τz [N·m]) through the mixer: squared
    /// speeds clipped into [Ω²min, Ω²max] with PX4's desaturation order,
    /// the wrench they deliver and which axes saturated.
    fn mix(&self, wrench: &Bound<'_, PyAny>) -> PyResult<PyMix> {
        let w = finite_vector::<4>(wrench, "wrench")?;
        Ok(PyMix { inner: self.mixer.mix(&w.into()) })
    }

    /// The wrench A·Ω² (T [N], τx, τy, τz [N·m]) that `rotor_speeds` Ω1…Ω4 [rad/s] give.
    fn wrench_of<'py>(&self, py: Python<'py>, rotor_speeds: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = nalgebra::Vector4::from(finite_vector::<4>(rotor_speeds, "rotor_speeds")?);
        Ok(array1(py, self.mixer.wrench_of(&s.component_mul(&s)).as_slice()))
    }

    /// Ωr = Σ s_i Ω_i of `rotor_speeds` Ω1…Ω4 [rad/s] (the gyroscopic term's residual speed).
    fn residual_speed(&self, rotor_speeds: &Bound<'_, PyAny>) -> PyResult<f64> {
        let s = nalgebra::Vector4::from(finite_vector::<4>(rotor_speeds, "rotor_speeds")?);
        Ok(self.mixer.residual_speed(&s.component_mul(&s)))
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!(
            "Airframe(mass={}, inertia=[{}, {}, {}], thrust_coefficient={}, max_rotor_speed={}, \
             motor_time_constant={})",
            py_float(a.mass),
            py_float(a.inertia.x),
            py_float(a.inertia.y),
            py_float(a.inertia.z),
            py_float(a.thrust_coefficient),
            py_float(a.max_rotor_speed),
            py_float(a.motor_time_constant)
        )
    }
}

/// What the mixer gives for a wrench (`Airframe.mix`).
#[pyclass(name = "Mix", module = "safb", frozen)]
pub struct PyMix {
    inner: Mix<f64>,
}

#[pymethods]
impl PyMix {
    /// Ω1²…Ω4² commanded, each in [Ω²min, Ω²max] [rad²/s²].
    #[getter]
    fn speeds_squared<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.speeds_squared.as_slice())
    }
    /// Ω1…Ω4 commanded [rad/s].
    #[getter]
    fn rotor_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.speeds_squared.map(|s| s.max(0.0).sqrt()).as_slice())
    }
    /// The wrench those speeds deliver (T [N], τx, τy, τz [N·m]).
    #[getter]
    fn wrench<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.wrench.as_slice())
    }
    /// Which axes saturated (thrust, roll, pitch, yaw): what `Tracking.adapt(saturation=…)` takes.
    #[getter]
    fn saturation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.saturation)
    }
    fn __repr__(&self) -> String {
        let w = &self.inner.wrench;
        format!(
            "Mix(wrench=[{}, {}, {}, {}], saturated={})",
            py_float(w.x),
            py_float(w.y),
            py_float(w.z),
            py_float(w.w),
            if self.inner.saturation.any() { "True" } else { "False" }
        )
    }
}
