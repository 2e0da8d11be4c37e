//! One run's rows, written straight into its slices of the recording.

use safb_core::Tick;

use super::layout::Columns;
use super::{NA, NQ, NR, NS, NU, NW, NX};

/// One run's slices of the output arrays: each recorded row is written
/// straight into them. `t` may be empty (a batch keeps run 0's only).
pub(super) struct SliceSink<'a> {
    t: std::slice::IterMut<'a, f64>,
    x: std::slice::ChunksExactMut<'a, f64>,
    u: std::slice::ChunksExactMut<'a, f64>,
    estimates: std::slice::ChunksExactMut<'a, f64>,
    reference: std::slice::ChunksExactMut<'a, f64>,
    quaternion: std::slice::ChunksExactMut<'a, f64>,
    body_rates: std::slice::ChunksExactMut<'a, f64>,
    attitude_setpoint: std::slice::ChunksExactMut<'a, f64>,
    omega_r: std::slice::IterMut<'a, f64>,
    saturation: std::slice::ChunksExactMut<'a, bool>,
    /// The rows written so far.
    pub(super) rows: usize,
}

impl<'a> SliceSink<'a> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        t: &'a mut [f64],
        x: &'a mut [f64],
        u: &'a mut [f64],
        estimates: &'a mut [f64],
        reference: &'a mut [f64],
        [quaternion, body_rates]: [&'a mut [f64]; 2],
        attitude_setpoint: &'a mut [f64],
        omega_r: &'a mut [f64],
        saturation: &'a mut [bool],
        columns: &Columns,
    ) -> Self {
        Self {
            t: t.iter_mut(),
            x: x.chunks_exact_mut(NX),
            u: u.chunks_exact_mut(NU),
            estimates: estimates.chunks_exact_mut(columns.ne().max(1)),
            reference: reference.chunks_exact_mut(NR),
            quaternion: quaternion.chunks_exact_mut(NQ),
            body_rates: body_rates.chunks_exact_mut(NW),
            attitude_setpoint: attitude_setpoint.chunks_exact_mut(NA),
            omega_r: omega_r.iter_mut(),
            saturation: saturation.chunks_exact_mut(NS),
            rows: 0,
        }
    }

    /// Records one row (the slices have exactly one row per recorded tick).
    #[inline]
    pub(super) fn push<E: AsRef<[f64]>>(&mut self, tick: &Tick<f64, E>) {
        self.rows += 1;
        if let Some(t) = self.t.next() {
            *t = tick.time;
        }
        if let Some(x) = self.x.next() {
            x.copy_from_slice(&tick.state.to_paper_array());
        }
        if let Some(u) = self.u.next() {
            u.copy_from_slice(&tick.input.to_array());
        }
        if let Some(e) = self.estimates.next() {
            e.iter_mut().zip(tick.estimates.as_ref()).for_each(|(d, s)| *d = *s);
        }
        if let (Some(r), Some(p)) = (self.reference.next(), tick.reference) {
            r.copy_from_slice(p.as_slice());
        }
        if let Some(b) = tick.body {
            if let (Some(q), Some(w)) = (self.quaternion.next(), self.body_rates.next()) {
                let a = b.attitude;
                q.copy_from_slice(&[a.w, a.i, a.j, a.k]);
                w.copy_from_slice(b.body_rates.as_slice());
            }
        }
        if let (Some(a), Some(s)) = (self.attitude_setpoint.next(), tick.attitude_setpoint) {
            a.copy_from_slice(s.as_slice());
        }
        if let Some(w) = self.omega_r.next() {
            *w = tick.omega_r;
        }
        if let Some(s) = self.saturation.next() {
            let c = tick.saturation;
            s.copy_from_slice(&[c.thrust, c.roll, c.pitch, c.yaw]);
        }
    }
}
