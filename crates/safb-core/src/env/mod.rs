//! Reinforcement-learning environments (`std`): the engine of Gymnasium's
//! `safb/Quadrotor-v0` and `safb/QuadrotorVector-v0`.
//!
//! A vehicle ([`Env`]) is a [`Scenario`](crate::Scenario)'s closed loop
//! (plant, law, reference, disturbance, noise). A step maps the normalised
//! action to U1…U4 or to rotor speeds ([`ActionMap`]), through the core's
//! rotor map and clip, and either flies it alone
//! ([`ClosedLoop::tick_open`](crate::ClosedLoop::tick_open)) or adds it to
//! the law's command ([`ClosedLoop::tick_with`](crate::ClosedLoop::tick_with),
//! residual mode), for [`frame_skip`](EnvConfig::frame_skip) ticks. Then:
//!
//! - the reward ([`RewardWeights::reward`]) at the state after the step;
//! - termination ([`EpisodeStatus::of`]) on the true state: the tilt floor
//!   every law refuses below, the ground, the box; or a tick the core refused;
//! - truncation at the scenario's duration;
//! - the observation ([`Env::observe`]): the 12-state measured with the
//!   scenario's noise, and the tracking error.
//!
//! Episodes are seeded: one [`NormalStream`](crate::NormalStream) per
//! episode draws its randomisation ([`Randomize::episode`]), the seeds of
//! its noise and gust, and the next episode's seed, the one the auto-reset
//! of [`VecEnv`] ([`Env::step_or_reset`]) starts from.
//!
//! ```
//! use safb_core::env::{Env, EnvConfig, EpisodeStatus, MAX_OBS_DIM};
//! use safb_core::Scenario;
//!
//! let mut s = Scenario::<f64>::default();      // the paper's plant, 1 kHz
//! s.initial_state.position.z = 1.0;            // hover at 1 m
//! let mut env = Env::new(s, EnvConfig::default())?;
//! let mut obs = [0f32; MAX_OBS_DIM];
//! env.reset(42, &mut obs)?;
//! assert_eq!(obs[6], 1.0);                     // z, in the paper's order
//! let mut step = env.step(&[-1.0, 0.0, 0.0, 0.0], &mut obs).unwrap(); // no thrust
//! while !step.terminated {
//!     step = env.step(&[-1.0, 0.0, 0.0, 0.0], &mut obs).unwrap();
//! }
//! assert_eq!(env.status(), EpisodeStatus::Ground);
//! assert!(step.reward < -99.0);                // the crash penalty, 100
//! assert!(env.step(&[0.0; 4], &mut obs).is_none()); // ended: reset first
//! # Ok::<(), safb_core::Error>(())
//! ```

mod action;
mod config;
mod randomize;
mod reward;
mod single;
mod vector;

pub use action::ActionMap;
pub use config::{ActionMode, EnvConfig, Randomize, RewardWeights, MAX_OBS_DIM};
pub use reward::EpisodeStatus;
pub use single::{Env, Step, DEFAULT_THRUST_TO_WEIGHT};
pub use vector::VecEnv;
