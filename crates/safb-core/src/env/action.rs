//! A normalised action a ∈ [−1, 1]⁴ as what goes into the rotor map.

use nalgebra::Vector4;

use crate::error::Error;
use crate::{Input, Params, Quadrotor};

use super::{ActionMode, EnvConfig};

/// The action mapping of one episode's plant, with Ωmax its rotor limit,
/// b its thrust factor and d its drag factor:
///
/// ```text
/// thrust:                 U = (2bΩmax²·(1 + a1), bΩmax²·a2, bΩmax²·a3, 2dΩmax²·a4)
/// thrust, residual:       ΔU = k·(2bΩmax²·a1, bΩmax²·a2, bΩmax²·a3, 2dΩmax²·a4)
/// rotor_speeds:           Ωi = Ωmax·(1 + ai)/2, then the rotor map
/// rotor_speeds, residual: ΔΩi² = k·Ωmax²/2·ai, then the rotor map
/// ```
///
/// k the residual scale. a1 = 0 in thrust mode is half the maximum
/// thrust: hover at thrust-to-weight 2. The residual ΔU adds to the law's
/// command; the rotor map is linear in the squared speeds, so a change of
/// them maps to a change of U.
///
/// ```
/// use safb_core::{env::{ActionMap, EnvConfig}, Params, Quadrotor};
/// let params = Params::<f64>::paper().with_thrust_to_weight(2.0);
/// let map = ActionMap::new(&EnvConfig::default(), &params)?;
/// let u = map.input(&Quadrotor::new(params)?, &[0.0; 4]);
/// assert!((u.thrust - params.mass * params.gravity).abs() < 1e-9); // hover
/// # Ok::<(), safb_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionMap {
    mode: ActionMode,
    residual: bool,
    residual_scale: f64,
    /// Half ranges of U1…U4 for a = ±1: (2bΩmax², bΩmax², bΩmax², 2dΩmax²).
    half_range: [f64; 4],
    /// Ωmax of the plant \[rad/s\].
    omega_max: f64,
}

impl ActionMap {
    /// The mapping of `config` on a plant of `params`, which must have a
    /// rotor limit Ωmax.
    pub fn new(config: &EnvConfig, params: &Params<f64>) -> Result<Self, Error> {
        let omega_max = params.max_rotor_speed.ok_or(Error::InvalidParameter {
            name: "max_rotor_speed",
            value: f64::NAN,
            requirement: "set: the actions are scaled to the rotor limit",
        })?;
        let w2 = omega_max * omega_max;
        let b = params.thrust_factor;
        let half_range = [2.0 * b * w2, b * w2, b * w2, 2.0 * params.drag_factor * w2];
        Ok(Self {
            mode: config.action,
            residual: config.residual,
            residual_scale: config.residual_scale,
            half_range,
            omega_max,
        })
    }

    /// Ωmax of the plant \[rad/s\].
    #[must_use]
    pub fn omega_max(&self) -> f64 {
        self.omega_max
    }

    /// The half ranges of U1…U4 for a = ±1: (2bΩmax², bΩmax², bΩmax², 2dΩmax²).
    #[must_use]
    pub fn half_range(&self) -> [f64; 4] {
        self.half_range
    }

    /// U1…U4 (or ΔU in residual mode) of the action `a`, already clipped
    /// to [−1, 1]⁴, on `plant` (the episode's plant, for the rotor map).
    #[must_use]
    pub fn input(&self, plant: &Quadrotor<f64>, a: &[f64; 4]) -> Input<f64> {
        let h = &self.half_range;
        match (self.mode, self.residual) {
            (ActionMode::Thrust, false) => {
                Input::from_array([h[0] * (1.0 + a[0]), h[1] * a[1], h[2] * a[2], h[3] * a[3]])
            }
            (ActionMode::Thrust, true) => {
                let k = self.residual_scale;
                Input::from_array([k * h[0] * a[0], k * h[1] * a[1], k * h[2] * a[2], k * h[3] * a[3]])
            }
            (ActionMode::RotorSpeeds, false) => {
                let w = a.map(|ai| {
                    let omega = 0.5 * (1.0 + ai) * self.omega_max;
                    omega * omega
                });
                plant.rotor_output(&Vector4::from(w)).0
            }
            (ActionMode::RotorSpeeds, true) => {
                let k = 0.5 * self.residual_scale * self.omega_max * self.omega_max;
                plant.rotor_output(&Vector4::from(a.map(|ai| k * ai))).0
            }
        }
    }
}
