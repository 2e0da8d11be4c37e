//! # safb-py
//!
//! The Python face of `safb-core`: argument conversion, one error mapping,
//! and thin wrappers named like the Python classes. No numerics of its own —
//! every model evaluation, control law and integration step is the core's.
//!
//! | module | what |
//! |---|---|
//! | [`errors`] | every exception the extension raises: `safb.SafbError`, the conversion from `safb_core::Error` |
//! | [`convert`] | float64 vectors, matrices, states and inputs from Python; the core's serde sections through pythonize |
//! | [`types`] | `Params`, `Gains`, `Setpoint`, `State` |
//! | [`airframe`] | `Airframe`, `Mix`: a real airframe, its mixer and §9.4's gains |
//! | [`plant`] | `Quadrotor`, `Actuation` |
//! | [`controller`] | `AdaptiveBackstepping`, `Command` |
//! | [`tracking`] | `Tracking`, `TrackingCommand`, `TrackingGains`, references |
//! | [`scenario`] | `Scenario` (files through the core), `PaperFigure`, `paper_figures` |
//! | [`sim`] | `_simulate`, `_simulate_batch`: a run's recording as a dict of arrays, a module per job |
//! | [`metrics`] | a run's scores (`MetricsSummary`) as a dict and back |
//! | [`gym`] | `VecQuadrotor`, the engine of `safb.gym` (Gymnasium environments) |
//! | [`study`] | MODEL.md §8's studies: `study_scenario`, `study_monte_carlo`, `study_success`, `wilson_lower` |

// pyo3 extracts a Python function's arguments as owned values (`Int`,
// `Float`, `Vec`, `PyRef`), which the function then only reads; ndarray
// views are passed by value too.
#![allow(clippy::needless_pass_by_value)]

pub mod airframe;
pub mod controller;
pub mod convert;
pub mod errors;
pub mod gym;
pub mod metrics;
pub mod pid;
pub mod plant;
pub mod scenario;
pub mod sim;
pub mod study;
pub mod tracking;
pub mod types;

/// Adaptive backstepping control of quadrotor UAVs (the Rust core, `safb._safb`).
#[pyo3::pymodule]
mod _safb {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::airframe::{PyAirframe, PyMix};
    #[pymodule_export]
    use crate::controller::{PyAdaptiveBackstepping, PyCommand};
    #[pymodule_export]
    use crate::gym::PyVecQuadrotor;
    #[pymodule_export]
    use crate::pid::{PyPid, PyPidCommand};
    #[pymodule_export]
    use crate::plant::{PyActuation, PyQuadrotor};
    #[pymodule_export]
    use crate::scenario::{paper_figures, PyPaperFigure, PyScenario};
    #[pymodule_export]
    use crate::study::{study_cases, study_monte_carlo, study_scenario, study_success, wilson_lower};
    #[pymodule_export]
    use crate::tracking::{resolve_reference, state_from_body, PyTracking, PyTrackingCommand, PyTrackingGains};
    #[pymodule_export]
    use crate::types::{PyGains, PyParams, PySetpoint, PyState};

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        // Fetch numpy's C-API capsule now, at import: done lazily inside the
        // first call that makes an array, an interrupt arriving meanwhile
        // made the `numpy` crate panic (a `PanicException`, which `except
        // Exception` misses). Importing numpy first makes any failure an
        // ordinary exception; the capsule is then only a lookup.
        m.py().import("numpy")?;
        let _ = numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
        m.add("SafbError", m.py().get_type::<crate::errors::SafbError>())?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add("METRIC_FIELDS", crate::metrics::fields(m.py())?)?;
        // What `safb.simulate`, `safb.simulate_batch` and `SimulationResult.to_csv`
        // (python/safb/_results.py) call: private, so attributes only, not in `__all__`.
        m.setattr("_simulate", wrap_pyfunction!(crate::sim::simulate, m)?)?;
        m.setattr("_simulate_batch", wrap_pyfunction!(crate::sim::simulate_batch, m)?)?;
        m.setattr("_csv", wrap_pyfunction!(crate::sim::csv_text, m)?)?;
        Ok(())
    }
}
