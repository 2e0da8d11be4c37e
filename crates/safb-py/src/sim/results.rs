//! The result classes, `SimulationResult` and `BatchResult`, each from
//! one table of its fields.
//!
//! Each class's struct is written once, inside `result_class!`, which
//! also gives it `FIELDS`, the names of its fields in order. Every field is
//! a keyword of the constructor and an attribute of the same name, so
//! `to_dict` (and with it pickling), `__eq__`, `__repr__` and
//! `BatchResult`'s indexing all go through `FIELDS` and the attributes.
//! The arrays are held read-only: a result is a value.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

use numpy::ndarray::Dimension;
use numpy::{
    Element, PyArray, PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyList, PySlice, PyTuple};
use pyo3::IntoPyObjectExt;
use safb_core::{Estimates, MetricsSummary, State};

use super::csv::csv;
use super::{NA, NQ, NR, NU, NW, NX};
use crate::errors::{index_error, os_error, type_error, value_error};
use crate::types::{py_float, py_list, PyState};

/// A result class: its struct as written, and `FIELDS`, the names of its
/// fields in order (the constructor's keywords, the attributes).
macro_rules! result_class {
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$fmeta:meta])* $field:ident: $ty:ty,)* }) => {
        $(#[$meta])*
        pub struct $name { $($(#[$fmeta])* $field: $ty,)* }

        impl $name {
            /// The fields in order: the constructor's keywords, the attributes.
            const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];
        }
    };
}

/// Where and why a run kept with `on_error="truncate"` stopped.
#[derive(Clone, Debug)]
pub(super) struct RunStop {
    /// The tick that failed, k.
    pub(super) tick: usize,
    /// k·dt [s].
    pub(super) time: f64,
    /// The core's message.
    pub(super) error: String,
}

// --------------------------------------------------------------------------------------------
// What both classes share

/// Whose arrays a result is made of.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Arrays {
    /// Made by the run for this result: frozen themselves, so that their
    /// writeable flag cannot be turned back on.
    Fresh,
    /// The caller's (the constructors'): held through read-only views,
    /// the caller's arrays left writeable.
    Given,
}

/// `array` held read-only (see [`Arrays`]).
fn read_only<T: Element, D: Dimension>(array: Bound<'_, PyArray<T, D>>, arrays: Arrays) -> PyResult<Py<PyArray<T, D>>> {
    let held = match arrays {
        Arrays::Fresh => array.into_any(),
        Arrays::Given => array.call_method0("view")?,
    };
    held.getattr("flags")?.setattr("writeable", false)?;
    Ok(held.cast_into::<PyArray<T, D>>()?.unbind())
}

/// A rigid body's `quaternion` and `body_rates`.
pub(super) type BodyArrays<'py, A> = (Bound<'py, A>, Bound<'py, A>);

/// `quaternion` and `body_rates` together, or neither.
fn body_arg<A>(quaternion: Option<A>, body_rates: Option<A>) -> PyResult<Option<(A, A)>> {
    match (quaternion, body_rates) {
        (Some(q), Some(w)) => Ok(Some((q, w))),
        (None, None) => Ok(None),
        _ => Err(value_error("quaternion and body_rates come together (a rigid body's run) or not at all")),
    }
}

fn borrow_error(e: numpy::BorrowError) -> PyErr {
    value_error(e.to_string())
}

/// The fields of `obj` as a dict of the constructor's keywords.
fn fields_dict<'py>(obj: &Bound<'py, PyAny>, fields: &[&str]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(obj.py());
    for &name in fields {
        d.set_item(name, obj.getattr(name)?)?;
    }
    Ok(d)
}

