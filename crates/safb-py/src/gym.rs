//! `VecQuadrotor`: N closed loops stepped for one action array, the engine
//! of `safb.gym` (Gymnasium's `safb/Quadrotor-v0` and
//! `safb/QuadrotorVector-v0`).
//!
//! Each vehicle is a [`Scenario`]'s closed loop ([`Scenario::simulation`]:
//! plant, law, reference, disturbance, noise). One step maps the
//! normalised action to U1…U4 (or to rotor speeds), through the core's
//! rotor map and clip, then either flies it alone
//! ([`ClosedLoop::tick_open`]) or adds it to the law's command
//! ([`ClosedLoop::tick_with`], residual mode). Reward, termination,
//! truncation, observation and the auto-reset of Gymnasium's `NEXT_STEP`
//! mode are computed here, with the GIL released; many vehicles step on
//! rayon. The numerics (rotor map, law, RK4) are the core's.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use safb_core::{
    trig::sin_cos_f64, AnyController, AnyReference, ClosedLoop, Input, MeasurementNoise, Reference, ReferencePoint,
    Scenario, MIN_COS_TILT,
};

use crate::convert::{capped_vec, check_cap, vector, FloatArg, Int};
use crate::errors::{type_error, value_error, CoreResultExt};
use crate::scenario::PyScenario;

/// The plant's rotor limit where a scenario gives none: thrust-to-weight 2
/// (MODEL.md §3, §8).
const DEFAULT_THRUST_TO_WEIGHT: f64 = 2.0;
/// The most vehicles one `VecQuadrotor` holds (2²⁰): more are refused before
/// any is built (each takes a few KiB).
pub const MAX_NUM_ENVS: usize = 1 << 20;

/// Why an episode ended (the `termination` of `info`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Status {
    Running = 0,
    Tilt = 1,
    Ground = 2,
    OutOfBounds = 3,
    Refused = 4,
}

const STATUS_NAMES: [&str; 5] = ["running", "tilt", "ground", "out_of_bounds", "refused"];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ActionMode {
    /// a ∈ [-1, 1]⁴ ↦ U (thrust and the three moments' forces).
    Thrust,
    /// a ∈ [-1, 1]⁴ ↦ rotor speeds Ω1…Ω4.
    RotorSpeeds,
}

/// The reward's weights (see [`PyVecQuadrotor`]).
#[derive(Debug, Clone, Copy)]
struct RewardWeights {
    alive: f64,
    position: f64,
    velocity: f64,
    effort: f64,
    crash: f64,
}

/// Domain randomisation: half-widths of uniform draws, each 0 for off.
#[derive(Debug, Clone, Copy, Default)]
struct Randomize {
    mass: f64,
    arm_length: f64,
    inertia: f64,
    rotor_inertia: f64,
    thrust_factor: f64,
    drag_factor: f64,
    force: f64,
    torque: f64,
    noise: f64,
    attitude: f64,
    position: f64,
    velocity: f64,
    /// Any key given at all: the disturbance's and noise's seeds are drawn
    /// per episode too.
    on: bool,
}

const RANDOMIZE_KEYS: &str = "mass, arm_length, inertia, rotor_inertia, thrust_factor, drag_factor (relative, < 1), \
                              force [N], torque [N m], noise (relative, <= 1), attitude [rad], position [m], velocity [m/s]";

