//! The one place where errors become Python exceptions: every exception
//! the extension raises is made by a function of this module.
//!
//! - [`safb_core::Error`] (a refused parameter, a non-finite measurement, a
//!   degenerate thrust axis…), configuration-file errors and results the
//!   floats cannot hold become `safb.SafbError`, a subclass of
//!   `ValueError`, with the core's message ([`core_error`],
//!   [`config_error`], [`safb_error`]).
//! - Wrong shapes and non-finite arguments are `ValueError`; wrong types and
//!   dtypes are `TypeError` (see [`crate::convert`]).
//! - A recording too large for memory is `MemoryError`, a file that cannot
//!   be read or written `OSError`, an interrupted run `KeyboardInterrupt`
//!   (or what the signal handler raised), a thread pool that cannot start
//!   `RuntimeError`.

use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::{create_exception, PyErr};

create_exception!(
    safb,
    SafbError,
    PyValueError,
    "A value safb refuses: a parameter outside its domain, a non-finite measurement, a degenerate \
     thrust axis, or a bad configuration file. A subclass of ValueError."
);

/// A core error as a Python exception.
#[must_use]
pub fn core_error(e: safb_core::Error) -> PyErr {
    SafbError::new_err(e.to_string())
}

/// A configuration error (file syntax, unknown keys, wrong types).
pub fn config_error(message: impl Into<String>) -> PyErr {
    SafbError::new_err(message.into())
}

/// `SafbError(message)`: a value safb refuses that is not one of the
/// core's errors (a model constant or a result that leaves the floats, a
/// run that stopped).
pub fn safb_error(message: impl Into<String>) -> PyErr {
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

/// `MemoryError(message)`.
pub fn memory_error(message: impl Into<String>) -> PyErr {
    PyMemoryError::new_err(message.into())
}

/// `OSError("{path}: {error}")`.
pub fn os_error(path: &std::path::Path, error: impl std::fmt::Display) -> PyErr {
    PyOSError::new_err(format!("{}: {error}", path.display()))
}

/// `RuntimeError(message)`.
pub fn runtime_error(message: impl Into<String>) -> PyErr {
    PyRuntimeError::new_err(message.into())
}

/// What the signal handler raised while a run was going on, else
/// `KeyboardInterrupt`.
pub fn interrupted(raised: Option<PyErr>) -> PyErr {
    raised.unwrap_or_else(|| PyKeyboardInterrupt::new_err(()))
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
