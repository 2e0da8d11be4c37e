//! `VecQuadrotor`, the engine of `safb.gym`, over the core's [`VecEnv`] (reward, termination, observation, actions,
//! randomisation and auto-reset are [`safb_core::env`]'s): it converts options and arrays, and steps on rayon.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::{prelude::*, types::PyDict};
use rayon::prelude::*;
use safb_core::env::{ActionMode, EnvConfig, Randomize, RewardWeights, VecEnv, MAX_OBS_DIM};

use crate::convert::{capped_vec, rows_into, scenario_list, vector, FloatArg, Int};
use crate::errors::{type_error, value_error, CoreResultExt};

/// The most vehicles one `VecQuadrotor` holds (2²⁰): more are refused before any is built (each takes a few KiB).
pub const MAX_NUM_ENVS: usize = 1 << 20;

/// `randomize={key: half-width}` as the core's [`Randomize`] (enabled when any key is given).
fn randomize_of(d: Option<&Bound<'_, PyDict>>) -> PyResult<Randomize> {
    let mut r = Randomize::default();
    for (k, v) in d.into_iter().flat_map(PyDictMethods::iter) {
        let key: String = k.extract().map_err(|_| type_error("randomize: keys must be strings"))?;
        let value: f64 =
            v.extract().map_err(|_| type_error(format!("randomize[{key:?}] must be a float, got {}", v.get_type())))?;
        let unknown = || value_error(format!("randomize has no key {key:?}; keys: {}", Randomize::KEYS.join(", ")));
        (*r.half_width_mut(&key).ok_or_else(unknown)?, r.enabled) = (value, true);
    }
    Ok(r)
}

/// N vehicles, each a scenario's closed loop, stepped together for one (N, 4) action array with the GIL released
/// (on rayon from `parallel_threshold` vehicles up). The engine of `safb.gym`; see its docs for the observation,
/// action, reward and termination.
///
/// Parameters
/// ----------
/// scenarios : Scenario or sequence of Scenario
///     One for every vehicle, or one per vehicle.
/// num_envs : int, optional
///     N (default: the number of scenarios), at most 1048576 (`MAX_NUM_ENVS`).
/// action : {"thrust", "rotor_speeds"}, default "thrust"
///     What an action in [-1, 1]⁴ maps to.
/// residual, residual_scale : bool, float, default False, 0.25
///     Whether the scenario's law flies and the action adds to its command, scaled (≥ 0).
/// observe_error : bool, default True
///     Whether the observation has the tracking error (18 values, else 12).
/// frame_skip : int, default 1
///     Ticks per env step.
/// alive_bonus, position_weight, velocity_weight, effort_weight, crash_penalty : float
///     The reward's weights (defaults 1, 1, 0.1, 0.01, 100; all but the first ≥ 0).
/// bounds : tuple of 3 floats, default (5.0, 5.0, 5.0)
///     The box's half-widths bx, by and height bz, metres.
/// randomize : dict, optional
///     Half-widths of the per-episode uniform draws (see `safb.gym`).
/// parallel_threshold : int, default 512
///     From how many vehicles a step runs on rayon.
///
/// Raises
/// ------
/// ValueError
///     A value out of its range, num_envs over `MAX_NUM_ENVS`, or scenarios that do not match num_envs.
/// TypeError
///     A value of the wrong type.
/// MemoryError
///     The vehicles do not fit in memory.
#[pyclass(name = "VecQuadrotor", module = "safb")]
pub struct PyVecQuadrotor {
    /// N, the number of vehicles.
    #[pyo3(get)]
    num_envs: usize,
    /// The observation's length: 12, or 18 with the tracking error.
    #[pyo3(get)]
    obs_dim: usize,
    /// The time one env step advances, frame_skip · dt [s].
    #[pyo3(get)]
    step_dt: f64,
    /// Env steps per episode before truncation.
    #[pyo3(get)]
    max_episode_steps: usize,
    envs: VecEnv,
    parallel_threshold: usize,
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    actions: Vec<[f64; 4]>,
}