impl Randomize {
    fn from_dict(d: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut r = Randomize::default();
        let Some(d) = d else { return Ok(r) };
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| type_error("randomize: keys must be strings".to_string()))?;
            let value: f64 = v
                .extract()
                .map_err(|_| type_error(format!("randomize[{key:?}] must be a float, got {}", v.get_type())))?;
            if !value.is_finite() || value < 0.0 {
                return Err(value_error(format!("randomize[{key:?}] is {value}: it must be finite and >= 0")));
            }
            let relative = |value: f64, limit_inclusive: bool| -> PyResult<f64> {
                if value > 1.0 || (!limit_inclusive && value >= 1.0) {
                    Err(value_error(format!(
                        "randomize[{key:?}] is {value}: a relative half-width must be below 1{}",
                        if limit_inclusive { " (or 1)" } else { "" }
                    )))
                } else {
                    Ok(value)
                }
            };
            match key.as_str() {
                "mass" => r.mass = relative(value, false)?,
                "arm_length" => r.arm_length = relative(value, false)?,
                "inertia" => r.inertia = relative(value, false)?,
                "rotor_inertia" => r.rotor_inertia = relative(value, false)?,
                "thrust_factor" => r.thrust_factor = relative(value, false)?,
                "drag_factor" => r.drag_factor = relative(value, false)?,
                "noise" => r.noise = relative(value, true)?,
                "force" => r.force = value,
                "torque" => r.torque = value,
                "attitude" => r.attitude = value,
                "position" => r.position = value,
                "velocity" => r.velocity = value,
                _ => return Err(value_error(format!("randomize has no key {key:?}; keys: {RANDOMIZE_KEYS}"))),
            }
            r.on = true;
        }
        Ok(r)
    }
}

/// SplitMix64: the per-vehicle episode stream (seeds, randomisation).
#[derive(Debug, Clone, Copy)]
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    fn symmetric(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) * 2.0 - 1.0
    }

    /// `x · (1 + f·u)`, u uniform in [-1, 1).
    fn scale(&mut self, x: f64, f: f64) -> f64 {
        if f == 0.0 {
            x
        } else {
            x * (1.0 + f * self.symmetric())
        }
    }

    /// `x + h·u`.
    fn shift(&mut self, x: f64, h: f64) -> f64 {
        if h == 0.0 {
            x
        } else {
            x + h * self.symmetric()
        }
    }
}

/// What every vehicle shares.
#[derive(Debug, Clone)]
struct Config {
    action: ActionMode,
    residual: bool,
    residual_scale: f64,
    observe_error: bool,
    frame_skip: usize,
    weights: RewardWeights,
    bounds: [f64; 3],
    randomize: Randomize,
}

impl Config {
    fn obs_dim(&self) -> usize {
        if self.observe_error {
            18
        } else {
            12
        }
    }
}

/// One vehicle: its scenario, the episode's closed loop and reference.
struct Vehicle {
    base: Scenario<f64>,
    sim: ClosedLoop<f64, AnyController<f64>>,
    reference: AnyReference<f64>,
    observation_noise: Option<MeasurementNoise<f64>>,
    rng: SplitMix,
    /// Ticks per episode (the scenario's duration over dt).
    ticks: usize,
    /// Half ranges of U1…U4 for a = ±1: (2bΩmax², bΩmax², bΩmax², 2dΩmax²).
    half_range: [f64; 4],
    /// Ωmax of the episode's plant [rad/s].
    omega_max: f64,
    status: Status,
    ended: bool,
}

/// The scenario with a rotor limit (thrust-to-weight 2 where it has none).
fn with_rotor_limit(mut s: Scenario<f64>) -> Scenario<f64> {
    if s.params.max_rotor_speed.is_none() && s.plant.thrust_to_weight.is_none() {
        s.params = s.params.with_thrust_to_weight(DEFAULT_THRUST_TO_WEIGHT);
    }
    s
}

