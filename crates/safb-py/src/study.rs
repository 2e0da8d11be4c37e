//! The studies of MODEL.md §8, as the core defines them (`safb_core::study`):
//! the scenarios S1–S5 and S3b, the Monte Carlo S6, its success test and
//! the Wilson bound. Python builds nothing of its own; `safb study` (the
//! CLI, `python/safb/study.py`) only runs and writes these.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use safb_core::study;

use crate::convert::{named, FloatArg, Int};
use crate::errors::{type_error, value_error};
use crate::scenario::PyScenario;

/// The single-run studies' names, in order: S1, S2, S3, S3b, S4, S5.
///
/// Returns
/// -------
/// list of str
#[must_use]
#[pyfunction]
pub fn study_cases() -> Vec<&'static str> {
    study::CASES.to_vec()
}

/// A single-run study's scenario: at dt = 1 ms, rotors at
/// thrust-to-weight 2, from hover at (0, 0, 1) m.
///
/// Parameters
/// ----------
/// case : str
///     One of `study_cases()`.
/// controller : {"tracking", "pid", "paper"}, keyword-only
///     The law (the paper's with c = 2 in every channel).
/// s5_duration : float, default 600.0, keyword-only
///     How long S5 lasts, seconds (600 in the full study).
/// airframe : {"paper", "crazyflie", "quadx_1kg"} or None, keyword-only
///     None: the paper's plant (MODEL.md §2). A name: the rigid body of
///     that airframe (§9), its thrust limit, motor lag and §9.4 gains.
///
/// Returns
/// -------
/// Scenario
///
/// Raises
/// ------
/// ValueError
///     An unknown case or controller.
#[pyfunction]
#[pyo3(
    signature = (case, *, controller, s5_duration = FloatArg::new(600.0), airframe = None),
    text_signature = "(case, *, controller, s5_duration=600.0, airframe=None)"
)]
pub fn study_scenario(
    case: &str,
    controller: &Bound<'_, PyAny>,
    s5_duration: FloatArg,
    airframe: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyScenario> {
    let s5_duration = s5_duration.get("s5_duration")?;
    let law = named(controller, "controller")?;
    let preset = airframe.map(|a| named(a, "airframe")).transpose()?;
    let s = study::scenario_on(case, law, s5_duration, preset)
        .ok_or_else(|| value_error(format!("unknown study case {case:?}; the cases: {}", study::CASES.join(", "))))?;
    PyScenario::new_checked(s)
}

/// S6's scenarios: hover for 10 s, m, Ix, Iy, Iz, Jr each uniform in
/// ±30 % of nominal and the initial roll, pitch, yaw each uniform in
/// ±0.3 rad; scored from 8 s.
///
/// Parameters
/// ----------
/// controller : {"tracking", "pid", "paper"}
///     The law.
/// runs : int, default 1000
///     How many scenarios.
/// seed : int, default 6
///     The draws' seed.
/// airframe : {"paper", "crazyflie", "quadx_1kg"} or None
///     As `study_scenario`'s.
///
/// Returns
/// -------
/// list of Scenario
///
/// Raises
/// ------
/// ValueError
///     An unknown controller, or runs below 1.
#[pyfunction]
#[pyo3(
    signature = (*, controller, runs = Int::Fits(1000), seed = 6, airframe = None),
    text_signature = "(*, controller, runs=1000, seed=6, airframe=None)"
)]
pub fn study_monte_carlo(
    controller: &Bound<'_, PyAny>,
    runs: Int,
    seed: u64,
    airframe: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<PyScenario>> {
    let law = named(controller, "controller")?;
    let runs = runs.count("runs", "")?;
    let preset = airframe.map(|a| named(a, "airframe")).transpose()?;
    // The core's scenarios are valid by construction (same as `study_scenario`);
    // validating 1 000 closed loops here would double the batch's set-up.
    Ok(study::monte_carlo_on(law, runs, seed, preset).into_iter().map(|inner| PyScenario { inner }).collect())
}

/// S6's success: finite to the end, position error < 5 cm and every angle
/// < 1° over 8–10 s.
///
/// Parameters
/// ----------
/// metrics : dict, BatchResult or sequence of dict
///     One run's metrics dict, or a batch's (or a sequence of them).
///
/// Returns
/// -------
/// bool or list of bool
///     One flag per run (a bool for one dict).
///
/// Raises
/// ------
/// TypeError, ValueError
///     Not a metrics dict (or a sequence of them), or a missing key.
#[pyfunction]
pub fn study_success(py: Python<'_>, metrics: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
    use pyo3::IntoPyObjectExt;
    if metrics.is_instance_of::<PyDict>() {
        let m = crate::metrics::from_dict(metrics, "metrics")?;
        return study::success(&m).into_py_any(py);
    }
    // A batch (`BatchResult`) by its `metrics`, one dict per run.
    let dicts: Vec<Bound<'_, PyAny>> = if let Ok(batch) = metrics.getattr("metrics") {
        batch.extract()?
    } else {
        metrics
            .extract()
            .map_err(|_| type_error("metrics must be a metrics dict, a BatchResult or a sequence of metrics dicts"))?
    };
    let flags = dicts
        .iter()
        .enumerate()
        .map(|(i, d)| crate::metrics::from_dict(d, &format!("metrics[{i}]")).map(|m| study::success(&m)))
        .collect::<PyResult<Vec<bool>>>()?;
    flags.into_py_any(py)
}

/// The Wilson score interval's lower bound at 95 %.
///
/// Parameters
/// ----------
/// successes : int
///     How many runs succeeded, 0…n.
/// n : int
///     How many runs, ≥ 1.
///
/// Returns
/// -------
/// float
///
/// Raises
/// ------
/// ValueError
///     Counts out of range.
#[pyfunction]
#[pyo3(signature = (successes, n))]
pub fn wilson_lower(successes: Int, n: Int) -> PyResult<f64> {
    let k = successes
        .value()
        .and_then(|v| usize::try_from(v).ok())
        .ok_or_else(|| value_error(format!("successes is {successes}: it must be an integer >= 0")))?;
    let n = n.count("n", "")?;
    if k > n {
        return Err(value_error(format!("successes ({k}) must not exceed n ({n})")));
    }
    Ok(study::wilson_lower(k, n))
}
