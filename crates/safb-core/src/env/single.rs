//! One vehicle: its scenario, the episode's closed loop, reference and
//! streams, the step and the episode's end.

use crate::error::Error;
use crate::{
    AnyController, AnyReference, ClosedLoop, Input, MeasurementNoise, NormalStream, Params, Reference, ReferencePoint,
    Scenario, State,
};

use super::{ActionMap, EnvConfig, EpisodeStatus};

pub use crate::params::DEFAULT_THRUST_TO_WEIGHT;

/// What one step returned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Step {
    /// The step's reward (see [`RewardWeights`](super::RewardWeights)).
    pub reward: f64,
    /// The episode ended by a termination ([`Env::status`] says which).
    pub terminated: bool,
    /// The episode reached the scenario's duration without terminating.
    pub truncated: bool,
}

/// One vehicle's environment: a [`Scenario`]'s closed loop (plant, law,
/// reference, disturbance, noise) stepped for normalised actions, with
/// the reward, termination, truncation, observation and randomisation of
/// an [`EnvConfig`].
///
/// An episode is seeded: [`reset`](Self::reset) starts one from a seed,
/// whose [`NormalStream`] draws the episode's randomisation, the seeds of
/// its noise and gust and the seed of the next episode
/// ([`step_or_reset`](Self::step_or_reset)).
///
/// ```
/// use safb_core::{env::{Env, EnvConfig, MAX_OBS_DIM}, Scenario};
/// let mut s = Scenario::<f64>::default();
/// s.initial_state.position.z = 1.0;
/// let mut env = Env::new(s, EnvConfig::default())?;
/// let mut obs = [0f32; MAX_OBS_DIM];
/// env.reset(7, &mut obs)?;
/// let step = env.step(&[0.0; 4], &mut obs).unwrap(); // hover thrust
/// assert!(!step.terminated && !step.truncated);
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Env {
    config: EnvConfig,
    base: Scenario<f64>,
    sim: ClosedLoop<f64, AnyController<f64>>,
    reference: AnyReference<f64>,
    observation_noise: Option<MeasurementNoise<f64>>,
    stream: NormalStream,
    /// Ticks per episode (the scenario's duration over dt).
    ticks: usize,
    actions: ActionMap,
    status: EpisodeStatus,
    ended: bool,
}

/// The scenario with a rotor limit ([`DEFAULT_THRUST_TO_WEIGHT`] where it has none).
fn with_rotor_limit(mut s: Scenario<f64>) -> Scenario<f64> {
    if s.params.max_rotor_speed.is_none() && s.plant.thrust_to_weight.is_none() {
        s.params = s.params.with_thrust_to_weight(DEFAULT_THRUST_TO_WEIGHT);
    }
    s
}

/// `a + b`, element by element.
fn add(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let mut out = a;
    for (o, v) in out.iter_mut().zip(b) {
        *o += v;
    }
    out
}

