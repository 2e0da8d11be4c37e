//! Python values in, Rust values out: float64 vectors and matrices, states
//! and inputs, with the checks every entry point shares; the core's serde
//! configuration sections as dicts, both ways (pythonize).
//!
//! Accepted: a float64 numpy array of the right shape (any strides), or a
//! Python sequence of floats. Another dtype is a `TypeError`, another shape
//! a `ValueError`; both messages name the argument.

use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};
use safb_core::{Input, State};

use crate::errors::{memory_error, type_error, value_error, CoreResultExt};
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
    #[must_use]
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

/// `n` items of `what` at most `cap`: else a `ValueError` naming the cap (`cap_name`).
pub fn check_cap(n: usize, what: &str, cap_name: &str, cap: usize) -> PyResult<()> {
    if n > cap {
        return Err(value_error(format!("{what} is {n}: over the cap {cap_name} = {cap}")));
    }
    Ok(())
}

/// An empty `Vec` with room for `n` items of `what`, refused up front when
/// `n` is over `cap` (a `ValueError` naming the cap, `cap_name`), and a
/// `MemoryError` when the room cannot be had (never an abort).
pub fn capped_vec<T>(n: usize, what: &str, cap_name: &str, cap: usize) -> PyResult<Vec<T>> {
    check_cap(n, what, cap_name, cap)?;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| memory_error(format!("{what} = {n} does not fit in memory")))?;
    Ok(v)
}

/// A Python float argument: a `float`, an `int` or anything with
/// `__float__` (numpy scalars), but not a `bool` — `mass=True` is a
/// `TypeError`, not 1.0.
pub struct Float;

impl Float {
    /// `obj` as a float, refusing bools, the `TypeError` naming `what`.
    pub fn from_any(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
        classify(obj).map_err(|refusal| refusal.error(what))
    }
}

/// Why an object is not a float argument.
#[derive(Clone, Debug, PartialEq)]
enum NotAFloat {
    /// A `bool` (or numpy bool).
    Bool,
    /// An int too large for a float64.
    TooLarge,
    /// Anything else: its type's name.
    Type(String),
}

impl NotAFloat {
    /// The exception, naming the argument `what`.
    fn error(&self, what: &str) -> PyErr {
        match self {
            NotAFloat::Bool => type_error(format!("{what} must be a float, got bool")),
            NotAFloat::TooLarge => value_error(format!("{what} is too large for a float64")),
            NotAFloat::Type(name) => type_error(format!("{what} must be a float, got {name}")),
        }
    }
}

/// `obj` as a float (not a bool), or why not.
fn classify(obj: &Bound<'_, PyAny>) -> Result<f64, NotAFloat> {
    if obj.is_instance_of::<pyo3::types::PyBool>() || is_numpy_bool(obj) {
        return Err(NotAFloat::Bool);
    }
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) {
            NotAFloat::TooLarge
        } else {
            NotAFloat::Type(type_name(obj))
        }
    })
}

/// A float argument of a `#[pyo3(signature)]`, named where it is read.
///
/// pyo3 extracts an argument before the function runs and does not put the
/// argument's name in the message (only in a note), so the extraction
/// never fails: it keeps what it found, and [`FloatArg::get`] gives the
/// value or the `TypeError`/`ValueError` naming the argument
/// (`dt must be a float, got bool`). A default is `FloatArg::new(1e-3)`.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatArg(Result<f64, NotAFloat>);

impl FloatArg {
    /// The default `value`.
    #[must_use]
    pub const fn new(value: f64) -> Self {
        Self(Ok(value))
    }

    /// The value, or the error naming the argument `name`.
    pub fn get(&self, name: &str) -> PyResult<f64> {
        self.0.clone().map_err(|refusal| refusal.error(name))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for FloatArg {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Self(classify(&obj)))
    }
}

/// A numpy bool scalar (`np.True_`), which has `__float__`.
fn is_numpy_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.get_type().name().is_ok_and(|n| matches!(n.to_string().as_str(), "bool" | "bool_"))
}

/// The type of `obj`, for messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string())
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

/// Why a sequence is not one of floats.
enum NotFloats {
    /// Not a sequence, or an item that is no number.
    Other,
    /// A bool where a float belongs.
    Bool,
}

/// A Python sequence of floats (a bool in it refused).
fn floats(obj: &Bound<'_, PyAny>, what: &str) -> Result<Vec<f64>, NotFloats> {
    if let Ok(arr) = obj.cast::<PyArray1<f64>>() {
        return array1_values(arr).map_err(|_| NotFloats::Other);
    }
    if obj.cast::<PyUntypedArray>().is_ok() || obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(NotFloats::Other);
    }
    let items: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| NotFloats::Other)?;
    items
        .iter()
        .map(|v| {
            if v.is_instance_of::<pyo3::types::PyBool>() || is_numpy_bool(v) {
                Err(NotFloats::Bool)
            } else {
                Float::from_any(v, what).map_err(|_| NotFloats::Other)
            }
        })
        .collect()
}

