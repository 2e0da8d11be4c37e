//! A sweep's random draws through the core's generator: run i's seed and
//! sample values from `NormalStream::new(run_seed(seed, i))`, vectorised
//! over a span of runs.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use safb_core::{run_seed, Distribution, NormalStream};

use crate::convert::capped_vec;
use crate::errors::value_error;

/// The most runs one call draws for (2²⁰, a sweep's largest chunk).
const MAX_DRAW_RUNS: usize = 1 << 20;

/// A distribution as the sweep states it: ("uniform", low, high, None,
/// None) or ("normal", mean, std, low, high).
type Spec = (String, f64, f64, Option<f64>, Option<f64>);

/// The runs' seeds (n,) and values (n, d).
type Draws<'py> = (Bound<'py, PyArray1<u64>>, Bound<'py, PyArray2<f64>>);

fn distribution((kind, a, b, low, high): &Spec) -> PyResult<Distribution> {
    let finite = [Some(*a), Some(*b), *low, *high].into_iter().flatten().all(f64::is_finite);
    match kind.as_str() {
        "uniform" if finite && a <= b => Ok(Distribution::Uniform { low: *a, high: *b }),
        "normal" if finite && *b >= 0.0 => Ok(Distribution::Normal { mean: *a, std: *b, low: *low, high: *high }),
        _ => Err(value_error(format!(
            "({kind:?}, {a}, {b}, {low:?}, {high:?}): a distribution is (\"uniform\", low <= high) or \
             (\"normal\", mean, std >= 0), every bound finite"
        ))),
    }
}

/// Runs `start..stop` of a sweep seeded with `seed`: each run's stream is
/// `NormalStream::new(run_seed(seed, i))`; its first word is the run's seed
/// (its noise seed), then one value of each of the `distributions`, in order.
///
/// Returns
/// -------
/// (numpy.ndarray of uint64, shape (n,), numpy.ndarray of float64, shape (n, d))
///     The runs' seeds, and their values (a row per run, a column per distribution).
///
/// Raises
/// ------
/// ValueError
///     A distribution out of its domain, `stop < start`, or more than 2²⁰ runs.
#[pyfunction]
pub fn sweep_draws(py: Python<'_>, seed: u64, start: u64, stop: u64, distributions: Vec<Spec>) -> PyResult<Draws<'_>> {
    let dists = distributions.iter().map(distribution).collect::<PyResult<Vec<_>>>()?;
    let n = stop
        .checked_sub(start)
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| value_error(format!("runs {start}..{stop}: stop must not be below start")))?;
    let mut seeds = capped_vec(n, "the number of runs", "MAX_DRAW_RUNS", MAX_DRAW_RUNS)?;
    let mut values = Vec::with_capacity(n * dists.len());
    for run in start..stop {
        let mut stream = NormalStream::new(run_seed(seed, run));
        seeds.push(stream.next_u64());
        values.extend(dists.iter().map(|d| d.sample(&mut stream)));
    }
    let values = Array2::from_shape_vec((n, dists.len()), values).map_err(|e| value_error(e.to_string()))?;
    Ok((seeds.into_pyarray(py), values.into_pyarray(py)))
}
