//! What a run records: the columns besides x and U, the recorded ticks,
//! and the cap on a recording's size.

use pyo3::prelude::*;
use safb_core::{Controller, Simulation};

use super::run::Run;
use super::{NA, NQ, NR, NU, NW, NX};
use crate::convert::Int;
use crate::errors::value_error;

/// What a run records besides x, u: the estimates' names (their width),
/// whether the law tracks a reference (then `reference` is recorded) and
/// whether the plant is a rigid body (then `quaternion` and `body_rates` are)
/// and whether the law reports the attitude its command tracked (then
/// `attitude_setpoint` is).
#[derive(Clone)]
pub(super) struct Columns {
    pub(super) names: Vec<String>,
    pub(super) reference: bool,
    pub(super) body: bool,
    pub(super) attitude_setpoint: bool,
}

impl Columns {
    pub(super) fn of(run: &Run) -> Self {
        // Whether the law has an attitude set-point, asked of the row tick 0
        // would record (a law's answer does not change along a run; a first
        // command that fails records none, and the run stops at tick 0).
        fn of<S: Simulation<f64>>(sim: &S, body: bool) -> Columns {
            let c = sim.controller();
            Columns {
                names: c.estimate_names().iter().map(ToString::to_string).collect(),
                reference: c.reference_position(0.0).is_some(),
                body,
                attitude_setpoint: sim.peek().is_ok_and(|row| row.attitude_setpoint.is_some()),
            }
        }
        match run {
            Run::Paper(sim) => of(sim, false),
            Run::Tracking(sim) => of(sim, false),
            Run::Any(sim) => of(sim, false),
            Run::RigidTracking(sim) => of(sim, true),
            Run::RigidAny(sim) => of(sim, true),
        }
    }

    /// The estimates' width.
    pub(super) fn ne(&self) -> usize {
        self.names.len()
    }

    /// The reference's width (0 when none is recorded).
    pub(super) fn nr(&self) -> usize {
        if self.reference {
            NR
        } else {
            0
        }
    }

    /// The attitude set-point's width (0 when not recorded).
    pub(super) fn na(&self) -> usize {
        if self.attitude_setpoint {
            NA
        } else {
            0
        }
    }

    /// The quaternion's and the body rates' widths (0 when not recorded).
    pub(super) fn nb(&self) -> (usize, usize) {
        if self.body {
            (NQ, NW)
        } else {
            (0, 0)
        }
    }
}

/// Which ticks a run records.
#[derive(Clone, Copy)]
pub(super) struct Layout {
    pub(super) steps: usize,
    pub(super) every: usize,
    pub(super) rows: usize,
}

impl Layout {
    pub(super) fn new(steps: usize, every: &Int) -> PyResult<Self> {
        let every = every.count("every", "")?;
        let rows = steps / every + 1 + usize::from(!steps.is_multiple_of(every));
        Ok(Self { steps, every, rows })
    }

    pub(super) fn records(&self, k: usize) -> bool {
        k.is_multiple_of(self.every) || k == self.steps
    }

    /// The recorded tick indices.
    pub(super) fn ticks(&self) -> Vec<i64> {
        // A tick index fits in i64: a run's N is far below 2^63.
        let tick = |k: usize| i64::try_from(k).unwrap_or(i64::MAX);
        let mut k: Vec<i64> = (0..=self.steps).step_by(self.every).map(tick).collect();
        if !self.steps.is_multiple_of(self.every) {
            k.push(tick(self.steps));
        }
        k
    }
}

/// Refuses, before anything is allocated, a recording of `runs × rows`
/// rows over `max_values` values (every recorded number, flag included).
pub(super) fn check_recording(runs: usize, rows: usize, columns: &Columns, max_values: &Int) -> PyResult<()> {
    let cap = max_values.count("max_values", "")?;
    let (nq, nw) = columns.nb();
    let width = NX + NU + columns.ne() + columns.nr() + nq + nw + columns.na() + 2;
    let values = (runs as u128) * (rows as u128) * (width as u128) + rows as u128;
    if values > cap as u128 {
        let gb = values as f64 * 8.0 / 1e9;
        return Err(value_error(format!(
            "the recording would hold {values} values ({runs} run(s) × {rows} rows × {width}, about {gb:.1} GB), \
             over max_values = {cap}: record fewer ticks (every=...), fewer runs (or record=False), \
             or pass a larger max_values"
        )));
    }
    Ok(())
}
