//! The one place where errors become Python exceptions.
//!
//! - [`safb_core::Error`] (a refused parameter, a non-finite measurement, a
//!   degenerate thrust axis…) and configuration-file errors become
//!   `safb.SafbError`, a subclass of `ValueError`, with the core's message.
//! - Wrong shapes and non-finite arguments are `ValueError`; wrong types and
//!   dtypes are `TypeError` (see [`crate::convert`]).

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::{create_exception, PyErr};

create_exception!(
    safb,
    SafbError,
    PyValueError,
    "A value safb refuses: a parameter outside its domain, a non-finite measurement, a degenerate \
     thrust axis, or a bad configuration file. A subclass of ValueError."
);

/// A core error as a Python exception.
pub fn core_error(e: safb_core::Error) -> PyErr {
    SafbError::new_err(e.to_string())
}

/// A configuration error (file syntax, unknown keys, wrong types).
pub fn config_error(message: impl Into<String>) -> PyErr {
    SafbError::new_err(message.into())
}

/// `ValueError(message)`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// `TypeError(message)`.
pub fn type_error(message: impl Into<String>) -> PyErr {
    PyTypeError::new_err(message.into())
}

/// `Result<T, safb_core::Error>` → `PyResult<T>`.
pub trait CoreResultExt<T> {
    /// Converts the error with [`core_error`].
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T> CoreResultExt<T> for Result<T, safb_core::Error> {
    #[inline]
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(core_error)
    }
}