impl Vehicle {
    fn new(base: Scenario<f64>, cfg: &Config) -> PyResult<Self> {
        let base = with_rotor_limit(base);
        if base.initial_state.position.z.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(value_error(format!(
                "scenario initial_state z is {}: it must be above the ground (z > 0), which ends an episode",
                base.initial_state.position.z
            )));
        }
        let mut v = Self::build(base, SplitMix(0), cfg)?;
        v.ended = true;
        Ok(v)
    }

    /// The episode of `seed` on `base`, randomised per `cfg`.
    fn build(base: Scenario<f64>, mut rng: SplitMix, cfg: &Config) -> PyResult<Self> {
        let r = &cfg.randomize;
        let mut s = base.clone();
        if r.on {
            let plant = s.plant.params(&s.params).py()?;
            s.plant.mass = Some(rng.scale(plant.mass, r.mass));
            s.plant.arm_length = Some(rng.scale(plant.arm_length, r.arm_length));
            s.plant.inertia_x = Some(rng.scale(plant.inertia_x, r.inertia));
            s.plant.inertia_y = Some(rng.scale(plant.inertia_y, r.inertia));
            s.plant.inertia_z = Some(rng.scale(plant.inertia_z, r.inertia));
            s.plant.rotor_inertia = Some(rng.scale(plant.rotor_inertia, r.rotor_inertia));
            s.plant.thrust_factor = Some(rng.scale(plant.thrust_factor, r.thrust_factor));
            s.plant.drag_factor = Some(rng.scale(plant.drag_factor, r.drag_factor));
            for f in s.disturbance.force.iter_mut() {
                *f = rng.shift(*f, r.force);
            }
            for m in s.disturbance.torque.iter_mut() {
                *m = rng.shift(*m, r.torque);
            }
            if let Some(g) = s.disturbance.gust.as_mut() {
                g.seed = rng.next_u64();
            }
            let n = &mut s.noise;
            let k = rng.scale(1.0, r.noise);
            n.angle *= k;
            n.rate *= k;
            n.position *= k;
            n.velocity *= k;
            n.seed = rng.next_u64();
            let x = &mut s.initial_state;
            for (q, h) in [(&mut x.attitude, r.attitude), (&mut x.position, r.position), (&mut x.velocity, r.velocity)]
            {
                for c in q.iter_mut() {
                    *c = rng.shift(*c, h);
                }
            }
        }
        let sim = s.simulation().py()?;
        let mut reference = s.reference.build(&s.initial_state.position).py()?;
        reference.start(s.initial_state.position, s.initial_state.attitude.z);
        let observation_noise = if s.noise.is_off() {
            None
        } else {
            let mut levels = s.noise;
            levels.seed = rng.next_u64();
            Some(MeasurementNoise::new(levels).py()?)
        };
        let p = *sim.plant().params();
        let omega_max = p.max_rotor_speed.ok_or_else(|| value_error("the plant has no rotor limit"))?;
        let w2 = omega_max * omega_max;
        let half_range =
            [2.0 * p.thrust_factor * w2, p.thrust_factor * w2, p.thrust_factor * w2, 2.0 * p.drag_factor * w2];
        let ticks = s.steps().py()?;
        Ok(Self {
            base,
            sim,
            reference,
            observation_noise,
            rng,
            ticks,
            half_range,
            omega_max,
            status: Status::Running,
            ended: false,
        })
    }

    /// A new episode from `seed`, its first observation written to `obs`.
    fn reset(&mut self, seed: u64, cfg: &Config, obs: &mut [f32]) -> PyResult<()> {
        *self = Self::build(self.base.clone(), SplitMix(seed), cfg)?;
        self.observe(cfg, obs);
        Ok(())
    }

    /// A new episode from the vehicle's own stream (auto-reset).
    fn auto_reset(&mut self, cfg: &Config, obs: &mut [f32]) -> Result<(), String> {
        let seed = self.rng.next_u64();
        self.reset(seed, cfg, obs).map_err(|e| e.to_string())
    }

    /// The observation of the current state: x (paper order, measured with
    /// the observation noise), then p − p_d and v − v_d against the
    /// unshaped reference at t.
    fn observe(&mut self, cfg: &Config, obs: &mut [f32]) {
        let target = self.reference.target(self.sim.time());
        self.observe_against(cfg, obs, &target);
    }

    /// [`observe`](Self::observe) with p_d(t), v_d(t) already evaluated.
    fn observe_against(&mut self, cfg: &Config, obs: &mut [f32], target: &ReferencePoint<f64>) {
        let x = *self.sim.state();
        let measured = match self.observation_noise.as_mut() {
            Some(n) => n.measure(&x),
            None => x,
        };
        // The observation is float32, as Gymnasium's Box declares it.
        #[allow(clippy::cast_possible_truncation)]
        for (o, v) in obs.iter_mut().zip(measured.to_paper_array()) {
            *o = v as f32;
        }
        if cfg.observe_error {
            let ep = measured.position - target.position;
            let ev = measured.velocity - target.velocity;
            #[allow(clippy::cast_possible_truncation)]
            for (o, v) in obs.iter_mut().skip(12).zip([ep.x, ep.y, ep.z, ev.x, ev.y, ev.z]) {
                *o = v as f32;
            }
        }
    }

    /// The normalised action (clipped to [-1, 1]) as what goes into the rotor map.
    fn input_of(&self, a: &[f64; 4], cfg: &Config) -> Input<f64> {
        let h = &self.half_range;
        match (cfg.action, cfg.residual) {
            (ActionMode::Thrust, false) => {
                Input::from_array([h[0] * (1.0 + a[0]), h[1] * a[1], h[2] * a[2], h[3] * a[3]])
            }
            (ActionMode::Thrust, true) => {
                let k = cfg.residual_scale;
                Input::from_array([k * h[0] * a[0], k * h[1] * a[1], k * h[2] * a[2], k * h[3] * a[3]])
            }
            (ActionMode::RotorSpeeds, false) => {
                let w = a.map(|ai| {
                    let omega = 0.5 * (1.0 + ai) * self.omega_max;
                    omega * omega
                });
                self.sim.plant().rotor_output(&nalgebra::Vector4::from(w)).0
            }
            (ActionMode::RotorSpeeds, true) => {
                // A change of the squared speeds; the rotor map is linear in them.
                let k = 0.5 * cfg.residual_scale * self.omega_max * self.omega_max;
                self.sim.plant().rotor_output(&nalgebra::Vector4::from(a.map(|ai| k * ai))).0
            }
        }
    }

    /// One env step (frame_skip ticks) for a clipped action: the reward,
    /// terminated, truncated, and the new observation.
    fn step(&mut self, action: &[f64; 4], cfg: &Config, obs: &mut [f32]) -> (f64, bool, bool) {
        let a = action.map(|ai| ai.clamp(-1.0, 1.0));
        let u = self.input_of(&a, cfg);
        for _ in 0..cfg.frame_skip {
            let ok = if cfg.residual {
                self.sim.tick_with(|law| Input::from_array(add(law.to_array(), u.to_array()))).is_ok()
            } else {
                self.sim.tick_open(&u).is_ok()
            };
            self.status = if ok { self.check(cfg) } else { Status::Refused };
            if self.status != Status::Running || self.sim.tick_index() >= self.ticks {
                break;
            }
        }
        let terminated = self.status != Status::Running;
        let truncated = !terminated && self.sim.tick_index() >= self.ticks;
        self.ended = terminated || truncated;
        let x = *self.sim.state();
        let target = self.reference.target(self.sim.time());
        let w = &cfg.weights;
        let effort: f64 = a.iter().map(|ai| ai * ai).sum::<f64>() * 0.25;
        let mut reward = w.alive
            - w.position * (x.position - target.position).norm()
            - w.velocity * (x.velocity - target.velocity).norm()
            - w.effort * effort;
        if terminated {
            reward -= w.crash;
        }
        if !reward.is_finite() {
            reward = -w.crash;
        }
        self.observe_against(cfg, obs, &target);
        (reward, terminated, truncated)
    }

    /// Termination on the true state: the tilt floor every law refuses
    /// below, the ground, the box.
    fn check(&self, cfg: &Config) -> Status {
        let x = self.sim.state();
        // The core's sin/cos (the laws' own), not libm's: this runs every tick.
        let cos_tilt = sin_cos_f64(x.attitude.x).1 * sin_cos_f64(x.attitude.y).1;
        let p = &x.position;
        // Below the floor, or NaN.
        if cos_tilt.partial_cmp(&MIN_COS_TILT).is_none_or(|o| o == std::cmp::Ordering::Less) {
            Status::Tilt
        } else if p.z <= 0.0 {
            Status::Ground
        } else if p.x.abs() > cfg.bounds[0] || p.y.abs() > cfg.bounds[1] || p.z > cfg.bounds[2] {
            Status::OutOfBounds
        } else {
            Status::Running
        }
    }
}

