//! Running a scenario to the end, scored as it goes (`std`).

#[cfg(feature = "std")]
use crate::control::{AnyEstimates, Controller};
use crate::error::Error;
use crate::metrics::MetricsConfig;
#[cfg(feature = "std")]
use crate::metrics::{Metrics, MetricsSummary};
use crate::model::Quadrotor;
#[cfg(feature = "std")]
use crate::reference::{AnyReference, Reference};
#[cfg(feature = "std")]
use crate::sim::Tick;
use crate::Real;

use super::Scenario;
#[cfg(feature = "std")]
use crate::sim::Simulation;
#[cfg(feature = "std")]
use core::ops::ControlFlow;

/// What a scored run ended with.
#[cfg(feature = "std")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOutcome {
    /// The scores over the rows recorded.
    pub metrics: MetricsSummary,
    /// The tick error that stopped the run early (the controller could not
    /// go on: e.g. the paper's law tumbling), or `None` for a whole run.
    pub stopped: Option<Error>,
}

/// The `[metrics]` section: how a run is scored ([`MetricsConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, deny_unknown_fields, bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned")
)]
pub struct MetricsSpec<T> {
    /// The settling band as a fraction of the step: 0.02.
    pub settle_band_fraction: T,
    /// The settling band \[m\]: 0.05.
    pub settle_band: T,
    /// The window the mean errors are taken over, at the end \[s\]: 10.
    pub last_window: T,
    /// The late scores (RMS, max, mean, angles) start here \[s\]: 10.
    pub late_from: T,
}

impl<T: Real> Default for MetricsSpec<T> {
    fn default() -> Self {
        let lit = crate::real::lit::<T>;
        Self { settle_band_fraction: lit(0.02), settle_band: lit(0.05), last_window: lit(10.0), late_from: lit(10.0) }
    }
}

impl<T: Real> Scenario<T> {
    /// How this scenario's runs are scored: its `[metrics]` section, the
    /// start position, the duration and the true plant's estimates (for
    /// the estimates' excursion).
    pub fn metrics_config(&self) -> Result<MetricsConfig<T>, Error> {
        let m = &self.metrics;
        let truth = match self.plant.model {
            super::PlantModel::Paper => self.plant.params(&self.params)?,
            super::PlantModel::RigidBody => self.true_airframe()?.params(),
        };
        let phi = crate::Estimates::true_values(&Quadrotor::new(truth)?).values;
        let truth = core::array::from_fn(|k| phi.get(k).copied().unwrap_or_else(T::zero));
        let config = MetricsConfig {
            settle_band_fraction: m.settle_band_fraction,
            settle_band: m.settle_band,
            last_window: m.last_window,
            duration: self.duration,
            late_from: m.late_from,
            step_start: self.initial_state.position,
            truth: Some(truth),
        };
        config.validate()?;
        Ok(config)
    }

    /// Runs the scenario (`std`) to the end, handing each of the N + 1 rows
    /// to `record` and scoring it: [`run_loop`](Self::run_loop) on
    /// [`simulation`](Self::simulation), or on
    /// [`rigid_body_loop`](Self::rigid_body_loop) for a `rigid_body` plant.
    #[cfg(feature = "std")]
    pub fn run(&self, record: impl FnMut(&Tick<T, AnyEstimates<T>>)) -> Result<RunOutcome, Error> {
        match self.plant.model {
            super::PlantModel::Paper => self.run_loop(self.simulation()?, record),
            super::PlantModel::RigidBody => self.run_loop(self.rigid_body_loop()?, record),
        }
    }

