//! Run metrics (MODEL.md §8), accumulated tick by tick: no heap, no
//! stored run, `no_std`.
//!
//! A run feeds each [`Tick`] row to [`Metrics::record`] and reads a
//! [`MetricsSummary`] at the end:
//!
//! ```
//! use nalgebra::Vector3;
//! use safb_core::{ClosedLoop, Controller, Hold, Metrics, MetricsConfig, Params, Pid, PidGains, Quadrotor, State};
//! let nominal = Params::<f64>::paper();
//! let plant = Quadrotor::new(nominal.with_thrust_to_weight(2.0))?;
//! let target = Hold::new(Vector3::new(0.0, 0.0, 1.0), 0.0)?;
//! let mut x0 = State::zeros();
//! x0.position.z = 1.0;
//! let mut sim = ClosedLoop::new(plant, Pid::new(nominal, PidGains::default(), target, 1e-3)?, x0)?;
//! let mut metrics = Metrics::new(MetricsConfig::new(2.0, x0.position))?;
//! sim.run(2_000, |row| metrics.record(row, &plant, false))?;
//! let s = metrics.summary();
//! assert!(s.finite && s.position_rms < 1e-6);
//! # Ok::<(), safb_core::Error>(())
//! ```
//!
//! Sums are kept in `f64` whatever `T` (600 000 squared errors lose
//! nothing in f64 that f32 would).

use nalgebra::Vector3;

use crate::control::TrackingEstimates;
use crate::error::{finite, non_negative, positive, Error};
use crate::model::Quadrotor;
use crate::real::{lit, to_f64};
use crate::sim::Tick;
use crate::Real;

/// What [`Metrics`] needs to know about the run besides its rows.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct MetricsConfig<T: Real> {
    /// The relative settling band, a fraction of the step's size |p_ref − p_start| \[–\]: 0.02.
    pub settle_band_fraction: T,
    /// The absolute settling band \[m\]: 0.05.
    pub settle_band: T,
    /// The final window the mean errors are taken over \[s\]: 10.
    pub last_window: T,
    /// The run's duration \[s\] (so the last window is known while recording).
    pub duration: T,
    /// The position RMS is also reported over t ≥ this \[s\] (S2's "RMS after 10 s"): 10.
    pub late_from: T,
    /// The start position of a step \[m\] (the overshoot and relative band are against it).
    pub step_start: Vector3<T>,
    /// The true values of the controller's estimates (in its
    /// [`estimate_names`](crate::Controller::estimate_names) order), for the
    /// excursion max|φ̂k/φk − 1|; `None`: not scored. Extra estimates beyond
    /// 13, or truths beyond the controller's count, are ignored.
    pub truth: Option<TrackingEstimates<T>>,
}

impl<T: Real> MetricsConfig<T> {
    /// The defaults (2 %, 5 cm, last 10 s, late RMS from 10 s, no truth)
    /// for a run of `duration` \[s\] starting at `step_start` \[m\].
    pub fn new(duration: T, step_start: Vector3<T>) -> Self {
        Self {
            settle_band_fraction: lit(0.02),
            settle_band: lit(0.05),
            last_window: lit(10.0),
            duration,
            late_from: lit(10.0),
            step_start,
            truth: None,
        }
    }

    /// Every value finite and in range; the error names it.
    pub fn validate(&self) -> Result<(), Error> {
        non_negative("settle_band_fraction", self.settle_band_fraction)?;
        non_negative("settle_band", self.settle_band)?;
        positive("last_window", self.last_window)?;
        non_negative("duration", self.duration)?;
        finite("late_from", self.late_from)?;
        for &c in self.step_start.iter() {
            finite("step_start", c)?;
        }
        if let Some(truth) = &self.truth {
            for &c in truth {
                finite("truth", c)?;
            }
        }
        Ok(())
    }
}