/// Whether every field of `a` and `b` holds the same values.
fn fields_equal(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>, fields: &[&str]) -> PyResult<bool> {
    for &name in fields {
        if !same(&a.getattr(name)?, &b.getattr(name)?)? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Equal floats, NaN equal to NaN (as pickling keeps it).
fn same_float(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// Whether two field values are the same: arrays of one shape and dtype
/// with equal items, dicts, lists and tuples item by item, floats equal
/// (NaN to NaN: a run without a rotor limit scores `peak_rotor_fraction`
/// NaN), None only to None (an array against None: not the same), anything
/// else by `==`.
fn same(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<bool> {
    if a.is_none() || b.is_none() {
        return Ok(a.is_none() && b.is_none());
    }
    if let (Ok(x), Ok(y)) = (a.cast::<PyUntypedArray>(), b.cast::<PyUntypedArray>()) {
        if x.shape() != y.shape() || !x.dtype().is_equiv_to(&y.dtype()) {
            return Ok(false);
        }
        if let (Ok(x), Ok(y)) = (x.cast::<PyArrayDyn<f64>>(), y.cast::<PyArrayDyn<f64>>()) {
            let (x, y) = (x.try_readonly().map_err(borrow_error)?, y.try_readonly().map_err(borrow_error)?);
            return Ok(x.as_array().iter().zip(y.as_array().iter()).all(|(p, q)| same_float(*p, *q)));
        }
        // Ints and bools: equal item by item.
        return a.rich_compare(b, pyo3::basic::CompareOp::Eq)?.call_method0("all")?.is_truthy();
    }
    if let (Ok(x), Ok(y)) = (a.cast::<PyFloat>(), b.cast::<PyFloat>()) {
        return Ok(same_float(x.value(), y.value()));
    }
    if let (Ok(x), Ok(y)) = (a.cast::<PyDict>(), b.cast::<PyDict>()) {
        if x.len() != y.len() {
            return Ok(false);
        }
        for (key, value) in x.iter() {
            match y.get_item(&key)? {
                Some(other) if same(&value, &other)? => {}
                _ => return Ok(false),
            }
        }
        return Ok(true);
    }
    if let (Some(x), Some(y)) = (items(a), items(b)) {
        if x.len() != y.len() {
            return Ok(false);
        }
        for (p, q) in x.iter().zip(&y) {
            if !same(p, q)? {
                return Ok(false);
            }
        }
        return Ok(true);
    }
    a.eq(b)
}

/// The items of a list or a tuple.
fn items<'py>(v: &Bound<'py, PyAny>) -> Option<Vec<Bound<'py, PyAny>>> {
    if let Ok(l) = v.cast::<PyList>() {
        Some(l.iter().collect())
    } else {
        v.cast::<PyTuple>().ok().map(|t| t.iter().collect())
    }
}

/// `, x: (R, 12), u: (R, 4), …`: every array field of two or more
/// dimensions, by its shape, for `__repr__`.
fn shapes(obj: &Bound<'_, PyAny>, fields: &[&str]) -> PyResult<String> {
    let mut text = String::new();
    for &name in fields {
        if let Ok(a) = obj.getattr(name)?.cast::<PyUntypedArray>() {
            if a.ndim() >= 2 {
                let _ = write!(text, ", {name}: {}", a.getattr("shape")?.repr()?);
            }
        }
    }
    Ok(text)
}

/// A result's `metrics=` argument: None or an empty dict (no scores), or
/// a whole metrics dict.
fn metrics_arg(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<MetricsSummary>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) if o.cast::<PyDict>().is_ok_and(PyDictMethods::is_empty) => Ok(None),
        Some(o) => crate::metrics::from_dict(o, what).map(Some),
    }
}

/// A run's scores as a new dict (empty without them).
fn metrics_dict<'py>(py: Python<'py>, m: Option<&MetricsSummary>) -> PyResult<Bound<'py, PyDict>> {
    match m {
        Some(m) => crate::metrics::to_dict(py, m),
        None => Ok(PyDict::new(py)),
    }
}

/// The estimate names of a result: given (a sequence of str), else the
/// paper law's ten.
fn names_arg(names: Option<Vec<String>>) -> Vec<String> {
    names.unwrap_or_else(|| Estimates::<f64>::NAMES.iter().map(ToString::to_string).collect())
}

/// A result's `stopped=` argument: None, or a dict of `tick`, `t`, `error`.
fn stopped_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<RunStop>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let d = obj.cast::<PyDict>().map_err(|_| type_error("stopped must be None or a dict of tick, t, error"))?;
    let get = |key: &str| {
        d.get_item(key)?.ok_or_else(|| type_error(format!("stopped must have the key {key:?} (tick, t, error)")))
    };
    let tick: usize = get("tick")?.extract().map_err(|_| type_error("stopped[\"tick\"] must be an int >= 0"))?;
    let time = crate::convert::Float::from_any(&get("t")?, "stopped[\"t\"]")?;
    let error: String = get("error")?.extract().map_err(|_| type_error("stopped[\"error\"] must be a str"))?;
    Ok(Some(RunStop { tick, time, error }))
}

fn expect_shape(name: &str, got: &[usize], want: &[usize]) -> PyResult<()> {
    if got == want {
        Ok(())
    } else {
        Err(value_error(format!("{name} must have shape {want:?}, got {got:?}")))
    }
}

// --------------------------------------------------------------------------------------------
// SimulationResult

