//! The recording: zeroed flat buffers for one run or M runs, allocated
//! fallibly.

use pyo3::prelude::*;

use super::layout::Columns;
use super::{NS, NU, NX};
use crate::errors::memory_error;

/// The recorded blocks of one run or of M runs, flat, zeroed.
///
/// Zeroed by the allocator (`calloc`, through `vec!`): a large buffer is
/// fresh pages that the kernel zeroes on first touch, by the worker
/// writing its rows, in parallel, not in a pass here. Rust-owned rather
/// than `numpy.zeros`, which asks for transparent huge pages above 4 MiB,
/// whose faulting in costs several times the kernel time of 4 KiB pages.
pub(super) struct Buffers {
    pub(super) t: Vec<f64>,
    pub(super) x: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) estimates: Vec<f64>,
    pub(super) reference: Vec<f64>,
    pub(super) quaternion: Vec<f64>,
    pub(super) body_rates: Vec<f64>,
    pub(super) attitude_setpoint: Vec<f64>,
    pub(super) omega_r: Vec<f64>,
    /// Per row, which channels saturated: thrust, roll, pitch, yaw.
    pub(super) saturation: Vec<bool>,
}

impl Buffers {
    /// `t` of `rows` rows (shared by a batch) and the rest of `runs × rows`,
    /// or `MemoryError` (never an abort).
    pub(super) fn zeroed(runs: usize, rows: usize, columns: &Columns) -> PyResult<Self> {
        let (ne, nr, (nq, nw), na) = (columns.ne(), columns.nr(), columns.nb(), columns.na());
        let too_big =
            || memory_error("the recording does not fit in memory: record fewer ticks (every=...) or fewer runs");
        let n = runs.checked_mul(rows).ok_or_else(too_big)?;
        let f64s = n
            .checked_mul(NX + NU + ne + nr + nq + nw + na + 1)
            .and_then(|v| v.checked_add(rows))
            .ok_or_else(too_big)?;
        let bytes = f64s.checked_mul(size_of::<f64>()).and_then(|b| b.checked_add(n * NS)).ok_or_else(too_big)?;
        // `vec!` aborts when an allocation fails, so first ask fallibly for
        // the whole recording at once (not touched, given back at once).
        // Under glibc, freeing that mmap'd block also raises its dynamic
        // mmap/trim thresholds to the recording's size (up to 32 MiB), so
        // the heap keeps a freed recording for the next call instead of
        // trimming it and faulting it in again. Allocator behaviour, not a
        // guarantee.
        let mut probe = Vec::<u8>::new();
        probe.try_reserve_exact(bytes).map_err(|_| too_big())?;
        drop(std::hint::black_box(probe)); // not optimised away
        Ok(Self {
            t: vec![0.0; rows],
            x: vec![0.0; n * NX],
            u: vec![0.0; n * NU],
            estimates: vec![0.0; n * ne],
            reference: vec![0.0; n * nr],
            quaternion: vec![0.0; n * nq],
            body_rates: vec![0.0; n * nw],
            attitude_setpoint: vec![0.0; n * na],
            omega_r: vec![0.0; n],
            saturation: vec![false; n * NS],
        })
    }

    /// Keeps one run's first `rows` rows.
    pub(super) fn truncate(&mut self, rows: usize, columns: &Columns) {
        self.t.truncate(rows);
        self.x.truncate(rows * NX);
        self.u.truncate(rows * NU);
        self.estimates.truncate(rows * columns.ne());
        self.reference.truncate(rows * columns.nr());
        let (nq, nw) = columns.nb();
        self.quaternion.truncate(rows * nq);
        self.body_rates.truncate(rows * nw);
        self.attitude_setpoint.truncate(rows * columns.na());
        self.omega_r.truncate(rows);
        self.saturation.truncate(rows * NS);
    }
}
