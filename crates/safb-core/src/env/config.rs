//! What every vehicle of an environment shares: the action mode, the
//! observation, the frame skip, the reward's weights, the box and the
//! randomisation, validated once.

use nalgebra::Vector3;

use crate::error::{finite, non_negative, positive, Error};

/// The observation's length with the tracking error: the 12-state, then
/// p − p_d and v − v_d.
pub const MAX_OBS_DIM: usize = 18;

/// What a normalised action a ∈ [−1, 1]⁴ maps to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ActionMode {
    /// U1…U4: the thrust and the three moments' forces.
    #[default]
    Thrust,
    /// The rotor speeds Ω1…Ω4.
    RotorSpeeds,
}

impl ActionMode {
    /// `"thrust"` or `"rotor_speeds"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ActionMode::Thrust => "thrust",
            ActionMode::RotorSpeeds => "rotor_speeds",
        }
    }
}

/// The reward's weights, at the state after the step, with e_p = p − p_d,
/// e_v = v − v_d (true state, unshaped reference) and the clipped action a:
///
/// ```text
/// r = alive_bonus − position_weight·‖e_p‖ − velocity_weight·‖e_v‖
///     − effort_weight·‖a‖²/4 − crash_penalty·[terminated]
/// ```
///
/// Default: 1, 1, 0.1, 0.01, 100.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// Paid every step (any finite value).
    pub alive_bonus: f64,
    /// Per metre of position error (≥ 0).
    pub position_weight: f64,
    /// Per m/s of velocity error (≥ 0).
    pub velocity_weight: f64,
    /// Per unit of ‖a‖²/4 (≥ 0).
    pub effort_weight: f64,
    /// Taken once, on the step that terminates (≥ 0).
    pub crash_penalty: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self { alive_bonus: 1.0, position_weight: 1.0, velocity_weight: 0.1, effort_weight: 0.01, crash_penalty: 100.0 }
    }
}

/// Domain randomisation per episode: half-widths of uniform draws, u
/// uniform in [−1, 1), each 0 for off. The relative ones scale a value by
/// (1 + f·u), the absolute ones add h·u.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Randomize {
    /// The plant's mass, relative (< 1).
    pub mass: f64,
    /// The plant's arm length, relative (< 1).
    pub arm_length: f64,
    /// The plant's Ix, Iy and Iz, each drawn, relative (< 1).
    pub inertia: f64,
    /// The plant's rotor inertia Jr, relative (< 1).
    pub rotor_inertia: f64,
    /// The plant's thrust factor b, relative (< 1).
    pub thrust_factor: f64,
    /// The plant's drag factor d, relative (< 1).
    pub drag_factor: f64,
    /// Added to each axis of the constant disturbance force \[N\].
    pub force: f64,
    /// Added to each axis of the constant disturbance torque \[N·m\].
    pub torque: f64,
    /// The noise levels, all scaled by one draw, relative (≤ 1).
    pub noise: f64,
    /// Added to each initial Euler angle \[rad\].
    pub attitude: f64,
    /// Added to each initial position coordinate \[m\].
    pub position: f64,
    /// Added to each initial velocity component \[m/s\].
    pub velocity: f64,
    /// Whether the episode is randomised at all. On, the seeds of the
    /// disturbance's gust and the scenario's noise are drawn per episode
    /// too, even with every half-width 0; off, the scenario flies exactly
    /// as written.
    pub enabled: bool,
}

impl Randomize {
    /// The half-widths' names, as [`half_width_mut`](Self::half_width_mut) knows them.
    pub const KEYS: [&'static str; 12] = [
        "mass",
        "arm_length",
        "inertia",
        "rotor_inertia",
        "thrust_factor",
        "drag_factor",
        "force",
        "torque",
        "noise",
        "attitude",
        "position",
        "velocity",
    ];