result_class! {
    /// One run's recorded rows, time-major: row r of every array is tick
    /// `k[r]` (with every tick recorded, R = N + 1 and row k is the CSV's
    /// row k). The arrays are read-only; the object is frozen, compares
    /// by value (`==`) and pickles.
    ///
    /// Parameters
    /// ----------
    /// t : numpy.ndarray of float64, shape (R,)
    ///     t_k, seconds.
    /// k : numpy.ndarray of int64, shape (R,)
    ///     The tick index of each row.
    /// x : numpy.ndarray of float64, shape (R, 12)
    ///     x_k in the paper's order x1…x12.
    /// u : numpy.ndarray of float64, shape (R, 4)
    ///     Ū_k = U1…U4 applied over t_k to t_k + dt (on the last row: what
    ///     the law computes).
    /// estimates : numpy.ndarray of float64, shape (R, E)
    ///     The estimates U_k was computed with, in the order of
    ///     `estimate_names`.
    /// omega_r : numpy.ndarray of float64, shape (R,)
    ///     Ωr_k, applied over the previous interval, rad/s.
    /// saturated : numpy.ndarray of bool, shape (R,)
    ///     Whether the rotors clipped U_k.
    /// estimate_names : sequence of str, optional
    ///     The names of the E estimate columns (default: the paper law's
    ///     phi1…phi10; the tracking law adds d_phi, d_theta, d_psi).
    /// reference : numpy.ndarray of float64, shape (R, 3), optional
    ///     The unshaped reference position at t_k, metres (None: the law
    ///     tracks none).
    /// quaternion : numpy.ndarray of float64, shape (R, 4), optional
    ///     On a rigid body, its attitude q = (w, x, y, z), the unit
    ///     quaternion of R = Rz(ψ)·Ry(θ)·Rx(φ), body → inertial (None: the
    ///     paper's plant, which has none). Given with `body_rates`.
    /// body_rates : numpy.ndarray of float64, shape (R, 3), optional
    ///     On a rigid body, ω = (p, q, r), rad/s, body axes: x's Euler-angle
    ///     rates are W(η)·ω (None: the paper's plant).
    /// attitude_setpoint : numpy.ndarray of float64, shape (R, 3), optional
    ///     η_d = (φ_d, θ_d, ψ_d), rad, the attitude U_k's channels tracked
    ///     (the command's `attitude_setpoint`; the paper law's constant
    ///     set-point) (None: a law without one).
    /// metrics : dict, optional
    ///     The run's scores (as `metrics` returns them); None or empty for
    ///     none.
    /// stopped : dict, optional
    ///     Where a run kept with `on_error="truncate"` stopped: `tick`,
    ///     `t`, `error` (None: it ran to the end).
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     An array of the wrong shape, or a metrics dict with a missing or
    ///     unknown key.
    /// TypeError
    ///     An array of the wrong dtype, or a value of the wrong type.
    #[pyclass(name = "SimulationResult", module = "safb", frozen)]
    pub struct PySimulationResult {
        /// t_k [s].
        #[pyo3(get)]
        t: Py<PyArray1<f64>>,
        /// k, the tick index of each row.
        #[pyo3(get)]
        k: Py<PyArray1<i64>>,
        /// x_k in the paper's order x1…x12, (R, 12).
        #[pyo3(get)]
        x: Py<PyArray2<f64>>,
        /// Ū_k = U1…U4 applied over [t_k, t_k + dt), (R, 4).
        #[pyo3(get)]
        u: Py<PyArray2<f64>>,
        /// The estimates U_k was computed with, (R, E), in the order of `estimate_names`.
        #[pyo3(get)]
        estimates: Py<PyArray2<f64>>,
        /// Ωr_k, applied over the previous interval [rad/s], (R,).
        #[pyo3(get)]
        omega_r: Py<PyArray1<f64>>,
        /// Whether the rotors clipped U_k, (R,).
        #[pyo3(get)]
        saturated: Py<PyArray1<bool>>,
        /// The names of the estimates' columns.
        estimate_names: Vec<String>,
        /// The unshaped reference position at t_k [m], (R, 3) (None: the law tracks none).
        #[pyo3(get)]
        reference: Option<Py<PyArray2<f64>>>,
        /// A rigid body's attitude q = (w, x, y, z), body → inertial, (R, 4) (None: the paper's plant).
        #[pyo3(get)]
        quaternion: Option<Py<PyArray2<f64>>>,
        /// A rigid body's body rates ω = (p, q, r) [rad/s], (R, 3) (None: the paper's plant).
        #[pyo3(get)]
        body_rates: Option<Py<PyArray2<f64>>>,
        /// η_d = (φ_d, θ_d, ψ_d) [rad], the attitude U_k's channels tracked, (R, 3) (None: a law without one).
        #[pyo3(get)]
        attitude_setpoint: Option<Py<PyArray2<f64>>>,
        /// The run's scores over every tick (None: a result built without them).
        metrics: Option<MetricsSummary>,
        /// Where a run kept with `on_error="truncate"` stopped (None: it ran to the end).
        stopped: Option<RunStop>,
    }
}