/// The scores of a run, as plain `f64` (SI units, angles in rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MetricsSummary {
    /// Rows recorded (the finite ones are scored).
    pub ticks: u64,
    /// RMS over the rows of |p − p_ref|, p_ref the unshaped reference
    /// (`row.reference`; rows without one are not scored) \[m\].
    pub position_rms: f64,
    /// The same RMS over the rows with t ≥ `late_from` \[m\] (0 if none).
    pub position_rms_late: f64,
    /// max |p − p_ref| \[m\].
    pub position_max: f64,
    /// RMS of the tilt-angle error √(φ² + θ²) against level \[rad\].
    pub attitude_rms: f64,
    /// max √(φ² + θ²) \[rad\].
    pub attitude_max: f64,
    /// RMS of the yaw error |ψ − 0| \[rad\] (the scenarios fly at yaw 0).
    pub yaw_rms: f64,
    /// max |ψ| \[rad\].
    pub yaw_max: f64,
    /// Settling into the relative band: the last time \[s\] |p − p_ref| was
    /// above `settle_band_fraction`·|p_ref − step_start| (0 if never; with no
    /// step the band is 0, so any error counts).
    pub settling_time_fraction: f64,
    /// Settling into the absolute band: the last time \[s\] |p − p_ref| > `settle_band` (0 if never).
    pub settling_time_band: f64,
    /// Overshoot per axis (x, y, z) in % of the step:
    /// `100·max_t((p_i − start_i)/(ref_i − start_i) − 1)`, negative when the
    /// target was never reached; 0 for an axis with no step (|step| ≤ 1 µm).
    pub overshoot_percent: [f64; 3],
    /// The mean signed error p − p_ref per axis (x, y, z) over t ≥ duration − last_window \[m\].
    pub last_window_mean: [f64; 3],
    /// ∫ (U1² + U2² + U3² + U4²) dt of the applied inputs, each row's input
    /// held until the next row's time (the last row adds nothing) \[N²·s, mixed\].
    pub effort: f64,
    /// ∫ (U2² + U3² + U4²) dt, likewise.
    pub attitude_effort: f64,
    /// Fraction of rows whose rotors clipped (`row.saturated`) \[–\].
    pub saturated_fraction: f64,
    /// Rows whose rotors clipped.
    pub saturated_ticks: u64,
    /// max over rows and rotors of Ωi/Ωmax, Ωi² from the applied U through
    /// the plant's inverse rotor map (NaN if the plant has no Ωmax) \[–\].
    pub peak_rotor_fraction: f64,
    /// max acos(cos φ cos θ) \[rad\].
    pub max_tilt: f64,
    /// min z \[m\].
    pub min_altitude: f64,
    /// max |φ̂k/φk − 1| over the estimates whose truth is nonzero (0 without a truth).
    pub estimate_excursion: f64,
    /// Which estimate (its index) reached [`estimate_excursion`](Self::estimate_excursion).
    pub estimate_excursion_index: Option<usize>,
    /// Rows on which the controller reported an estimate on a bound.
    pub bound_hits: u64,
    /// Every recorded value (state, input, estimates, reference, time) was finite.
    pub finite: bool,
    /// The largest position error from `late_from` on \[m\].
    pub position_max_late: f64,
    /// The mean position error (its norm) from `late_from` on \[m\].
    pub position_mean_late: f64,
    /// The largest |φ|, |θ|, |ψ| from `late_from` on \[rad\].
    pub angle_max_late: f64,
    /// How far behind a moving reference the vehicle flies, from `late_from`
    /// on \[s\] (positive: behind): the τ of least squares in
    /// p(t) − p_ref(t) ≈ −τ ṗ_ref(t), ṗ_ref by central differences of the
    /// rows' references. `None` where the reference does not move (a step,
    /// a hold) or fewer than three rows from `late_from` on are scored.
    ///
    /// ```text
    /// τ = −Σ (p_k − r_k)·ṙ_k / Σ |ṙ_k|²,  ṙ_k = (r_{k+1} − r_{k−1}) / (t_{k+1} − t_{k−1})
    /// ```
    pub reference_lag: Option<f64>,
}