fn add(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let mut out = a;
    for (o, v) in out.iter_mut().zip(b) {
        *o += v;
    }
    out
}

/// The first four values of `values` (zeros past its end).
fn row4(values: impl Iterator<Item = f64>) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (o, v) in out.iter_mut().zip(values) {
        *o = v;
    }
    out
}

/// N vehicles, each a scenario's closed loop, stepped together for one
/// (N, 4) action array with the GIL released (on rayon from
/// `parallel_threshold` vehicles up). The engine of `safb.gym`; see its
/// docs for the observation, action, reward and termination.
///
/// Parameters
/// ----------
/// scenarios : Scenario or sequence of Scenario
///     One scenario for every vehicle, or one per vehicle.
/// num_envs : int, optional
///     N (default: the number of scenarios), at most 1048576 (`MAX_NUM_ENVS`).
/// action : {"thrust", "rotor_speeds"}, default "thrust"
///     What an action in [-1, 1]⁴ maps to.
/// residual : bool, default False
///     Whether the scenario's law flies and the action adds to its command.
/// residual_scale : float, default 0.25
///     The residual action's scale (≥ 0).
/// observe_error : bool, default True
///     Whether the observation has the tracking error (18 values, else 12).
/// frame_skip : int, default 1
///     Ticks per env step.
/// alive_bonus, position_weight, velocity_weight, effort_weight, crash_penalty : float
///     The reward's weights (defaults 1, 1, 0.1, 0.01, 100; all but the
///     first ≥ 0).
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
///     A value out of its range, num_envs over `MAX_NUM_ENVS`, or
///     scenarios that do not match num_envs.
/// TypeError
///     A value of the wrong type.
/// MemoryError
///     The vehicles do not fit in memory.
#[pyclass(name = "VecQuadrotor", module = "safb")]
pub struct PyVecQuadrotor {
    vehicles: Vec<Vehicle>,
    cfg: Config,
    parallel_threshold: usize,
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    actions: Vec<[f64; 4]>,
}