impl PySimulationResult {
    /// Checks the shapes and wraps, every array held read-only (see [`Arrays`]).
    // The summary moves into the result.
    #[allow(clippy::too_many_arguments, clippy::large_types_passed_by_value)]
    pub(super) fn checked(
        t: Bound<'_, PyArray1<f64>>,
        k: Bound<'_, PyArray1<i64>>,
        x: Bound<'_, PyArray2<f64>>,
        u: Bound<'_, PyArray2<f64>>,
        estimates: Bound<'_, PyArray2<f64>>,
        omega_r: Bound<'_, PyArray1<f64>>,
        saturated: Bound<'_, PyArray1<bool>>,
        estimate_names: Vec<String>,
        reference: Option<Bound<'_, PyArray2<f64>>>,
        body: Option<BodyArrays<'_, PyArray2<f64>>>,
        attitude_setpoint: Option<Bound<'_, PyArray2<f64>>>,
        metrics: Option<MetricsSummary>,
        stopped: Option<RunStop>,
        arrays: Arrays,
    ) -> PyResult<Self> {
        let r = t.len();
        expect_shape("k", k.shape(), &[r])?;
        expect_shape("x", x.shape(), &[r, NX])?;
        expect_shape("u", u.shape(), &[r, NU])?;
        expect_shape("estimates", estimates.shape(), &[r, estimate_names.len()])?;
        expect_shape("omega_r", omega_r.shape(), &[r])?;
        expect_shape("saturated", saturated.shape(), &[r])?;
        if let Some(rf) = &reference {
            expect_shape("reference", rf.shape(), &[r, NR])?;
        }
        if let Some((q, w)) = &body {
            expect_shape("quaternion", q.shape(), &[r, NQ])?;
            expect_shape("body_rates", w.shape(), &[r, NW])?;
        }
        if let Some(a) = &attitude_setpoint {
            expect_shape("attitude_setpoint", a.shape(), &[r, NA])?;
        }
        let (quaternion, body_rates) = body.unzip();
        Ok(Self {
            t: read_only(t, arrays)?,
            k: read_only(k, arrays)?,
            x: read_only(x, arrays)?,
            u: read_only(u, arrays)?,
            estimates: read_only(estimates, arrays)?,
            omega_r: read_only(omega_r, arrays)?,
            saturated: read_only(saturated, arrays)?,
            estimate_names,
            reference: reference.map(|r| read_only(r, arrays)).transpose()?,
            quaternion: quaternion.map(|q| read_only(q, arrays)).transpose()?,
            body_rates: body_rates.map(|w| read_only(w, arrays)).transpose()?,
            attitude_setpoint: attitude_setpoint.map(|a| read_only(a, arrays)).transpose()?,
            metrics,
            stopped,
        })
    }
}