/// The kind of a [`MetricsSummary`] field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MetricKind {
    /// An `f64` score, finite in a finite run.
    Score,
    /// An `f64` that is NaN where it is undefined (see the field's doc).
    MaybeNan,
    /// An `Option<f64>`: `None` where it is undefined (see the field's doc).
    Optional,
    /// Three `f64` scores, per axis (x, y, z).
    Xyz,
    /// A `u64` count.
    Count,
    /// An `Option<usize>` index.
    Index,
    /// A `bool`.
    Flag,
}

/// One field of [`MetricsSummary`]: its name, its unit and its kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricField {
    /// The field's name (the key of the Python `metrics` dict, a sweep's column).
    pub name: &'static str,
    /// Its SI unit ("1" for a ratio, "%" for a percentage, "" for a count, index or flag).
    pub unit: &'static str,
    /// What it holds.
    pub kind: MetricKind,
}

const fn field(name: &'static str, unit: &'static str, kind: MetricKind) -> MetricField {
    MetricField { name, unit, kind }
}

impl MetricsSummary {
    /// Every field, in declaration order, with its unit: the one table of
    /// the scores' names and units (the Python package, its sweeps and
    /// its studies read it).
    pub const FIELDS: [MetricField; 27] = {
        use MetricKind::{Count, Flag, Index, MaybeNan, Optional, Score, Xyz};
        [
            field("ticks", "", Count),
            field("position_rms", "m", Score),
            field("position_rms_late", "m", Score),
            field("position_max", "m", Score),
            field("attitude_rms", "rad", Score),
            field("attitude_max", "rad", Score),
            field("yaw_rms", "rad", Score),
            field("yaw_max", "rad", Score),
            field("settling_time_fraction", "s", Score),
            field("settling_time_band", "s", Score),
            field("overshoot_percent", "%", Xyz),
            field("last_window_mean", "m", Xyz),
            field("effort", "N²·s", Score),
            field("attitude_effort", "N²·s", Score),
            field("saturated_fraction", "1", Score),
            field("saturated_ticks", "", Count),
            field("peak_rotor_fraction", "1", MaybeNan),
            field("max_tilt", "rad", Score),
            field("min_altitude", "m", Score),
            field("estimate_excursion", "1", Score),
            field("estimate_excursion_index", "", Index),
            field("bound_hits", "", Count),
            field("finite", "", Flag),
            field("position_max_late", "m", Score),
            field("position_mean_late", "m", Score),
            field("angle_max_late", "rad", Score),
            field("reference_lag", "s", Optional),
        ]
    };