/// A (N, 4) or (4,) action array (float32 or float64) or sequence, as rows.
fn action_rows(obj: &Bound<'_, PyAny>, n: usize, out: &mut Vec<[f64; 4]>) -> PyResult<()> {
    out.clear();
    let bad_shape = |shape: &[usize]| value_error(format!("actions have shape {shape:?}: expected ({n}, 4)"));
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f32>>() {
        let v = a.as_array();
        if v.shape() != [n, 4] {
            return Err(bad_shape(v.shape()));
        }
        out.extend(v.rows().into_iter().map(|r| row4(r.iter().map(|&x| f64::from(x)))));
    } else if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f64>>() {
        let v = a.as_array();
        if v.shape() != [n, 4] {
            return Err(bad_shape(v.shape()));
        }
        out.extend(v.rows().into_iter().map(|r| row4(r.iter().copied())));
    } else if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f32>>() {
        let v = a.as_array();
        if n != 1 || v.len() != 4 {
            return Err(bad_shape(v.shape()));
        }
        out.push(row4(v.iter().map(|&x| f64::from(x))));
    } else if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        let v = a.as_array();
        if n != 1 || v.len() != 4 {
            return Err(bad_shape(v.shape()));
        }
        out.push(row4(v.iter().copied()));
    } else if let Ok(rows) = obj.extract::<Vec<[f64; 4]>>() {
        if rows.len() != n {
            return Err(bad_shape(&[rows.len(), 4]));
        }
        out.extend(rows);
    } else if let Ok(row) = obj.extract::<[f64; 4]>() {
        if n != 1 {
            return Err(bad_shape(&[4]));
        }
        out.push(row);
    } else {
        return Err(type_error(format!(
            "actions must be a float32 or float64 array of shape ({n}, 4), got {}",
            obj.get_type()
        )));
    }
    if out.iter().flatten().any(|v| !v.is_finite()) {
        return Err(value_error("actions must be finite"));
    }
    Ok(())
}