#[pymethods]
impl PySimulationResult {
    #[new]
    #[pyo3(signature = (*, t, k, x, u, estimates, omega_r, saturated, estimate_names = None, reference = None, quaternion = None, body_rates = None, attitude_setpoint = None, metrics = None, stopped = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        t: Bound<'_, PyArray1<f64>>,
        k: Bound<'_, PyArray1<i64>>,
        x: Bound<'_, PyArray2<f64>>,
        u: Bound<'_, PyArray2<f64>>,
        estimates: Bound<'_, PyArray2<f64>>,
        omega_r: Bound<'_, PyArray1<f64>>,
        saturated: Bound<'_, PyArray1<bool>>,
        estimate_names: Option<Vec<String>>,
        reference: Option<Bound<'_, PyArray2<f64>>>,
        quaternion: Option<Bound<'_, PyArray2<f64>>>,
        body_rates: Option<Bound<'_, PyArray2<f64>>>,
        attitude_setpoint: Option<Bound<'_, PyArray2<f64>>>,
        metrics: Option<Bound<'_, PyAny>>,
        stopped: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let metrics = metrics_arg(metrics.as_ref(), "metrics")?;
        let stopped = stopped_arg(stopped.as_ref())?;
        let names = names_arg(estimate_names);
        let body = body_arg(quaternion, body_rates)?;
        Self::checked(
            t,
            k,
            x,
            u,
            estimates,
            omega_r,
            saturated,
            names,
            reference,
            body,
            attitude_setpoint,
            metrics,
            stopped,
            Arrays::Given,
        )
    }

    /// None for a run that reached its end; for one kept with
    /// `simulate(..., on_error="truncate")` after a tick failed, a dict:
    /// `tick` (the tick that failed, k; the rows end at tick k − 1 or
    /// before), `t` (k·dt, seconds) and `error` (the core's message). A run
    /// whose rows are finite but whose scores overflowed keeps every row,
    /// `tick` = N, and no `metrics`.
    #[getter]
    fn stopped<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.stopped
            .as_ref()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("tick", s.tick)?;
                d.set_item("t", s.time)?;
                d.set_item("error", &s.error)?;
                Ok(d)
            })
            .transpose()
    }

    /// The run's scores over every tick (recorded or not), as a new dict
    /// keyed by the core's `MetricsSummary` fields in SI units (m, rad, s;
    /// see MODEL.md §8): `position_rms`, `position_max`, `settling_time_band`,
    /// `overshoot_percent` (x, y, z), `effort`, `estimate_excursion`, …
    /// Empty for a result built without them.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        metrics_dict(py, self.metrics.as_ref())
    }

    /// The number of recorded rows, R.
    fn __len__(&self, py: Python<'_>) -> usize {
        self.t.bind(py).len()
    }

    /// The names of the `estimates` columns (phi1…phi10; the tracking law
    /// adds d_phi, d_theta, d_psi).
    #[getter]
    fn estimate_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.estimate_names)
    }

    /// The state of the last recorded row (the final state x_N).
    #[getter]
    fn final_state(&self, py: Python<'_>) -> PyResult<PyState> {
        let x = self.x.bind(py).try_readonly().map_err(borrow_error)?;
        let view = x.as_array();
        let last = view.rows().into_iter().next_back().ok_or_else(|| value_error("the result has no rows"))?;
        let mut a = [0.0; 12];
        a.iter_mut().zip(last.iter()).for_each(|(d, s)| *d = *s);
        Ok(PyState { inner: State::from_paper_array(a) })
    }

    /// The rows as CSV (Rust `{:?}` floats).
    ///
    /// The columns: `t,x1,…,x12,U1,…,U4`, then `ref_x,ref_y,ref_z` when
    /// the law tracks a reference, then the estimates by name (for the
    /// paper law exactly the reproduction CSV, `safb_core::CSV_HEADER`).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike, optional
    ///     The file to write; None returns the text.
    ///
    /// Returns
    /// -------
    /// str or None
    ///     The CSV text when `path` is None, else None.
    ///
    /// Raises
    /// ------
    /// OSError
    ///     The file cannot be written.
    #[pyo3(signature = (path = None))]
    fn to_csv(&self, py: Python<'_>, path: Option<PathBuf>) -> PyResult<Option<String>> {
        let t = self.t.bind(py).try_readonly().map_err(borrow_error)?;
        let x = self.x.bind(py).try_readonly().map_err(borrow_error)?;
        let u = self.u.bind(py).try_readonly().map_err(borrow_error)?;
        let e = self.estimates.bind(py).try_readonly().map_err(borrow_error)?;
        let rf = match &self.reference {
            Some(r) => Some(r.bind(py).try_readonly().map_err(borrow_error)?),
            None => None,
        };
        let text = csv(
            t.as_array(),
            x.as_array(),
            u.as_array(),
            rf.as_ref().map(|r| r.as_array()),
            e.as_array(),
            &self.estimate_names,
        );
        match path {
            None => Ok(Some(text)),
            Some(p) => {
                let io = |err: std::io::Error| os_error(&p, err);
                let mut f = std::io::BufWriter::new(std::fs::File::create(&p).map_err(io)?);
                f.write_all(text.as_bytes()).map_err(io)?;
                f.flush().map_err(io)?;
                Ok(None)
            }
        }
    }

    /// The fields as a dict of the constructor's keywords (the arrays
    /// themselves, read-only, not copies).
    ///
    /// Returns
    /// -------
    /// dict
    ///     `SimulationResult(**result.to_dict()) == result`.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        fields_dict(slf.as_any(), Self::FIELDS)
    }

    fn __getnewargs_ex__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(slf.py()), Self::to_dict(slf)?))
    }

    fn __eq__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = slf.py();
        if !other.is_instance_of::<Self>() {
            return Ok(py.NotImplemented());
        }
        fields_equal(slf.as_any(), other, Self::FIELDS)?.into_py_any(py)
    }

    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        let py = slf.py();
        let this = slf.get();
        let t = this.t.bind(py);
        let r = t.len();
        let span = match (t.get_owned(0), r.checked_sub(1).and_then(|i| t.get_owned(i))) {
            (Some(a), Some(b)) => format!("{}..{} s", py_float(a), py_float(b)),
            _ => "empty".into(),
        };
        let final_attitude = this.final_state(py).map(|s| py_list(s.inner.attitude.as_slice())).unwrap_or_default();
        let clipped = this.saturated.bind(py).try_readonly().map_or(0, |s| s.as_array().iter().filter(|&&v| v).count());
        let stopped = match &this.stopped {
            Some(s) => format!(", stopped at tick {}", s.tick),
            None => String::new(),
        };
        Ok(format!(
            "SimulationResult(rows={r}, t={span}{}, final attitude={final_attitude}, saturated rows={clipped}{stopped})",
            shapes(slf.as_any(), Self::FIELDS)?
        ))
    }
}

// --------------------------------------------------------------------------------------------
// BatchResult