    /// The scores that stay finite in a finite run (the [`MetricKind::Score`]
    /// and [`MetricKind::Xyz`] fields, each axis under its field's name), in
    /// [`FIELDS`](Self::FIELDS) order.
    #[must_use]
    pub fn scores(&self) -> [(&'static str, f64); 24] {
        let s = self;
        let ([o0, o1, o2], [l0, l1, l2]) = (s.overshoot_percent, s.last_window_mean);
        [
            ("position_rms", s.position_rms),
            ("position_rms_late", s.position_rms_late),
            ("position_max", s.position_max),
            ("attitude_rms", s.attitude_rms),
            ("attitude_max", s.attitude_max),
            ("yaw_rms", s.yaw_rms),
            ("yaw_max", s.yaw_max),
            ("settling_time_fraction", s.settling_time_fraction),
            ("settling_time_band", s.settling_time_band),
            ("overshoot_percent", o0),
            ("overshoot_percent", o1),
            ("overshoot_percent", o2),
            ("last_window_mean", l0),
            ("last_window_mean", l1),
            ("last_window_mean", l2),
            ("effort", s.effort),
            ("attitude_effort", s.attitude_effort),
            ("saturated_fraction", s.saturated_fraction),
            ("max_tilt", s.max_tilt),
            ("min_altitude", s.min_altitude),
            ("estimate_excursion", s.estimate_excursion),
            ("position_max_late", s.position_max_late),
            ("position_mean_late", s.position_mean_late),
            ("angle_max_late", s.angle_max_late),
        ]
    }

    /// The first of [`scores`](Self::scores) that is not finite: a plant
    /// driven to ~1e154 and beyond stays finite but its squared errors do not.
    #[must_use]
    pub fn overflowed(&self) -> Option<(&'static str, f64)> {
        self.scores().into_iter().find(|(_, v)| !v.is_finite())
    }
}

/// √x in f64 with the crate's float math (the FPU's with `std`).
#[inline(always)]
fn sqrt(x: f64) -> f64 {
    nalgebra::ComplexField::sqrt(x)
}

/// acos x in f64 with the crate's float math.
fn acos(x: f64) -> f64 {
    nalgebra::ComplexField::acos(x)
}

/// Accumulates a run's [`MetricsSummary`] row by row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics<T: Real> {
    config: MetricsConfig<T>,
    summary: MetricsSummary,
    position_sq: f64,
    position_late_sq: f64,
    position_scored: u64,
    position_late_scored: u64,
    position_late_sum: f64,
    attitude_sq: f64,
    attitude_max_sq: f64,
    min_cos_tilt: f64,
    yaw_sq: f64,
    finite_ticks: u64,
    overshoot: [f64; 3],
    last_sum: [f64; 3],
    last_count: u64,
    /// The previous row's time and Σ U², Σ U2..U4².
    previous: Option<(f64, f64, f64)>,
    /// The largest squared rotor speed seen, Ωmax (0 before the first row),
    /// and whether a row's plant had no rotor limit (the fraction is then NaN).
    peak_speed_sq: f64,
    rotor_limit: f64,
    unlimited: bool,
    /// 1 / (each estimate's true value), 0 where it is 0 (not scored).
    truth_inverse: [f64; 13],
    lag: LagSums,
}

/// The sums of [`MetricsSummary::reference_lag`]'s least squares.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct LagSums {
    /// The last two late scored rows' (time, reference, error), the older
    /// first, for the reference's central difference; how many are held.
    rows: [(f64, [f64; 3], [f64; 3]); 2],
    held: u8,
    /// Σ e·ṙ and Σ |ṙ|² over the late rows with a central difference.
    cross: f64,
    power: f64,
}

impl LagSums {
    /// One late scored row: the middle one of the last three gets its
    /// reference's central difference, paired with its error.
    fn record(&mut self, t: f64, reference: [f64; 3], error: [f64; 3]) {
        let [(t0, r0, _), newer @ (_, _, e1)] = self.rows;
        if self.held == 2 && t > t0 {
            let h = t - t0;
            let rate = [(reference[0] - r0[0]) / h, (reference[1] - r0[1]) / h, (reference[2] - r0[2]) / h];
            self.cross += e1[0] * rate[0] + e1[1] * rate[1] + e1[2] * rate[2];
            self.power += rate[0] * rate[0] + rate[1] * rate[1] + rate[2] * rate[2];
        }
        self.rows = [newer, (t, reference, error)];
        self.held = (self.held + 1).min(2);
    }

    /// τ = −Σ e·ṙ / Σ |ṙ|², `None` when the reference did not move.
    fn lag(&self) -> Option<f64> {
        (self.power > 0.0).then(|| -self.cross / self.power)
    }
}