fn finite_option(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(value_error(format!("{name} is {v}: it must be finite")))
    }
}

fn non_negative_option(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(value_error(format!("{name} is {v}: it must be finite and >= 0")))
    }
}

#[pymethods]
impl PyVecQuadrotor {
    #[new]
    #[pyo3(signature = (
        scenarios,
        num_envs = None,
        *,
        action = "thrust".to_string(),
        residual = false,
        residual_scale = FloatArg::new(0.25),
        observe_error = true,
        frame_skip = Int::Fits(1),
        alive_bonus = FloatArg::new(1.0),
        position_weight = FloatArg::new(1.0),
        velocity_weight = FloatArg::new(0.1),
        effort_weight = FloatArg::new(0.01),
        crash_penalty = FloatArg::new(100.0),
        bounds = None,
        randomize = None,
        parallel_threshold = Int::Fits(512),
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
        let action = match action.as_str() {
            "thrust" => ActionMode::Thrust,
            "rotor_speeds" => ActionMode::RotorSpeeds,
            other => {
                return Err(value_error(format!("action is {other:?}: it must be \"thrust\" or \"rotor_speeds\"")))
            }
        };
        let weights = RewardWeights {
            alive: finite_option("alive_bonus", alive_bonus.get("alive_bonus")?)?,
            position: non_negative_option("position_weight", position_weight.get("position_weight")?)?,
            velocity: non_negative_option("velocity_weight", velocity_weight.get("velocity_weight")?)?,
            effort: non_negative_option("effort_weight", effort_weight.get("effort_weight")?)?,
            crash: non_negative_option("crash_penalty", crash_penalty.get("crash_penalty")?)?,
        };
        let b = bounds.map_or(Ok([5.0; 3]), |v| vector::<3>(v, "bounds"))?;
        if b.iter().any(|v| !v.is_finite() || *v <= 0.0) {
            return Err(value_error(format!("bounds is {b:?}: each half-width must be finite and > 0")));
        }
        let cfg = Config {
            action,
            residual,
            residual_scale: non_negative_option("residual_scale", residual_scale.get("residual_scale")?)?,
            observe_error,
            frame_skip: frame_skip.count("frame_skip", "")?,
            weights,
            bounds: b,
            randomize: Randomize::from_dict(randomize)?,
        };
        let base: Vec<Scenario<f64>> = if let Ok(s) = scenarios.cast::<PyScenario>() {
            vec![s.get().inner.clone()]
        } else {
            // The cap before the list is copied.
            if let Ok(n) = scenarios.len() {
                check_cap(n, "len(scenarios)", "MAX_NUM_ENVS", MAX_NUM_ENVS)?;
            }
            let list: Vec<PyScenario> = scenarios
                .extract()
                .map_err(|_| type_error("scenarios must be a Scenario or a sequence of Scenario objects"))?;
            list.into_iter().map(|s| s.inner).collect()
        };
        let n = match &num_envs {
            None => base.len(),
            Some(k) => k.count("num_envs", "")?,
        };
        if base.is_empty() || (base.len() != 1 && base.len() != n) {
            return Err(value_error(format!(
                "num_envs is {n} but {} scenarios were given: give one or num_envs",
                base.len()
            )));
        }
        let mut vehicles = capped_vec(n, "num_envs", "MAX_NUM_ENVS", MAX_NUM_ENVS)?;
        for i in 0..n {
            vehicles.push(Vehicle::new(base.get(i).or(base.first()).cloned().unwrap_or_default(), &cfg)?);
        }
        let d = cfg.obs_dim();
        Ok(Self {
            vehicles,
            parallel_threshold: parallel_threshold.count("parallel_threshold", "")?,
            obs: PyArray2::zeros(py, [n, d], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            actions: capped_vec(n, "num_envs", "MAX_NUM_ENVS", MAX_NUM_ENVS)?,
            cfg,
        })
    }