    /// Runs `sim` (this scenario's closed loop, built by
    /// [`closed_loop`](Self::closed_loop), [`simulation`](Self::simulation)
    /// or [`rigid_body_loop`](Self::rigid_body_loop))
    /// for the scenario's N ticks, handing each of the N + 1 rows to
    /// `record` and scoring it. Position errors are taken against the
    /// unshaped reference; a law that tracks none (the paper's) is scored
    /// against the scenario's [`reference`](Self::reference) all the same
    /// (its rows keep `reference: None`). A configuration error is an `Err`;
    /// a tick error stops the run and is reported in [`RunOutcome::stopped`].
    #[cfg(feature = "std")]
    pub fn run_loop<S: Simulation<T>>(
        &self,
        sim: S,
        mut record: impl FnMut(&Tick<T, <S::Controller as Controller<T>>::Estimates>),
    ) -> Result<RunOutcome, Error> {
        let whole = self.run_loop_until(sim, |row| {
            record(row);
            ControlFlow::<core::convert::Infallible>::Continue(())
        })?;
        match whole {
            ControlFlow::Continue(outcome) => Ok(outcome),
            ControlFlow::Break(never) => match never {},
        }
    }

    /// [`run_loop`](Self::run_loop) that the caller can stop early: after
    /// each row is scored, `record` returns [`ControlFlow::Continue`] to go
    /// on or [`ControlFlow::Break`] to stop there, and then the loop returns
    /// `Ok(ControlFlow::Break(b))` at once (no further tick, no scores).
    /// A whole run, or one stopped by a tick error, is
    /// `Ok(ControlFlow::Continue(outcome))` as from `run_loop`. This is how
    /// a host checks for an interrupt every few thousand ticks.
    ///
    /// ```
    /// use core::ops::ControlFlow;
    /// let s = safb_core::Scenario::<f64>::default();
    /// let mut rows = 0;
    /// let stopped = s.run_loop_until(s.closed_loop()?, |_| {
    ///     rows += 1;
    ///     if rows == 10 { ControlFlow::Break("enough") } else { ControlFlow::Continue(()) }
    /// })?;
    /// assert_eq!((stopped, rows), (ControlFlow::Break("enough"), 10));
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    #[cfg(feature = "std")]
    pub fn run_loop_until<S: Simulation<T>, B>(
        &self,
        mut sim: S,
        mut record: impl FnMut(&Tick<T, <S::Controller as Controller<T>>::Estimates>) -> ControlFlow<B>,
    ) -> Result<ControlFlow<B, RunOutcome>, Error> {
        let steps = self.steps()?;
        let mut metrics = Metrics::new(self.metrics_config()?)?;
        let scoring: Option<AnyReference<T>> = match sim.controller().reference_position(T::zero()) {
            None => Some(self.reference.build(&self.initial_state.position)?),
            Some(_) => None,
        };
        let plant = sim.rotor_map();
        let mut score = |row: &Tick<T, <S::Controller as Controller<T>>::Estimates>, controller: &S::Controller| {
            let on_bound = controller.on_bound();
            match &scoring {
                Some(r) => {
                    let scored = Tick { reference: Some(r.target(row.time).position), ..*row };
                    metrics.record(&scored, &plant, on_bound);
                }
                None => metrics.record(row, &plant, on_bound),
            }
        };
        for _ in 0..steps {
            match sim.tick() {
                Ok(row) => {
                    score(&row, sim.controller());
                    if let ControlFlow::Break(b) = record(&row) {
                        return Ok(ControlFlow::Break(b));
                    }
                }
                Err(e) => {
                    let outcome = RunOutcome { metrics: stopped(metrics.summary()), stopped: Some(e) };
                    return Ok(ControlFlow::Continue(outcome));
                }
            }
        }
        let outcome = match sim.peek() {
            Ok(row) => {
                score(&row, sim.controller());
                if let ControlFlow::Break(b) = record(&row) {
                    return Ok(ControlFlow::Break(b));
                }
                RunOutcome { metrics: metrics.summary(), stopped: None }
            }
            Err(e) => RunOutcome { metrics: stopped(metrics.summary()), stopped: Some(e) },
        };
        Ok(ControlFlow::Continue(outcome))
    }
}

/// A run stopped early did not stay finite to the end.
#[cfg(feature = "std")]
fn stopped(mut m: MetricsSummary) -> MetricsSummary {
    m.finite = false;
    m
}