impl<T: Real> Metrics<T> {
    /// Empty, for a run described by `config` (validated).
    pub fn new(config: MetricsConfig<T>) -> Result<Self, Error> {
        config.validate()?;
        let summary = MetricsSummary { min_altitude: f64::INFINITY, finite: true, ..MetricsSummary::default() };
        Ok(Self {
            config,
            summary,
            position_sq: 0.0,
            position_late_sq: 0.0,
            position_scored: 0,
            position_late_scored: 0,
            position_late_sum: 0.0,
            attitude_sq: 0.0,
            attitude_max_sq: 0.0,
            min_cos_tilt: 1.0,
            yaw_sq: 0.0,
            finite_ticks: 0,
            overshoot: [f64::NEG_INFINITY; 3],
            last_sum: [0.0; 3],
            last_count: 0,
            previous: None,
            peak_speed_sq: 0.0,
            rotor_limit: 0.0,
            unlimited: false,
            truth_inverse: config
                .truth
                .map_or([0.0; 13], |truth| truth.map(|v| if to_f64(v) == 0.0 { 0.0 } else { 1.0 / to_f64(v) })),
            lag: LagSums::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MetricsConfig<T> {
        &self.config
    }

    /// Adds one row of the run. `plant` gives the rotor map and Ωmax (the
    /// plant the loop flies); `on_bound` is the controller's
    /// [`Diagnostics::on_bound`](crate::Diagnostics::on_bound) after the tick
    /// (`false` when not scored). Never panics, never allocates; a
    /// non-finite value marks the run non-finite and is left out of the sums.
    pub fn record<E: AsRef<[T]>>(&mut self, row: &Tick<T, E>, plant: &Quadrotor<T>, on_bound: bool) {
        let s = &mut self.summary;
        s.ticks += 1;
        let t = to_f64(row.time);
        let x = &row.state;
        let u = row.input.to_array().map(to_f64);
        let mut finite = t.is_finite() && x.is_finite() && u.iter().all(|v| v.is_finite());
        finite &= row.estimates.as_ref().iter().all(nalgebra::ComplexField::is_finite);
        if let Some(r) = &row.reference {
            finite &= r.iter().all(nalgebra::ComplexField::is_finite);
        }
        if !finite {
            s.finite = false;
            return;
        }
        self.finite_ticks += 1;
        let f = |v: T| to_f64(v);

        // Effort: the previous row's input held until this row.
        let [u1, u2, u3, u4] = u;
        let attitude_sq = u2 * u2 + u3 * u3 + u4 * u4;
        let all_sq = u1 * u1 + attitude_sq;
        if let Some((t0, all0, att0)) = self.previous {
            let h = t - t0;
            s.effort += all0 * h;
            s.attitude_effort += att0 * h;
        }
        self.previous = Some((t, all_sq, attitude_sq));

        // Attitude.
        let (phi, theta, psi) = (f(x.attitude.x), f(x.attitude.y), f(x.attitude.z));
        let tilt_sq = phi * phi + theta * theta;
        self.attitude_sq += tilt_sq;
        // Maxima of monotone functions: the square root and acos at the summary.
        self.attitude_max_sq = self.attitude_max_sq.max(tilt_sq);
        self.yaw_sq += psi * psi;
        s.yaw_max = s.yaw_max.max(psi.abs());
        self.min_cos_tilt = self.min_cos_tilt.min(f(row.cos_tilt));
        s.min_altitude = s.min_altitude.min(f(x.position.z));
        let late = t >= f(self.config.late_from);
        if late {
            s.angle_max_late = s.angle_max_late.max(phi.abs()).max(theta.abs()).max(psi.abs());
        }

        // Position against the unshaped reference.
        if let Some(r) = &row.reference {
            let p = [f(x.position.x), f(x.position.y), f(x.position.z)];
            let rf = [f(r.x), f(r.y), f(r.z)];
            let st = [f(self.config.step_start.x), f(self.config.step_start.y), f(self.config.step_start.z)];
            let e = [p[0] - rf[0], p[1] - rf[1], p[2] - rf[2]];
            let e_sq = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            let e_norm = sqrt(e_sq);
            self.position_sq += e_sq;
            self.position_scored += 1;
            if late {
                self.position_late_sq += e_sq;
                self.position_late_sum += e_norm;
                self.position_late_scored += 1;
                s.position_max_late = s.position_max_late.max(e_norm);
                self.lag.record(t, rf, e);
            }
            s.position_max = s.position_max.max(e_norm);
            let step = [rf[0] - st[0], rf[1] - st[1], rf[2] - st[2]];
            let step_norm = sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]);
            if e_norm > f(self.config.settle_band_fraction) * step_norm {
                s.settling_time_fraction = t;
            }
            if e_norm > f(self.config.settle_band) {
                s.settling_time_band = t;
            }
            for (((o, &pi), &si), &di) in self.overshoot.iter_mut().zip(p.iter()).zip(st.iter()).zip(step.iter()) {
                if di.abs() > 1e-6 {
                    *o = o.max((pi - si) / di - 1.0);
                }
            }
            if t >= f(self.config.duration) - f(self.config.last_window) {
                for (sum, &ei) in self.last_sum.iter_mut().zip(e.iter()) {
                    *sum += ei;
                }
                self.last_count += 1;
            }
        }

        // Actuators.
        if row.saturated {
            s.saturated_ticks += 1;
        }
        // The peak Ω/Ωmax is √(max Ω²)/Ωmax (monotone: the same bits as the
        // max of the per-row fractions), taken in `summary`.
        let speeds = plant.rotor_speeds_squared(&row.input);
        self.peak_speed_sq = speeds.iter().fold(self.peak_speed_sq, |m, &w| m.max(f(w)));
        // No Ωmax on one row makes the fraction NaN for good.
        match plant.params().max_rotor_speed {
            Some(w_max) if f(w_max) > 0.0 => self.rotor_limit = f(w_max),
            _ => self.unlimited = true,
        }

        // Estimates: |φ̂/φ − 1|, by the reciprocal taken once.
        if self.config.truth.is_some() {
            // The row's largest first (in registers), then one comparison with the run's.
            let mut row_max: Option<(f64, usize)> = None;
            for (k, (&est, &inverse)) in row.estimates.as_ref().iter().zip(self.truth_inverse.iter()).enumerate() {
                if inverse != 0.0 {
                    let excursion = (f(est) * inverse - 1.0).abs();
                    if row_max.is_none_or(|(largest, _)| excursion > largest) {
                        row_max = Some((excursion, k));
                    }
                }
            }
            if let Some((excursion, k)) = row_max {
                if excursion > s.estimate_excursion || s.estimate_excursion_index.is_none() {
                    s.estimate_excursion = excursion;
                    s.estimate_excursion_index = Some(k);
                }
            }
        }
        if on_bound {
            s.bound_hits += 1;
        }
    }

    /// The scores so far.
    pub fn summary(&self) -> MetricsSummary {
        let mut s = self.summary;
        let rms = |sum: f64, n: u64| if n > 0 { sqrt(sum / n as f64) } else { 0.0 };
        s.position_rms = rms(self.position_sq, self.position_scored);
        s.position_rms_late = rms(self.position_late_sq, self.position_late_scored);
        let late = self.position_late_scored;
        s.position_mean_late = if late > 0 { self.position_late_sum / late as f64 } else { 0.0 };
        let finite_ticks = self.finite_ticks;
        s.attitude_rms = rms(self.attitude_sq, finite_ticks);
        s.attitude_max = sqrt(self.attitude_max_sq);
        s.max_tilt = acos(self.min_cos_tilt.clamp(-1.0, 1.0));
        s.yaw_rms = rms(self.yaw_sq, finite_ticks);
        s.overshoot_percent = self.overshoot.map(|o| if o.is_finite() { 100.0 * o } else { 0.0 });
        let n = self.last_count;
        s.last_window_mean = self.last_sum.map(|v| if n > 0 { v / n as f64 } else { 0.0 });
        s.saturated_fraction = if s.ticks > 0 { s.saturated_ticks as f64 / s.ticks as f64 } else { 0.0 };
        if self.unlimited {
            s.peak_rotor_fraction = f64::NAN;
        } else if self.rotor_limit > 0.0 {
            s.peak_rotor_fraction = sqrt(self.peak_speed_sq) / self.rotor_limit;
        }
        if !s.min_altitude.is_finite() {
            s.min_altitude = 0.0;
        }
        s.reference_lag = self.lag.lag();
        s
    }
}