fn refuse_sequence(obj: &Bound<'_, PyAny>, what: &str, shape: &str, e: NotFloats) -> PyErr {
    match e {
        NotFloats::Bool => type_error(format!("{what} must be floats, got a bool")),
        NotFloats::Other => refuse_array(obj, what, shape),
    }
}

/// A 1-D float64 array's values (copied; any strides).
fn array1_values(arr: &Bound<'_, PyArray1<f64>>) -> PyResult<Vec<f64>> {
    if let Ok(v) = arr.to_vec() {
        return Ok(v);
    }
    let ro = arr.try_readonly().map_err(|e| value_error(e.to_string()))?;
    Ok(ro.as_array().iter().copied().collect())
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
        floats(obj, what).map_err(|e| refuse_sequence(obj, what, &shape(), e))?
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
        let outer: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| refuse_array(obj, what, &shape))?;
        outer
            .iter()
            .map(|row| floats(row, what))
            .collect::<Result<_, _>>()
            .map_err(|e| refuse_sequence(obj, what, &shape, e))?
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
#[must_use]
pub fn array1<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// `obj` as pythonize reads it: numpy arrays and scalars as Python values
/// (`tolist()`), dicts, lists and tuples item by item. A number that JSON
/// cannot hold (NaN, ±inf, an int beyond 64 bits) is a `ValueError` naming
/// its dotted `path`.
fn plain<'py>(obj: &Bound<'py, PyAny>, path: &str) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::types::{PyDict, PyFloat, PyFloatMethods, PyInt, PyList, PyTuple};
    let py = obj.py();
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        if !arr.dtype().is_equiv_to(&numpy::dtype::<f64>(py)) && arr.dtype().kind() != b'i' {
            return Err(type_error(format!("{path} must be float64, got dtype {}", arr.dtype())));
        }
    }
    if obj.is_instance(&py.import("numpy")?.getattr("generic")?)? || obj.cast::<PyUntypedArray>().is_ok() {
        return plain(&obj.call_method0("tolist")?, path);
    }
    let dotted = |key: &str| if path.is_empty() { key.to_owned() } else { format!("{path}.{key}") };
    if let Ok(d) = obj.cast::<PyDict>() {
        let out = PyDict::new(py);
        for (k, v) in d.iter() {
            out.set_item(&k, plain(&v, &dotted(&k.str()?.to_string()))?)?;
        }
        return Ok(out.into_any());
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items = obj.try_iter()?.enumerate().map(|(i, v)| plain(&v?, &format!("{path}[{i}]")));
        return Ok(PyList::new(py, items.collect::<PyResult<Vec<_>>>()?)?.into_any());
    }
    if obj.is_instance_of::<PyInt>() && obj.extract::<i64>().is_err() && obj.extract::<u64>().is_err() {
        return Err(value_error(format!("{path} is {}: it does not fit in 64 bits", obj.str()?)));
    }
    match obj.cast::<PyFloat>().map(PyFloatMethods::value) {
        Ok(v) if !v.is_finite() => Err(value_error(format!("{path} is {v}: every value must be finite"))),
        _ => Ok(obj.clone()),
    }
}

/// A Python value (dict, list, tuple, float, int, bool, str, None; numpy
/// arrays and scalars) as JSON, for the core's serde derives (pythonize).
/// A non-finite float is a `ValueError` naming its dotted `path`; another
/// type a `TypeError`.
pub fn to_json(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<serde_json::Value> {
    pythonize::depythonize(&plain(obj, path)?).map_err(|e| type_error(format!("{path}: {e}")))
}

/// `user` laid over `base` (JSON objects, key by key, recursively), every
/// key of `user` known to `base`: an unknown key is a `TypeError` naming
/// its dotted path and the keys possible there.
pub fn overlay(base: &mut serde_json::Value, user: serde_json::Value, path: &str) -> PyResult<()> {
    use serde_json::Value;
    match (base, user) {
        (Value::Object(b), Value::Object(u)) => u.into_iter().try_for_each(|(key, value)| {
            let sub = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
            if let Some(slot) = b.get_mut(&key) {
                overlay(slot, value, &sub)
            } else {
                let known = b.keys().cloned().collect::<Vec<_>>().join(", ");
                Err(type_error(format!("unknown field `{sub}` (expected one of: {known})")))
            }
        }),
        (b, u) => {
            *b = u;
            Ok(())
        }
    }
}

/// A core configuration value from a Python dict laid over `default`
/// (None: `default`): unknown keys a `TypeError` by dotted path (prefixed
/// `what`), a value of the wrong type a `TypeError` naming it.
pub fn section<T: serde::Serialize + serde::de::DeserializeOwned>(
    obj: &Bound<'_, PyAny>,
    default: T,
    what: &str,
) -> PyResult<T> {
    if obj.is_none() {
        return Ok(default);
    }
    if !obj.is_instance_of::<pyo3::types::PyDict>() {
        return Err(type_error(format!("{what} must be a dict, got {}", type_name(obj))));
    }
    let mut value = serde_json::to_value(&default).map_err(|e| value_error(e.to_string()))?;
    overlay(&mut value, to_json(obj, what)?, what)?;
    serde_path_to_error::deserialize(value)
        .map_err(|e| type_error(format!("in `{what}`: {what}.{}: {}", e.path(), e.inner())))
}

/// A name (`"tracking"`, `"auto"`, `"crazyflie"`) as the core's enum `T`,
/// by its serde name: a `TypeError` for a non-str, a `ValueError` naming
/// `what` and the names possible for another str.
pub fn named<T: serde::de::DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let name: String =
        obj.extract().map_err(|_| type_error(format!("{what} must be a str, got {}", type_name(obj))))?;
    pythonize::depythonize(obj).map_err(|e| value_error(format!("{what} is {name:?}: {e}")))
}

