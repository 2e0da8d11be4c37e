//! The classical fourth-order Runge–Kutta step.

use core::ops::{Add, Mul};

use crate::real::lit;
use crate::Real;

/// One classical RK4 step of ẋ = f(x) over h:
///
/// ```text
/// k1 = f(x)            k2 = f(x + h/2·k1)
/// k3 = f(x + h/2·k2)   k4 = f(x + h·k3)
/// x(t+h) ≈ x + h/6·(k1 + 2k2 + 2k3 + k4)
/// ```
///
/// Works on any `Copy` vector space: [`State`](crate::State), nalgebra's
/// `SVector`, or a plain float. Inputs held over the step (a zero-order
/// hold) are captured by the closure.
///
/// ```
/// // ẋ = −x from 1 over 0.1: exp(−0.1) to fifth order.
/// let x = safb_core::rk4_step(|x: f64| -x, 1.0, 0.1);
/// assert!((x - (-0.1f64).exp()).abs() < 1e-7);
/// ```
#[inline]
pub fn rk4_step<T, V, F>(mut f: F, x: V, h: T) -> V
where
    T: Real,
    V: Copy + Add<Output = V> + Mul<T, Output = V>,
    F: FnMut(V) -> V,
{
    let k1 = f(x);
    rk4_step_from(f, x, k1, h)
}

/// [`rk4_step`] with its first stage k1 = f(x) already evaluated (a caller
/// that has f's work at x at hand, e.g. shared with a controller).
#[inline(always)]
pub fn rk4_step_from<T, V, F>(mut f: F, x: V, k1: V, h: T) -> V
where
    T: Real,
    V: Copy + Add<Output = V> + Mul<T, Output = V>,
    F: FnMut(V) -> V,
{
    let half = h * lit::<T>(0.5);
    let k2 = f(x + k1 * half);
    let k3 = f(x + k2 * half);
    let k4 = f(x + k3 * h);
    let sixth = h / lit::<T>(6.0);
    x + (k1 + (k2 + k3) * lit::<T>(2.0) + k4) * sixth
}
