//! Python values in, Rust values out: float64 vectors and matrices, states
//! and inputs, with the checks every entry point shares.
//!
//! Accepted: a float64 numpy array of the right shape (any strides), or a
//! Python sequence of floats. Another dtype is a `TypeError`, another shape
//! a `ValueError`; both messages name the argument.

use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};
use safb_core::{Input, State};

use crate::errors::{type_error, value_error, CoreResultExt};
use crate::types::PyState;

/// A Python `int` argument: its value when it fits in 64 bits, else its
/// decimal text. The caller's range check then raises `ValueError` with the
/// value, where pyo3's own `i64` conversion raises `OverflowError`. A
/// non-integer is a `TypeError`, as with `i64`.
#[derive(Clone, Debug)]
pub enum Int {
    /// An int of 64 bits.
    Fits(i64),
    /// A larger int, as its decimal text.
    Huge(String),
}

impl Int {
    /// The value, when it fits in 64 bits.
    pub fn value(&self) -> Option<i64> {
        match self {
            Int::Fits(v) => Some(*v),
            Int::Huge(_) => None,
        }
    }

    /// The value as a count ≥ 1, or `ValueError` "{name} is {self}: it
    /// must be an integer >= 1{hint}".
    pub fn count(&self, name: &str, hint: &str) -> PyResult<usize> {
        self.value()
            .and_then(|v| usize::try_from(v).ok())
            .filter(|&v| v >= 1)
            .ok_or_else(|| value_error(format!("{name} is {self}: it must be an integer >= 1{hint}")))
    }
}

impl std::fmt::Display for Int {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Int::Fits(v) => write!(f, "{v}"),
            Int::Huge(text) => write!(f, "{text} (beyond 64 bits)"),
        }
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Int {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        match obj.extract::<i64>() {
            Ok(v) => Ok(Int::Fits(v)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
                Ok(Int::Huge(obj.str()?.to_string()))
            }
            Err(e) => Err(e),
        }
    }
}

/// The type of `obj`, for messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// A non-array argument of the wrong shape or dtype, explained.
fn refuse_array(obj: &Bound<'_, PyAny>, what: &str, shape: &str) -> PyErr {
    match obj.cast::<PyUntypedArray>() {
        Ok(arr) => {
            let dtype = arr.dtype();
            if dtype.is_equiv_to(&numpy::dtype::<f64>(obj.py())) {
                value_error(format!("{what} must have shape {shape}, got {:?}", arr.shape()))
            } else {
                type_error(format!("{what} must be a float64 array of shape {shape}, got dtype {dtype}"))
            }
        }
        Err(_) => type_error(format!(
            "{what} must be a float64 numpy array or a sequence of floats of shape {shape}, got {}",
            type_name(obj)
        )),
    }
}

/// A 1-D float64 array's values (copied; any strides).
fn array1_values(arr: &Bound<'_, PyArray1<f64>>) -> PyResult<Vec<f64>> {
    match arr.to_vec() {
        Ok(v) => Ok(v),
        Err(_) => {
            let ro = arr.try_readonly().map_err(|e| value_error(e.to_string()))?;
            Ok(ro.as_array().iter().copied().collect())
        }
    }
}

/// A vector of exactly `N` floats (not checked for finiteness).
#[inline]
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    let shape = || format!("({N},)");
    let values = if let Ok(arr) = obj.cast::<PyArray1<f64>>() {
        array1_values(arr)?
    } else if obj.cast::<PyUntypedArray>().is_ok()
        || obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<PyBytes>()
    {
        return Err(refuse_array(obj, what, &shape()));
    } else {
        obj.extract::<Vec<f64>>().map_err(|_| refuse_array(obj, what, &shape()))?
    };
    let n = values.len();
    <[f64; N]>::try_from(values).map_err(|_| value_error(format!("{what} must have shape {}, got ({n},)", shape())))
}

/// Every value finite, else a `ValueError` naming the first bad index.
pub fn check_finite(values: &[f64], what: &str) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let v = values.get(i).copied().unwrap_or(f64::NAN);
            Err(value_error(format!("{what}[{i}] is {v}: every value must be finite")))
        }
    }
}

/// [`vector`], every value finite.
#[inline]
pub fn finite_vector<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    let v = vector::<N>(obj, what)?;
    check_finite(&v, what)?;
    Ok(v)
}

/// A finite scalar, else a `ValueError` naming it.
#[inline]
pub fn finite_scalar(value: f64, what: &str) -> PyResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(value_error(format!("{what} is {value}: it must be finite")))
    }
}

/// An (M, N) matrix as M rows (not checked for finiteness).
pub fn matrix<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; N]>> {
    let shape = format!("(M, {N})");
    let rows: Vec<Vec<f64>> = if let Ok(arr) = obj.cast::<PyArray2<f64>>() {
        let ro = arr.try_readonly().map_err(|e| value_error(e.to_string()))?;
        ro.as_array().rows().into_iter().map(|r| r.iter().copied().collect()).collect()
    } else if obj.cast::<PyUntypedArray>().is_ok() || obj.is_instance_of::<PyString>() {
        return Err(refuse_array(obj, what, &shape));
    } else {
        obj.extract::<Vec<Vec<f64>>>().map_err(|_| refuse_array(obj, what, &shape))?
    };
    rows.into_iter()
        .map(|r| {
            let n = r.len();
            <[f64; N]>::try_from(r).map_err(|_| value_error(format!("{what} must have shape {shape}, got rows of {n}")))
        })
        .collect()
}

/// A state: a `safb.State`, or a 12-vector in the paper's order x1…x12.
/// Not checked for finiteness (the controller reports a non-finite
/// measurement itself; see [`finite_state`]).
#[inline]
pub fn state(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<State<f64>> {
    if let Ok(s) = obj.cast::<PyState>() {
        return Ok(s.get().inner);
    }
    vector::<12>(obj, what).map(State::from_paper_array)
}

/// [`state`], every component finite (the core's error names it, `x1`…`x12`).
#[inline]
pub fn finite_state(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<State<f64>> {
    let s = state(obj, what)?;
    s.check_finite().py()?;
    Ok(s)
}

/// U1…U4, finite.
#[inline]
pub fn input(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Input<f64>> {
    finite_vector::<4>(obj, what).map(Input::from_array)
}

/// A new 1-D float64 array.
#[inline]
pub fn array1<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}