result_class! {
    /// M runs of one law stacked, run-major then time-major: `x[i, r]` is
    /// run i at tick `k[r]`. `t` and `k` are shared by every run.
    /// `batch[i]` (negative counts from the end) is run i as a
    /// `SimulationResult`, `batch[i:j]` (any slice) those runs as a
    /// `BatchResult`, each a copy. The arrays are read-only; the object is
    /// frozen, compares by value (`==`) and pickles.
    ///
    /// Parameters
    /// ----------
    /// t : numpy.ndarray of float64, shape (R,)
    ///     t_k, seconds, shared by every run.
    /// k : numpy.ndarray of int64, shape (R,)
    ///     The recorded tick indices.
    /// x : numpy.ndarray of float64, shape (M, R, 12)
    ///     Each run's states in the paper's order.
    /// u : numpy.ndarray of float64, shape (M, R, 4)
    ///     Each run's applied inputs U1…U4.
    /// estimates : numpy.ndarray of float64, shape (M, R, E)
    ///     Each run's estimates, named by `estimate_names`.
    /// omega_r : numpy.ndarray of float64, shape (M, R)
    ///     Each run's Ωr, rad/s.
    /// saturated : numpy.ndarray of bool, shape (M, R)
    ///     Whether each run's rotors clipped.
    /// estimate_names : sequence of str, optional
    ///     The names of the E estimate columns (default: phi1…phi10).
    /// reference : numpy.ndarray of float64, shape (M, R, 3), optional
    ///     Each run's unshaped reference position, metres (None: the law
    ///     tracks none).
    /// quaternion : numpy.ndarray of float64, shape (M, R, 4), optional
    ///     On a rigid body, each run's attitude q = (w, x, y, z), body →
    ///     inertial (None: the paper's plant). Given with `body_rates`.
    /// body_rates : numpy.ndarray of float64, shape (M, R, 3), optional
    ///     On a rigid body, each run's body rates (p, q, r), rad/s.
    /// attitude_setpoint : numpy.ndarray of float64, shape (M, R, 3), optional
    ///     Each run's η_d = (φ_d, θ_d, ψ_d), rad (None: a law without one).
    /// metrics : sequence of dict, optional
    ///     Each run's scores, M dicts (None, or empty dicts, for none).
    /// errors : sequence of str or None, optional
    ///     Each run's error, M entries (default all None): a failed run's
    ///     message (`simulate_batch(errors="return")`), its metrics None.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     An array of the wrong shape, or not M metrics dicts or errors.
    /// TypeError
    ///     An array of the wrong dtype, or a value of the wrong type.
    #[pyclass(name = "BatchResult", module = "safb", frozen)]
    pub struct PyBatchResult {
        /// t_k [s], shared by every run.
        #[pyo3(get)]
        t: Py<PyArray1<f64>>,
        /// The recorded tick indices.
        #[pyo3(get)]
        k: Py<PyArray1<i64>>,
        /// x, (M, R, 12).
        #[pyo3(get)]
        x: Py<PyArray3<f64>>,
        /// Ū, (M, R, 4).
        #[pyo3(get)]
        u: Py<PyArray3<f64>>,
        /// The estimates, (M, R, E).
        #[pyo3(get)]
        estimates: Py<PyArray3<f64>>,
        /// Ωr, (M, R).
        #[pyo3(get)]
        omega_r: Py<PyArray2<f64>>,
        /// Clipped, (M, R).
        #[pyo3(get)]
        saturated: Py<PyArray2<bool>>,
        /// The names of the estimates' columns.
        estimate_names: Vec<String>,
        /// The reference position, (M, R, 3), or None.
        #[pyo3(get)]
        reference: Option<Py<PyArray3<f64>>>,
        /// A rigid body's attitude q = (w, x, y, z), (M, R, 4), or None.
        #[pyo3(get)]
        quaternion: Option<Py<PyArray3<f64>>>,
        /// A rigid body's body rates (p, q, r) [rad/s], (M, R, 3), or None.
        #[pyo3(get)]
        body_rates: Option<Py<PyArray3<f64>>>,
        /// The attitude set-point η_d = (φ_d, θ_d, ψ_d) [rad], (M, R, 3), or None.
        #[pyo3(get)]
        attitude_setpoint: Option<Py<PyArray3<f64>>>,
        /// Each run's scores (None: built without them).
        metrics: Vec<Option<MetricsSummary>>,
        /// Each run's error (None: it flew to the end).
        errors: Vec<Option<String>>,
    }
}

/// The runs `batch[...]` selects.
enum Runs {
    /// `batch[i]`: one run, a `SimulationResult`.
    One(usize),
    /// `batch[slice]`: these runs, a `BatchResult`.
    Many(Vec<usize>),
}