    /// The half-width named `key` (one of [`KEYS`](Self::KEYS)), or `None`.
    ///
    /// ```
    /// let mut r = safb_core::env::Randomize::default();
    /// *r.half_width_mut("mass").unwrap() = 0.2;
    /// assert_eq!(r.mass, 0.2);
    /// assert!(r.half_width_mut("wind").is_none());
    /// ```
    pub fn half_width_mut(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "mass" => &mut self.mass,
            "arm_length" => &mut self.arm_length,
            "inertia" => &mut self.inertia,
            "rotor_inertia" => &mut self.rotor_inertia,
            "thrust_factor" => &mut self.thrust_factor,
            "drag_factor" => &mut self.drag_factor,
            "force" => &mut self.force,
            "torque" => &mut self.torque,
            "noise" => &mut self.noise,
            "attitude" => &mut self.attitude,
            "position" => &mut self.position,
            "velocity" => &mut self.velocity,
            _ => return None,
        })
    }

    /// Every half-width finite and ≥ 0; the plant's below 1, the noise's at
    /// most 1 (a scale never reaches 0 or below, the noise at most 0).
    pub fn validate(&self) -> Result<(), Error> {
        let below_one = |name: &'static str, value: f64| {
            if value.is_finite() && (0.0..1.0).contains(&value) {
                Ok(())
            } else {
                Err(Error::InvalidParameter { name, value, requirement: "finite, >= 0 and < 1 (relative)" })
            }
        };
        below_one("randomize.mass", self.mass)?;
        below_one("randomize.arm_length", self.arm_length)?;
        below_one("randomize.inertia", self.inertia)?;
        below_one("randomize.rotor_inertia", self.rotor_inertia)?;
        below_one("randomize.thrust_factor", self.thrust_factor)?;
        below_one("randomize.drag_factor", self.drag_factor)?;
        if !(self.noise.is_finite() && (0.0..=1.0).contains(&self.noise)) {
            return Err(Error::InvalidParameter {
                name: "randomize.noise",
                value: self.noise,
                requirement: "finite, >= 0 and <= 1 (relative)",
            });
        }
        non_negative("randomize.force", self.force)?;
        non_negative("randomize.torque", self.torque)?;
        non_negative("randomize.attitude", self.attitude)?;
        non_negative("randomize.position", self.position)?;
        non_negative("randomize.velocity", self.velocity)?;
        Ok(())
    }
}

/// Everything the vehicles of an environment share.
///
/// Default: thrust actions, not residual, residual scale 0.25, the
/// tracking error observed, one tick per step, the default
/// [`RewardWeights`], a box of 5 m each way, no randomisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvConfig {
    /// What an action maps to.
    pub action: ActionMode,
    /// Whether the scenario's law flies and the action adds to its command.
    pub residual: bool,
    /// The residual action's scale (≥ 0).
    pub residual_scale: f64,
    /// Whether the observation has the tracking error (18 values, else 12).
    pub observe_error: bool,
    /// Ticks per step (≥ 1).
    pub frame_skip: usize,
    /// The reward's weights.
    pub weights: RewardWeights,
    /// The box: half-widths bx, by and the height bz \[m\] (each > 0).
    pub bounds: Vector3<f64>,
    /// Domain randomisation per episode.
    pub randomize: Randomize,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            action: ActionMode::Thrust,
            residual: false,
            residual_scale: 0.25,
            observe_error: true,
            frame_skip: 1,
            weights: RewardWeights::default(),
            bounds: Vector3::new(5.0, 5.0, 5.0),
            randomize: Randomize::default(),
        }
    }
}

impl EnvConfig {
    /// The observation's length: 12, or 18 ([`MAX_OBS_DIM`]) with the tracking error.
    #[must_use]
    pub fn obs_dim(&self) -> usize {
        if self.observe_error {
            MAX_OBS_DIM
        } else {
            12
        }
    }

    /// Every field in its range (see each field), named as the field is.
    pub fn validate(&self) -> Result<(), Error> {
        non_negative("residual_scale", self.residual_scale)?;
        if self.frame_skip == 0 {
            return Err(Error::InvalidParameter { name: "frame_skip", value: 0.0, requirement: ">= 1" });
        }
        let w = &self.weights;
        finite("alive_bonus", w.alive_bonus)?;
        non_negative("position_weight", w.position_weight)?;
        non_negative("velocity_weight", w.velocity_weight)?;
        non_negative("effort_weight", w.effort_weight)?;
        non_negative("crash_penalty", w.crash_penalty)?;
        positive("bounds.x", self.bounds.x)?;
        positive("bounds.y", self.bounds.y)?;
        positive("bounds.z", self.bounds.z)?;
        self.randomize.validate()
    }
}