/// A core configuration value as a Python dict (through JSON: arrays as lists).
pub fn section_dict<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value).map_err(|e| value_error(e.to_string()))?;
    pythonize::pythonize(py, &json).map_err(|e| value_error(e.to_string()))
}

/// The first `N` values of `values` (zeros past its end).
fn row<const N: usize>(values: impl Iterator<Item = f64>) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(values) {
        *o = v;
    }
    out
}

/// The rows of an (n, N) array, or of an (N,) one for n = 1, appended to `out`; false for another shape.
fn push_rows<T: Copy + Into<f64>, const N: usize>(
    v: &numpy::ndarray::ArrayViewD<'_, T>,
    n: usize,
    out: &mut Vec<[f64; N]>,
) -> bool {
    let ok = v.shape() == [n, N] || (n == 1 && v.shape() == [N]);
    let mut values = v.iter().map(|&x| x.into());
    out.extend((0..if ok { n } else { 0 }).map(|_| row(values.by_ref())));
    ok
}

/// An (n, N) (or, for n = 1, (N,)) float32 or float64 array or sequence
/// as n finite rows, into `out` (cleared first, its room reused: the
/// per-step path of the vector env).
pub fn rows_into<const N: usize>(
    obj: &Bound<'_, PyAny>,
    n: usize,
    what: &str,
    out: &mut Vec<[f64; N]>,
) -> PyResult<()> {
    out.clear();
    let bad_shape = |shape: &[usize]| value_error(format!("{what} have shape {shape:?}: expected ({n}, {N})"));
    // The single env's action: one contiguous float32 row, read as a slice.
    let single = obj.extract::<numpy::PyReadonlyArray1<'_, f32>>().ok().filter(|_| n == 1);
    if let Some(s) = single.as_ref().and_then(|a| a.as_slice().ok()).filter(|s| s.len() == N) {
        out.push(row(s.iter().map(|&x| f64::from(x))));
    } else if let Ok(a) = obj.extract::<numpy::PyReadonlyArrayDyn<'_, f32>>() {
        push_rows(&a.as_array(), n, out).then_some(()).ok_or_else(|| bad_shape(a.shape()))?;
    } else if let Ok(a) = obj.extract::<numpy::PyReadonlyArrayDyn<'_, f64>>() {
        push_rows(&a.as_array(), n, out).then_some(()).ok_or_else(|| bad_shape(a.shape()))?;
    } else if let Ok(rows) = obj.extract::<Vec<[f64; N]>>() {
        (rows.len() == n).then_some(()).ok_or_else(|| bad_shape(&[rows.len(), N]))?;
        out.extend(rows);
    } else if let Ok(one) = obj.extract::<[f64; N]>() {
        (n == 1).then_some(()).ok_or_else(|| bad_shape(&[N]))?;
        out.push(one);
    } else {
        let t = obj.get_type();
        return Err(type_error(format!("{what} must be a float32 or float64 array of shape ({n}, {N}), got {t}")));
    }
    if out.iter().flatten().any(|v| !v.is_finite()) {
        return Err(value_error(format!("{what} must be finite")));
    }
    Ok(())
}

/// A `Scenario` or a sequence of them, the sequence's length capped
/// (`cap_name` = `cap`) before it is copied.
pub fn scenario_list(obj: &Bound<'_, PyAny>, cap_name: &str, cap: usize) -> PyResult<Vec<safb_core::Scenario<f64>>> {
    if let Ok(s) = obj.cast::<crate::scenario::PyScenario>() {
        return Ok(vec![s.get().inner.clone()]);
    }
    if let Ok(n) = obj.len() {
        check_cap(n, "len(scenarios)", cap_name, cap)?;
    }
    let list: Vec<crate::scenario::PyScenario> =
        obj.extract().map_err(|_| type_error("scenarios must be a Scenario or a sequence of Scenario objects"))?;
    Ok(list.into_iter().map(|s| s.inner).collect())
}