impl Runs {
    /// The runs of `key` (an int, negative from the end, or a slice) among `m`.
    fn of(key: &Bound<'_, PyAny>, m: usize) -> PyResult<Self> {
        if let Ok(s) = key.cast::<PySlice>() {
            let m = isize::try_from(m).map_err(|_| index_error("too many runs"))?;
            let s = s.indices(m)?;
            let runs = (0..s.slicelength)
                .filter_map(|j| isize::try_from(j).ok())
                .filter_map(|j| usize::try_from(s.start + j * s.step).ok())
                .collect();
            return Ok(Runs::Many(runs));
        }
        if !key.is_instance_of::<PyInt>() && !key.hasattr("__index__")? {
            let got = key.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string());
            return Err(type_error(format!("BatchResult indices must be integers or slices, not {got}")));
        }
        let out_of_range = || index_error(format!("run {key} out of range for {m} runs"));
        let i: isize = key.call_method0("__index__")?.extract().map_err(|_| out_of_range())?;
        let idx = if i < 0 { i.checked_add_unsigned(m) } else { Some(i) };
        idx.and_then(|i| usize::try_from(i).ok()).filter(|&i| i < m).map(Runs::One).ok_or_else(out_of_range)
    }

    /// The runs' rows of a per-run field (an array along its first axis,
    /// a copy; the metrics list item by item).
    fn select<'py>(&self, value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let py = value.py();
        if value.is_none() {
            return Ok(value.clone());
        }
        if let Ok(tuple) = value.cast::<PyTuple>() {
            return match self {
                Runs::One(i) => tuple.get_item(*i),
                Runs::Many(runs) => {
                    Ok(PyTuple::new(py, runs.iter().map(|&i| tuple.get_item(i)).collect::<PyResult<Vec<_>>>()?)?
                        .into_any())
                }
            };
        }
        if let Ok(list) = value.cast::<PyList>() {
            return match self {
                Runs::One(i) => list.get_item(*i),
                Runs::Many(runs) => {
                    Ok(PyList::new(py, runs.iter().map(|&i| list.get_item(i)).collect::<PyResult<Vec<_>>>()?)?
                        .into_any())
                }
            };
        }
        let index = match self {
            Runs::One(i) => i.into_bound_py_any(py)?,
            Runs::Many(runs) => PyList::new(py, runs)?.into_any(),
        };
        let axis = PyDict::new(py);
        axis.set_item("axis", 0)?;
        // A copy no one else holds: frozen, as a run's own arrays are.
        let rows = value.call_method("take", (index,), Some(&axis))?;
        rows.getattr("flags")?.setattr("writeable", false)?;
        Ok(rows)
    }
}

impl PyBatchResult {
    /// The fields every run shares: kept whole by `batch[...]`.
    const SHARED: [&'static str; 3] = ["t", "k", "estimate_names"];

    /// Checks the shapes and wraps, every array held read-only (see [`Arrays`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn checked(
        t: Bound<'_, PyArray1<f64>>,
        k: Bound<'_, PyArray1<i64>>,
        x: Bound<'_, PyArray3<f64>>,
        u: Bound<'_, PyArray3<f64>>,
        estimates: Bound<'_, PyArray3<f64>>,
        omega_r: Bound<'_, PyArray2<f64>>,
        saturated: Bound<'_, PyArray2<bool>>,
        estimate_names: Vec<String>,
        reference: Option<Bound<'_, PyArray3<f64>>>,
        body: Option<BodyArrays<'_, PyArray3<f64>>>,
        attitude_setpoint: Option<Bound<'_, PyArray3<f64>>>,
        metrics: Vec<Option<MetricsSummary>>,
        errors: Vec<Option<String>>,
        arrays: Arrays,
    ) -> PyResult<Self> {
        let r = t.len();
        let m = x.shape().first().copied().unwrap_or(0);
        expect_shape("k", k.shape(), &[r])?;
        expect_shape("x", x.shape(), &[m, r, NX])?;
        expect_shape("u", u.shape(), &[m, r, NU])?;
        expect_shape("estimates", estimates.shape(), &[m, r, estimate_names.len()])?;
        expect_shape("omega_r", omega_r.shape(), &[m, r])?;
        expect_shape("saturated", saturated.shape(), &[m, r])?;
        if let Some(rf) = &reference {
            expect_shape("reference", rf.shape(), &[m, r, NR])?;
        }
        if let Some((q, w)) = &body {
            expect_shape("quaternion", q.shape(), &[m, r, NQ])?;
            expect_shape("body_rates", w.shape(), &[m, r, NW])?;
        }
        if let Some(a) = &attitude_setpoint {
            expect_shape("attitude_setpoint", a.shape(), &[m, r, NA])?;
        }
        let (quaternion, body_rates) = body.unzip();
        if metrics.len() != m {
            return Err(value_error(format!("metrics must have {m} dicts (one per run), got {}", metrics.len())));
        }
        if errors.len() != m {
            return Err(value_error(format!("errors must have {m} entries (one per run), got {}", errors.len())));
        }
        Ok(Self {
            t: read_only(t, arrays)?,
            k: read_only(k, arrays)?,
            x: read_only(x, arrays)?,
            u: read_only(u, arrays)?,
            estimates: read_only(estimates, arrays)?,
            omega_r: read_only(omega_r, arrays)?,
            saturated: read_only(saturated, arrays)?,
            estimate_names,
            reference: reference.map(|r| read_only(r, arrays)).transpose()?,
            quaternion: quaternion.map(|q| read_only(q, arrays)).transpose()?,
            body_rates: body_rates.map(|w| read_only(w, arrays)).transpose()?,
            attitude_setpoint: attitude_setpoint.map(|a| read_only(a, arrays)).transpose()?,
            metrics,
            errors,
        })
    }