impl Env {
    /// The environment of `scenario` (thrust-to-weight
    /// [`DEFAULT_THRUST_TO_WEIGHT`] where it has no rotor limit) under a
    /// validated `config`; it starts above the ground (z > 0). Its episode
    /// has not begun: call [`reset`](Self::reset).
    pub fn new(scenario: Scenario<f64>, config: EnvConfig) -> Result<Self, Error> {
        config.validate()?;
        let base = with_rotor_limit(scenario);
        let z = base.initial_state.position.z;
        if z.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(Error::InvalidParameter {
                name: "initial_state.position.z",
                value: z,
                requirement: "above the ground (z > 0), which ends an episode",
            });
        }
        let mut env = Self::episode(base, NormalStream::new(0), config)?;
        env.ended = true;
        Ok(env)
    }

    /// The episode drawn from `stream` on `base`, randomised per `config`.
    fn episode(base: Scenario<f64>, mut stream: NormalStream, config: EnvConfig) -> Result<Self, Error> {
        let s = config.randomize.episode(&base, &mut stream)?;
        let sim = s.simulation()?;
        let mut reference = s.reference.build(&s.initial_state.position)?;
        reference.start(s.initial_state.position, s.initial_state.attitude.z);
        let observation_noise = if s.noise.is_off() {
            None
        } else {
            let mut levels = s.noise;
            levels.seed = stream.next_u64();
            Some(MeasurementNoise::new(levels)?)
        };
        let actions = ActionMap::new(&config, sim.plant().params())?;
        let ticks = s.steps()?;
        Ok(Self {
            config,
            base,
            sim,
            reference,
            observation_noise,
            stream,
            ticks,
            actions,
            status: EpisodeStatus::Running,
            ended: false,
        })
    }

    /// A new episode from `seed`, its first observation written to `obs`
    /// (the first [`obs_dim`](EnvConfig::obs_dim) values).
    pub fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), Error> {
        *self = Self::episode(self.base.clone(), NormalStream::new(seed), self.config)?;
        self.observe(obs);
        Ok(())
    }

    /// One step ([`frame_skip`](EnvConfig::frame_skip) ticks) for `action`,
    /// clipped to [−1, 1]⁴: the reward, terminated and truncated, the new
    /// observation written to `obs`. `None`, and nothing done, once the
    /// episode has ended (or before the first [`reset`](Self::reset)).
    pub fn step(&mut self, action: &[f64; 4], obs: &mut [f32]) -> Option<Step> {
        if self.ended {
            return None;
        }
        let a = action.map(|ai| ai.clamp(-1.0, 1.0));
        let u = self.actions.input(self.sim.plant(), &a);
        let cfg = &self.config;
        for _ in 0..cfg.frame_skip {
            let ok = if cfg.residual {
                self.sim.tick_with(|law| Input::from_array(add(law.to_array(), u.to_array()))).is_ok()
            } else {
                self.sim.tick_open(&u).is_ok()
            };
            self.status = if ok { EpisodeStatus::of(self.sim.state(), &cfg.bounds) } else { EpisodeStatus::Refused };
            if self.status != EpisodeStatus::Running || self.sim.tick_index() >= self.ticks {
                break;
            }
        }
        let terminated = self.status != EpisodeStatus::Running;
        let truncated = !terminated && self.sim.tick_index() >= self.ticks;
        self.ended = terminated || truncated;
        let target = self.target();
        let reward = cfg.weights.reward(self.sim.state(), &target, &a, terminated);
        self.observe_against(obs, &target);
        Some(Step { reward, terminated, truncated })
    }

    /// One step with Gymnasium's `NEXT_STEP` auto-reset: once the episode
    /// has ended, the action is ignored, a new episode starts from a seed
    /// drawn from the ended one's stream, and its first observation comes
    /// with reward 0, terminated and truncated false.
    pub fn step_or_reset(&mut self, action: &[f64; 4], obs: &mut [f32]) -> Result<Step, Error> {
        if let Some(step) = self.step(action, obs) {
            return Ok(step);
        }
        let seed = self.stream.next_u64();
        self.reset(seed, obs)?;
        Ok(Step::default())
    }

    /// The observation of the current state written to `obs`: x (paper
    /// order, measured with the observation noise), then with
    /// [`observe_error`](EnvConfig::observe_error) p − p_d and v − v_d
    /// against the unshaped reference at t; float32, as Gymnasium's Box
    /// declares it. Each call draws the observation noise afresh.
    pub fn observe(&mut self, obs: &mut [f32]) {
        let target = self.target();
        self.observe_against(obs, &target);
    }

    /// [`observe`](Self::observe) with p_d(t), v_d(t) already evaluated.
    fn observe_against(&mut self, obs: &mut [f32], target: &ReferencePoint<f64>) {
        let x = *self.sim.state();
        let measured = match self.observation_noise.as_mut() {
            Some(n) => n.measure(&x),
            None => x,
        };
        #[allow(clippy::cast_possible_truncation)]
        for (o, v) in obs.iter_mut().zip(measured.to_paper_array()) {
            *o = v as f32;
        }
        if self.config.observe_error {
            let ep = measured.position - target.position;
            let ev = measured.velocity - target.velocity;
            #[allow(clippy::cast_possible_truncation)]
            for (o, v) in obs.iter_mut().skip(12).zip([ep.x, ep.y, ep.z, ev.x, ev.y, ev.z]) {
                *o = v as f32;
            }
        }
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The scenario every episode starts from (with its rotor limit).
    #[must_use]
    pub fn scenario(&self) -> &Scenario<f64> {
        &self.base
    }

    /// The episode's closed loop.
    #[must_use]
    pub fn closed_loop(&self) -> &ClosedLoop<f64, AnyController<f64>> {
        &self.sim
    }

    /// The true state x.
    #[must_use]
    pub fn state(&self) -> &State<f64> {
        self.sim.state()
    }

    /// t \[s\] of the episode.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The unshaped reference at t: p_d(t), v_d(t), …
    #[must_use]
    pub fn target(&self) -> ReferencePoint<f64> {
        self.reference.target(self.sim.time())
    }

    /// The episode's true plant parameters (after randomisation).
    #[must_use]
    pub fn plant_params(&self) -> &Params<f64> {
        self.sim.plant().params()
    }

    /// The episode's action mapping.
    #[must_use]
    pub fn action_map(&self) -> &ActionMap {
        &self.actions
    }

    /// Why the last episode ended, or [`Running`](EpisodeStatus::Running).
    #[must_use]
    pub fn status(&self) -> EpisodeStatus {
        self.status
    }

    /// Whether the episode has ended (or not begun): the next
    /// [`step`](Self::step) is refused, [`step_or_reset`](Self::step_or_reset) resets.
    #[must_use]
    pub fn has_ended(&self) -> bool {
        self.ended
    }

    /// Ticks per episode: the scenario's duration over dt.
    #[must_use]
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// Steps per episode before truncation: ticks over frame_skip, rounded up.
    #[must_use]
    pub fn max_episode_steps(&self) -> usize {
        self.ticks.div_ceil(self.config.frame_skip)
    }

    /// The time one step advances, frame_skip · dt \[s\].
    #[must_use]
    pub fn step_dt(&self) -> f64 {
        self.base.dt * self.config.frame_skip as f64
    }
}
