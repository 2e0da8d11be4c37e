//! The controllers: the per-channel adaptive backstepping law and the
//! paper's law as its preset.
//!
//! [`AdaptiveBackstepping`] splits each tick in two so a mixer can sit
//! between them (MODEL.md §4.1): [`command`](AdaptiveBackstepping::command)
//! computes U from the measured state and [`adapt`](AdaptiveBackstepping::adapt)
//! advances the estimates with the U the plant really got.

mod backstepping;
mod channel;
mod gains;

pub use backstepping::{AdaptiveBackstepping, Command};
pub use gains::{Estimates, Gains, Setpoint};