    /// N, the number of vehicles.
    #[getter]
    fn num_envs(&self) -> usize {
        self.vehicles.len()
    }

    /// The observation's length: 12, or 18 with the tracking error.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.cfg.obs_dim()
    }

    /// The time one env step advances, frame_skip · dt [s] (of vehicle 0).
    #[getter]
    fn step_dt(&self) -> f64 {
        self.vehicles.first().map_or(0.0, |v| v.base.dt * self.cfg.frame_skip as f64)
    }

    /// Env steps per episode before truncation (of vehicle 0).
    #[getter]
    fn max_episode_steps(&self) -> usize {
        self.vehicles.first().map_or(0, |v| v.ticks.div_ceil(self.cfg.frame_skip))
    }

    /// Starts every vehicle's episode, vehicle i from `seeds[i]`; returns
    /// the (N, obs_dim) float32 observations (a new array).
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Vec<u64>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.vehicles.len();
        if seeds.len() != n {
            return Err(value_error(format!("seeds has {} entries: expected {n}", seeds.len())));
        }
        let d = self.cfg.obs_dim();
        let mut obs = vec![0f32; n * d];
        for ((v, seed), o) in self.vehicles.iter_mut().zip(seeds).zip(obs.chunks_mut(d)) {
            v.reset(seed, &self.cfg, o)?;
        }
        numpy::ndarray::Array2::from_shape_vec((n, d), obs)
            .map(|a| numpy::IntoPyArray::into_pyarray(a, py))
            .map_err(|e| value_error(e.to_string()))
    }

    /// Starts vehicle 0's episode from `seed` (the single env); returns its
    /// observation (a new float32 array).
    fn reset_one<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let d = self.cfg.obs_dim();
        let mut obs = vec![0f32; d];
        let v = self.vehicles.first_mut().ok_or_else(|| value_error("no vehicle"))?;
        v.reset(seed, &self.cfg, &mut obs)?;
        Ok(PyArray1::from_vec(py, obs))
    }

    /// One step of vehicle 0 (the single env, no auto-reset) for `action`
    /// (4,): returns (observation, reward, terminated, truncated), the
    /// observation a new float32 array. Refused after the episode ended
    /// (call reset).
    fn step_one<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool)> {
        let a: [f64; 4] = if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f32>>() {
            let s =
                a.as_slice().ok().filter(|s| s.len() == 4).ok_or_else(|| value_error("action must have shape (4,)"))?;
            row4(s.iter().map(|&v| f64::from(v)))
        } else {
            action_rows(action, 1, &mut self.actions)?;
            self.actions.first().copied().unwrap_or_default()
        };
        if a.iter().any(|v| !v.is_finite()) {
            return Err(value_error("action must be finite"));
        }
        let d = self.cfg.obs_dim();
        let cfg = &self.cfg;
        let v = self.vehicles.first_mut().ok_or_else(|| value_error("no vehicle"))?;
        if v.ended {
            return Err(value_error("the episode has ended (or never started): call reset() first"));
        }
        let mut obs = [0f32; 18];
        let obs = obs.get_mut(..d).unwrap_or_default();
        let (r, te, tr) = v.step(&a, cfg, obs);
        Ok((PyArray1::from_slice(py, obs), r, te, tr))
    }

    /// One step of every vehicle for `actions` (N, 4), with Gymnasium's
    /// NEXT_STEP auto-reset: a vehicle whose episode ended on the previous
    /// call ignores its action, starts a new episode (seeded from its own
    /// stream) and reports that episode's first observation with reward 0,
    /// terminated and truncated False. Returns (observations (N, obs_dim)
    /// float32, rewards (N,) float64, terminated (N,), truncated (N,)):
    /// the same four arrays every call, overwritten in place.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = self.vehicles.len();
        action_rows(actions, n, &mut self.actions)?;
        let (obs, reward, terminated, truncated) = (
            self.obs.bind(py).clone(),
            self.reward.bind(py).clone(),
            self.terminated.bind(py).clone(),
            self.truncated.bind(py).clone(),
        );
        {
            let mut o = obs.readwrite();
            let mut r = reward.readwrite();
            let mut te = terminated.readwrite();
            let mut tr = truncated.readwrite();
            let (o, r, te, tr) = (
                o.as_slice_mut().map_err(|e| value_error(e.to_string()))?,
                r.as_slice_mut().map_err(|e| value_error(e.to_string()))?,
                te.as_slice_mut().map_err(|e| value_error(e.to_string()))?,
                tr.as_slice_mut().map_err(|e| value_error(e.to_string()))?,
            );
            let d = self.cfg.obs_dim();
            let cfg = &self.cfg;
            let actions = &self.actions;
            let vehicles = &mut self.vehicles;
            let one = |(((((v, a), o), r), te), tr): (
                ((((&mut Vehicle, &[f64; 4]), &mut [f32]), &mut f64), &mut bool),
                &mut bool,
            )|
             -> Result<(), String> {
                if v.ended {
                    v.auto_reset(cfg, o)?;
                    (*r, *te, *tr) = (0.0, false, false);
                } else {
                    (*r, *te, *tr) = v.step(a, cfg, o);
                }
                Ok(())
            };
            let parallel = n >= self.parallel_threshold;
            let result = py.detach(|| {
                if parallel {
                    vehicles
                        .par_iter_mut()
                        .zip(actions.par_iter())
                        .zip(o.par_chunks_mut(d))
                        .zip(r.par_iter_mut())
                        .zip(te.par_iter_mut())
                        .zip(tr.par_iter_mut())
                        .with_min_len(16)
                        .try_for_each(one)
                } else {
                    vehicles
                        .iter_mut()
                        .zip(actions.iter())
                        .zip(o.chunks_mut(d))
                        .zip(r.iter_mut())
                        .zip(te.iter_mut())
                        .zip(tr.iter_mut())
                        .try_for_each(one)
                }
            });
            result.map_err(value_error)?;
        }
        Ok((obs, reward, terminated, truncated))
    }

    /// The true states x (N, 12), float64, paper order.
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = self.vehicles.iter().map(|v| v.sim.state().to_paper_array().to_vec()).collect();
        PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [0, 12], false))
    }

    /// t [s] of every vehicle's episode, (N,).
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.vehicles.iter().map(|v| v.sim.time()))
    }

    /// The unshaped reference position p_d(t) [m] of every vehicle, (N, 3).
    fn targets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = self
            .vehicles
            .iter()
            .map(|v| {
                let p = v.reference.target(v.sim.time()).position;
                vec![p.x, p.y, p.z]
            })
            .collect();
        PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [0, 3], false))
    }

    /// Why each vehicle's last episode ended or is running: "running",
    /// "tilt", "ground", "out_of_bounds" or "refused" (a tick the core
    /// refused: a non-finite state or a law that cannot command).
    fn statuses(&self) -> Vec<&'static str> {
        self.vehicles.iter().map(|v| STATUS_NAMES.get(v.status as usize).copied().unwrap_or("running")).collect()
    }

    /// The current episode's true plant parameters of vehicle `index`, as the
    /// core's `Params` (after randomisation).
    fn plant_params(&self, index: usize) -> PyResult<crate::types::PyParams> {
        let v = self.vehicles.get(index).ok_or_else(|| value_error(format!("index {index} out of range")))?;
        Ok(crate::types::PyParams { inner: *v.sim.plant().params() })
    }

    fn __repr__(&self) -> String {
        format!(
            "VecQuadrotor(num_envs={}, action={:?}, residual={}, obs_dim={}, frame_skip={})",
            self.vehicles.len(),
            match self.cfg.action {
                ActionMode::Thrust => "thrust",
                ActionMode::RotorSpeeds => "rotor_speeds",
            },
            self.cfg.residual,
            self.cfg.obs_dim(),
            self.cfg.frame_skip
        )
    }
}
