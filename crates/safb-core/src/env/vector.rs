//! N vehicles stepped together, with the `NEXT_STEP` auto-reset.

use std::vec::Vec;

use crate::error::Error;
use crate::Scenario;

use super::{Env, EnvConfig};

/// N [`Env`]s under one [`EnvConfig`], stepped for one row of actions
/// each, with Gymnasium's `NEXT_STEP` auto-reset
/// ([`Env::step_or_reset`]): a vehicle whose episode ended on the
/// previous step ignores its action and starts a new episode, seeded from
/// its own stream.
///
/// ```
/// use safb_core::{env::{EnvConfig, VecEnv}, Scenario};
/// let mut s = Scenario::<f64>::default();
/// s.initial_state.position.z = 1.0;
/// s.duration = 0.002; // two ticks an episode
/// let mut envs = VecEnv::new(&[s], 3, EnvConfig::default())?;
/// let d = envs.obs_dim();
/// let (mut obs, mut reward) = (vec![0f32; 3 * d], vec![0.0; 3]);
/// let (mut terminated, mut truncated) = (vec![false; 3], vec![false; 3]);
/// envs.reset(&[1, 2, 3], &mut obs)?;
/// for _ in 0..2 {
///     envs.step(&[[0.0; 4]; 3], &mut obs, &mut reward, &mut terminated, &mut truncated)?;
/// }
/// assert_eq!(truncated, [true; 3]);
/// envs.step(&[[0.0; 4]; 3], &mut obs, &mut reward, &mut terminated, &mut truncated)?; // the reset
/// assert_eq!((reward, truncated), (vec![0.0; 3], vec![false; 3]));
/// assert!(envs.envs().iter().all(|e| e.time() == 0.0));
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct VecEnv {
    config: EnvConfig,
    envs: Vec<Env>,
}

/// An `InvalidParameter` for a slice of `len` entries where `n` are wanted.
fn length(name: &'static str, len: usize) -> Error {
    Error::InvalidParameter { name, value: len as f64, requirement: "one entry (row) per vehicle" }
}

impl VecEnv {
    /// `num_envs` vehicles, vehicle i on `scenarios[i]`, or all on
    /// `scenarios[0]` when one is given.
    pub fn new(scenarios: &[Scenario<f64>], num_envs: usize, config: EnvConfig) -> Result<Self, Error> {
        Self::new_in(scenarios, num_envs, config, Vec::new())
    }

    /// [`new`](Self::new), the vehicles pushed into `storage` (cleared
    /// first): a caller that reserves its room beforehand
    /// (`Vec::try_reserve_exact`) sees an allocation failure its own way.
    pub fn new_in(
        scenarios: &[Scenario<f64>],
        num_envs: usize,
        config: EnvConfig,
        mut storage: Vec<Env>,
    ) -> Result<Self, Error> {
        if num_envs == 0 || scenarios.is_empty() || (scenarios.len() != 1 && scenarios.len() != num_envs) {
            return Err(Error::InvalidParameter {
                name: "num_envs",
                value: num_envs as f64,
                requirement: ">= 1, and the number of scenarios given unless one is",
            });
        }
        storage.clear();
        for i in 0..num_envs {
            let s = scenarios.get(i).or(scenarios.first()).cloned().unwrap_or_default();
            storage.push(Env::new(s, config)?);
        }
        Ok(Self { config, envs: storage })
    }

    /// The configuration every vehicle shares.
    #[must_use]
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The observation's length of one vehicle.
    #[must_use]
    pub fn obs_dim(&self) -> usize {
        self.config.obs_dim()
    }

    /// N, the number of vehicles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there is no vehicle (never, once built).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The vehicles.
    #[must_use]
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// The vehicles, to step them another way (on threads): each
    /// [`Env::step_or_reset`] is what [`step`](Self::step) runs.
    pub fn envs_mut(&mut self) -> &mut [Env] {
        &mut self.envs
    }

    /// Starts every vehicle's episode, vehicle i from `seeds[i]`; `obs`
    /// gets the (N, obs_dim) observations, row by row.
    pub fn reset(&mut self, seeds: &[u64], obs: &mut [f32]) -> Result<(), Error> {
        let d = self.obs_dim();
        if seeds.len() != self.envs.len() {
            return Err(length("seeds", seeds.len()));
        }
        if obs.len() != self.envs.len() * d {
            return Err(length("obs", obs.len()));
        }
        for ((env, &seed), o) in self.envs.iter_mut().zip(seeds).zip(obs.chunks_mut(d)) {
            env.reset(seed, o)?;
        }
        Ok(())
    }

    /// One step of every vehicle for `actions` (N rows), with the
    /// auto-reset: the (N, obs_dim) observations, the rewards and the
    /// flags written to the four slices.
    pub fn step(
        &mut self,
        actions: &[[f64; 4]],
        obs: &mut [f32],
        reward: &mut [f64],
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> Result<(), Error> {
        let (n, d) = (self.envs.len(), self.obs_dim());
        if actions.len() != n {
            return Err(length("actions", actions.len()));
        }
        if obs.len() != n * d || reward.len() != n || terminated.len() != n || truncated.len() != n {
            return Err(length("obs", obs.len()));
        }
        let rows = self.envs.iter_mut().zip(actions).zip(obs.chunks_mut(d));
        for ((((env, a), o), r), (te, tr)) in rows.zip(reward).zip(terminated.iter_mut().zip(truncated)) {
            let step = env.step_or_reset(a, o)?;
            (*r, *te, *tr) = (step.reward, step.terminated, step.truncated);
        }
        Ok(())
    }
}