/// What `step_one` returns: (observation, reward, terminated, truncated).
type StepOne<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool);
/// What `step` returns: observations, rewards, terminated, truncated.
type Steps<'py> =
    (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<bool>>, Bound<'py, PyArray1<bool>>);

#[pymethods]
impl PyVecQuadrotor {
    #[new]
    #[pyo3(signature = (
        scenarios, num_envs = None, *, action = "thrust".to_string(), residual = false, residual_scale = FloatArg::new(0.25),
        observe_error = true, frame_skip = Int::Fits(1), alive_bonus = FloatArg::new(1.0), position_weight = FloatArg::new(1.0),
        velocity_weight = FloatArg::new(0.1), effort_weight = FloatArg::new(0.01),
        crash_penalty = FloatArg::new(100.0), bounds = None,
        randomize = None, parallel_threshold = Int::Fits(512),
    ), text_signature = "(scenarios, num_envs=None, *, action='thrust', residual=False, residual_scale=0.25, \
        observe_error=True, frame_skip=1, alive_bonus=1.0, position_weight=1.0, velocity_weight=0.1, \
        effort_weight=0.01, crash_penalty=100.0, bounds=(5.0, 5.0, 5.0), randomize=None, parallel_threshold=512)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenarios: &Bound<'_, PyAny>,
        num_envs: Option<Int>,
        action: String,
        residual: bool,
        residual_scale: FloatArg,
        observe_error: bool,
        frame_skip: Int,
        alive_bonus: FloatArg,
        position_weight: FloatArg,
        velocity_weight: FloatArg,
        effort_weight: FloatArg,
        crash_penalty: FloatArg,
        bounds: Option<&Bound<'_, PyAny>>,
        randomize: Option<&Bound<'_, PyDict>>,
        parallel_threshold: Int,
    ) -> PyResult<Self> {
        let mode = [ActionMode::Thrust, ActionMode::RotorSpeeds].into_iter().find(|m| m.name() == action);
        let action = mode
            .ok_or_else(|| value_error(format!("action is {action:?}: it must be \"thrust\" or \"rotor_speeds\"")))?;
        let weights = RewardWeights {
            alive_bonus: alive_bonus.get("alive_bonus")?,
            position_weight: position_weight.get("position_weight")?,
            velocity_weight: velocity_weight.get("velocity_weight")?,
            effort_weight: effort_weight.get("effort_weight")?,
            crash_penalty: crash_penalty.get("crash_penalty")?,
        };
        let residual_scale = residual_scale.get("residual_scale")?;
        let (frame_skip, randomize) = (frame_skip.count("frame_skip", "")?, randomize_of(randomize)?);
        let bounds = nalgebra::Vector3::from(bounds.map_or(Ok([5.0; 3]), |v| vector::<3>(v, "bounds"))?);
        let config =
            EnvConfig { action, residual, residual_scale, observe_error, frame_skip, weights, bounds, randomize };
        let base = scenario_list(scenarios, "MAX_NUM_ENVS", MAX_NUM_ENVS)?;
        let n = num_envs.map_or(Ok(base.len()), |k| k.count("num_envs", ""))?;
        let envs = VecEnv::new_in(&base, n, config, capped_vec(n, "num_envs", "MAX_NUM_ENVS", MAX_NUM_ENVS)?).py()?;
        let first = envs.envs().first();
        Ok(Self {
            num_envs: n,
            obs_dim: envs.obs_dim(),
            step_dt: first.map_or(0.0, safb_core::env::Env::step_dt),
            max_episode_steps: first.map_or(0, safb_core::env::Env::max_episode_steps),
            parallel_threshold: parallel_threshold.count("parallel_threshold", "")?,
            obs: PyArray2::zeros(py, [n, envs.obs_dim()], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            actions: capped_vec(n, "num_envs", "MAX_NUM_ENVS", MAX_NUM_ENVS)?,
            envs,
        })
    }

    /// Starts every vehicle's episode, vehicle i from `seeds[i]`; returns the (N, obs_dim) float32 observations.
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Vec<u64>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, d) = (self.envs.len(), self.envs.obs_dim());
        let mut obs = vec![0f32; n * d];
        self.envs.reset(&seeds, &mut obs).py()?;
        PyArray1::from_vec(py, obs).reshape([n, d])
    }

    /// Starts vehicle 0's episode from `seed` (the single env); returns its observation (a new float32 array).
    fn reset_one<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mut obs = vec![0f32; self.envs.obs_dim()];
        let env = self.envs.envs_mut().first_mut().ok_or_else(|| value_error("no vehicle"))?;
        env.reset(seed, &mut obs).py()?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// One step of vehicle 0 (the single env, no auto-reset) for `action` (4,): returns (observation, reward,
    /// terminated, truncated), the observation a new float32 array. Refused after the episode ended (call reset).
    fn step_one<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<StepOne<'py>> {
        rows_into(action, 1, "action", &mut self.actions)?;
        let a = self.actions.first().copied().unwrap_or_default();
        let mut obs = [0f32; MAX_OBS_DIM];
        let obs = obs.get_mut(..self.envs.obs_dim()).unwrap_or_default();
        let env = self.envs.envs_mut().first_mut().ok_or_else(|| value_error("no vehicle"))?;
        let step =
            env.step(&a, obs).ok_or_else(|| value_error("the episode has ended or not started: call reset()"))?;
        Ok((PyArray1::from_slice(py, obs), step.reward, step.terminated, step.truncated))
    }

    /// One step of every vehicle for `actions` (N, 4), with Gymnasium's NEXT_STEP auto-reset: a vehicle whose episode
    /// ended on the previous call ignores its action, starts a new episode (seeded from its own stream) and reports
    /// that episode's first observation with reward 0, terminated and truncated False. Returns (observations
    /// (N, obs_dim) float32, rewards (N,) float64, terminated (N,), truncated (N,)): the same four arrays every call,
    /// overwritten in place.
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<Steps<'py>> {
        let n = self.envs.len();
        rows_into(actions, n, "actions", &mut self.actions)?;
        let (o, r, te, tr) = (&self.obs, &self.reward, &self.terminated, &self.truncated);
        let out = (o.bind(py).clone(), r.bind(py).clone(), te.bind(py).clone(), tr.bind(py).clone());
        {
            let (mut o, mut r, mut te, mut tr) =
                (out.0.readwrite(), out.1.readwrite(), out.2.readwrite(), out.3.readwrite());
            let slice = |e: numpy::AsSliceError| value_error(e.to_string());
            let (o, r) = (o.as_slice_mut().map_err(slice)?, r.as_slice_mut().map_err(slice)?);
            let (te, tr) = (te.as_slice_mut().map_err(slice)?, tr.as_slice_mut().map_err(slice)?);
            let (d, actions, envs, parallel) =
                (self.obs_dim, &self.actions, &mut self.envs, n >= self.parallel_threshold);
            py.detach(|| {
                if !parallel {
                    return envs.step(actions, o, r, te, tr);
                }
                let rows = envs.envs_mut().par_iter_mut().zip(actions.par_iter()).zip(o.par_chunks_mut(d));
                let rows = rows.zip(r.par_iter_mut().zip(te.par_iter_mut().zip(tr.par_iter_mut()))).with_min_len(16);
                rows.try_for_each(|(((env, a), o), (r, (te, tr)))| {
                    env.step_or_reset(a, o).map(|s| (*r, *te, *tr) = (s.reward, s.terminated, s.truncated))
                })
            })
            .py()?;
        }
        Ok(out)
    }

    /// The true states x (N, 12), float64, paper order.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.envs.envs().iter().flat_map(|e| e.state().to_paper_array());
        PyArray1::from_iter(py, rows).reshape([self.envs.len(), 12])
    }

    /// t [s] of every vehicle's episode, (N,).
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.envs.envs().iter().map(safb_core::env::Env::time))
    }

    /// The unshaped reference position p_d(t) [m] of every vehicle, (N, 3).
    fn targets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.envs.envs().iter().flat_map(|e| <[f64; 3]>::from(e.target().position));
        PyArray1::from_iter(py, rows).reshape([self.envs.len(), 3])
    }

    /// Why each vehicle's last episode ended or is running: "running", "tilt", "ground", "out_of_bounds" or
    /// "refused" (a tick the core refused: a non-finite state or a law that cannot command).
    fn statuses(&self) -> Vec<&'static str> {
        self.envs.envs().iter().map(|e| e.status().name()).collect()
    }

    /// The current episode's true plant parameters of vehicle `index`, as the core's `Params` (after randomisation).
    fn plant_params(&self, index: usize) -> PyResult<crate::types::PyParams> {
        let env = self.envs.envs().get(index).ok_or_else(|| value_error(format!("index {index} out of range")))?;
        Ok(crate::types::PyParams { inner: *env.plant_params() })
    }

    fn __repr__(&self) -> String {
        let (n, c) = (self.num_envs, self.envs.config());
        let (action, residual, d, k) = (c.action.name(), c.residual, c.obs_dim(), c.frame_skip);
        format!("VecQuadrotor(num_envs={n}, action={action:?}, residual={residual}, obs_dim={d}, frame_skip={k})")
    }
}