    /// M, the number of runs.
    fn runs(&self, py: Python<'_>) -> usize {
        self.x.bind(py).shape().first().copied().unwrap_or(0)
    }
}

#[pymethods]
impl PyBatchResult {
    #[new]
    #[pyo3(signature = (*, t, k, x, u, estimates, omega_r, saturated, estimate_names = None, reference = None, quaternion = None, body_rates = None, attitude_setpoint = None, metrics = None, errors = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        t: Bound<'_, PyArray1<f64>>,
        k: Bound<'_, PyArray1<i64>>,
        x: Bound<'_, PyArray3<f64>>,
        u: Bound<'_, PyArray3<f64>>,
        estimates: Bound<'_, PyArray3<f64>>,
        omega_r: Bound<'_, PyArray2<f64>>,
        saturated: Bound<'_, PyArray2<bool>>,
        estimate_names: Option<Vec<String>>,
        reference: Option<Bound<'_, PyArray3<f64>>>,
        quaternion: Option<Bound<'_, PyArray3<f64>>>,
        body_rates: Option<Bound<'_, PyArray3<f64>>>,
        attitude_setpoint: Option<Bound<'_, PyArray3<f64>>>,
        metrics: Option<Vec<Bound<'_, PyAny>>>,
        errors: Option<Vec<Option<String>>>,
    ) -> PyResult<Self> {
        let m = x.shape().first().copied().unwrap_or(0);
        let metrics = match metrics {
            None => vec![None; m],
            Some(list) => list
                .iter()
                .enumerate()
                .map(|(i, d)| metrics_arg(Some(d), &format!("metrics[{i}]")))
                .collect::<PyResult<Vec<_>>>()?,
        };
        let names = names_arg(estimate_names);
        let body = body_arg(quaternion, body_rates)?;
        Self::checked(
            t,
            k,
            x,
            u,
            estimates,
            omega_r,
            saturated,
            names,
            reference,
            body,
            attitude_setpoint,
            metrics,
            errors.unwrap_or_else(|| vec![None; m]),
            Arrays::Given,
        )
    }

    /// Each run's scores, a list of M new dicts (as `SimulationResult.metrics`);
    /// None for a run that failed (see `errors`).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Vec<Option<Bound<'py, PyDict>>>> {
        self.metrics
            .iter()
            .zip(&self.errors)
            .map(|(m, e)| if e.is_some() { Ok(None) } else { metrics_dict(py, m.as_ref()).map(Some) })
            .collect()
    }

    /// Each run's error, a tuple of M entries: None, or why the run
    /// stopped (`simulate_batch(errors="return")`).
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.errors)
    }

    /// M, the number of runs.
    fn __len__(&self, py: Python<'_>) -> usize {
        self.runs(py)
    }

    /// The names of the `estimates` columns.
    #[getter]
    fn estimate_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.estimate_names)
    }

    /// `batch[i]`: run i (negative counts from the end) as a
    /// `SimulationResult`; `batch[i:j:step]`: those runs as a `BatchResult`.
    /// The runs' rows are copies; `t` and `k` are shared, read-only.
    /// An index out of range is an `IndexError`, anything but an int or a
    /// slice a `TypeError`.
    fn __getitem__<'py>(slf: &Bound<'py, Self>, key: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let runs = Runs::of(key, slf.get().runs(py))?;
        let d = PyDict::new(py);
        for &name in Self::FIELDS {
            if name == "errors" && matches!(runs, Runs::One(_)) {
                continue; // a SimulationResult has no errors: a run that failed has no metrics
            }
            let value = slf.getattr(name)?;
            let value = if Self::SHARED.contains(&name) { value } else { runs.select(&value)? };
            d.set_item(name, value)?;
        }
        match runs {
            Runs::One(_) => py.get_type::<PySimulationResult>().call((), Some(&d)),
            Runs::Many(_) => py.get_type::<Self>().call((), Some(&d)),
        }
    }

    /// The fields as a dict of the constructor's keywords (the arrays
    /// themselves, read-only, not copies).
    ///
    /// Returns
    /// -------
    /// dict
    ///     `BatchResult(**batch.to_dict()) == batch`.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        fields_dict(slf.as_any(), Self::FIELDS)
    }

    fn __getnewargs_ex__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(slf.py()), Self::to_dict(slf)?))
    }

    fn __eq__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = slf.py();
        if !other.is_instance_of::<Self>() {
            return Ok(py.NotImplemented());
        }
        fields_equal(slf.as_any(), other, Self::FIELDS)?.into_py_any(py)
    }

    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        let py = slf.py();
        let this = slf.get();
        let m = this.runs(py);
        let t = this.t.bind(py);
        let r = t.len();
        let end = r.checked_sub(1).and_then(|i| t.get_owned(i)).map_or("?".into(), py_float);
        Ok(format!("BatchResult(runs={m}, rows={r}, t=0.0..{end} s{})", shapes(slf.as_any(), Self::FIELDS)?))
    }
}
