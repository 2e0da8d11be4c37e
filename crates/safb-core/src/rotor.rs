//! The rotor map of the plus configuration (MODEL.md §2, ref. \[13\]) and clipping.

use nalgebra::Vector4;

use crate::model::Quadrotor;
use crate::state::Input;
use crate::Real;

/// What the rotors really deliver for a commanded [`Input`]: the clipped
/// squared speeds and the forces and Ωr they produce.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = "T: Real + serde::Serialize + serde::de::DeserializeOwned"))]
pub struct Actuation<T: Real> {
    /// Ω1²…Ω4² after clipping to [0, Ωmax²] [rad²/s²].
    pub speeds_squared: Vector4<T>,
    /// Ū, the inputs the clipped speeds really give.
    pub input: Input<T>,
    /// Ωr = Ω2 + Ω4 − Ω1 − Ω3 of the clipped speeds [rad/s].
    pub omega_r: T,
    /// `true` when any squared speed was clipped (or was not finite).
    pub saturated: bool,
}

impl<T: Real> Quadrotor<T> {
    /// The squared rotor speeds Ω1²…Ω4² that give `u` exactly (unclipped;
    /// some may be negative or above Ωmax²). Inverse of
    ///
    /// ```text
    /// U1 = b(Ω1² + Ω2² + Ω3² + Ω4²)   U2 = b(Ω4² − Ω2²)
    /// U3 = b(Ω3² − Ω1²)               U4 = d(Ω2² + Ω4² − Ω1² − Ω3²)
    /// ```
    #[inline]
    pub fn rotor_speeds_squared(&self, u: &Input<T>) -> Vector4<T> {
        let r = self.reciprocals();
        let collective = u.thrust * r.quarter_thrust_factor;
        let yaw = u.yaw_moment * r.quarter_drag_factor;
        let roll = u.roll_force * r.half_thrust_factor;
        let pitch = u.pitch_force * r.half_thrust_factor;
        Vector4::new(
            collective - yaw - pitch,
            collective + yaw - roll,
            collective - yaw + pitch,
            collective + yaw + roll,
        )
    }

    /// Clips squared speeds to [0, Ωmax²] (no upper bound when
    /// [`Params::max_rotor_speed`](crate::Params::max_rotor_speed) is `None`).
    /// A non-finite squared speed becomes 0 (rotor stopped), never NaN.
    /// Returns the clipped speeds and whether anything was clipped.
    #[inline]
    pub fn clip_speeds_squared(&self, w: &Vector4<T>) -> (Vector4<T>, bool) {
        let mut saturated = false;
        // Without a limit, the largest finite value: only +∞ fails `wi <= hi`.
        let hi = self.reciprocals().speed_squared_limit;
        let largest = T::max_value().unwrap_or_else(T::one);
        let clipped = w.map(|wi| {
            if wi >= T::zero() && wi <= hi {
                return wi;
            }
            saturated = true;
            // Above the limit but finite, or negative, ±∞ or NaN (which fails every comparison).
            if wi > hi && wi <= largest {
                hi
            } else {
                T::zero()
            }
        });
        (clipped, saturated)
    }

    /// The inputs and Ωr produced by non-negative squared speeds `w`
    /// (forward rotor map, MODEL.md §2).
    #[inline]
    pub fn rotor_output(&self, w: &Vector4<T>) -> (Input<T>, T) {
        let p = self.params();
        let (w1, w2, w3, w4) = (w.x, w.y, w.z, w.w);
        let input = Input {
            thrust: p.thrust_factor * (w1 + w2 + w3 + w4),
            roll_force: p.thrust_factor * (w4 - w2),
            pitch_force: p.thrust_factor * (w3 - w1),
            yaw_moment: p.drag_factor * (w2 + w4 - w1 - w3),
        };
        let omega_r = w2.fsqrt() + w4.fsqrt() - w1.fsqrt() - w3.fsqrt();
        (input, omega_r)
    }

    /// Command → squared speeds → clip → what the plant really gets
    /// (MODEL.md §4.1, step 3).
    ///
    /// ```
    /// use safb_core::{Input, Quadrotor};
    /// let quad = Quadrotor::<f64>::paper();
    /// let u = Input { thrust: 6.0, roll_force: 0.01, ..Input::default() };
    /// let a = quad.actuate(&u);
    /// assert!(!a.saturated);
    /// assert!((a.input.roll_force - 0.01).abs() < 1e-12);
    /// ```
    #[inline]
    pub fn actuate(&self, u: &Input<T>) -> Actuation<T> {
        let (speeds_squared, saturated) = self.clip_speeds_squared(&self.rotor_speeds_squared(u));
        let (input, omega_r) = self.rotor_output(&speeds_squared);
        Actuation { speeds_squared, input, omega_r, saturated }
    }
}
