//! One episode's scenario, drawn from the base scenario and the episode's stream.

use crate::error::Error;
use crate::{NormalStream, Scenario};

use super::Randomize;

/// `x · (1 + f·u)`, u uniform in [−1, 1) (no draw for f = 0).
fn scale(stream: &mut NormalStream, x: f64, f: f64) -> f64 {
    if f == 0.0 {
        x
    } else {
        x * (1.0 + f * stream.next_symmetric())
    }
}

/// `x + h·u` (no draw for h = 0).
fn shift(stream: &mut NormalStream, x: f64, h: f64) -> f64 {
    if h == 0.0 {
        x
    } else {
        x + h * stream.next_symmetric()
    }
}

impl Randomize {
    /// The episode's scenario: `base` with the draws of `self`, in this
    /// order from `stream`: mass, arm length, Ix, Iy, Iz, Jr, b, d (the
    /// plant only: the law keeps the nominal values), the disturbance's
    /// force x, y, z and torque x, y, z, the gust's seed, the noise scale
    /// and seed, the initial attitude, position and velocity (x, y, z each).
    /// A half-width of 0 draws nothing. `base` itself when not
    /// [`enabled`](Self::enabled).
    ///
    /// ```
    /// use safb_core::{env::Randomize, NormalStream, Scenario};
    /// let base = Scenario::<f64>::default();
    /// let r = Randomize { mass: 0.3, enabled: true, ..Randomize::default() };
    /// let s = r.episode(&base, &mut NormalStream::new(1))?;
    /// let m = base.plant.params(&base.params)?.mass;
    /// assert!((s.plant.mass.unwrap() / m - 1.0).abs() <= 0.3);
    /// # Ok::<(), safb_core::Error>(())
    /// ```
    pub fn episode(&self, base: &Scenario<f64>, stream: &mut NormalStream) -> Result<Scenario<f64>, Error> {
        let mut s = base.clone();
        if !self.enabled {
            return Ok(s);
        }
        let plant = s.plant.params(&s.params)?;
        s.plant.mass = Some(scale(stream, plant.mass, self.mass));
        s.plant.arm_length = Some(scale(stream, plant.arm_length, self.arm_length));
        s.plant.inertia_x = Some(scale(stream, plant.inertia_x, self.inertia));
        s.plant.inertia_y = Some(scale(stream, plant.inertia_y, self.inertia));
        s.plant.inertia_z = Some(scale(stream, plant.inertia_z, self.inertia));
        s.plant.rotor_inertia = Some(scale(stream, plant.rotor_inertia, self.rotor_inertia));
        s.plant.thrust_factor = Some(scale(stream, plant.thrust_factor, self.thrust_factor));
        s.plant.drag_factor = Some(scale(stream, plant.drag_factor, self.drag_factor));
        for f in s.disturbance.force.iter_mut() {
            *f = shift(stream, *f, self.force);
        }
        for m in s.disturbance.torque.iter_mut() {
            *m = shift(stream, *m, self.torque);
        }
        if let Some(g) = s.disturbance.gust.as_mut() {
            g.seed = stream.next_u64();
        }
        let n = &mut s.noise;
        let k = scale(stream, 1.0, self.noise);
        n.angle *= k;
        n.rate *= k;
        n.position *= k;
        n.velocity *= k;
        n.seed = stream.next_u64();
        let x = &mut s.initial_state;
        for (q, h) in
            [(&mut x.attitude, self.attitude), (&mut x.position, self.position), (&mut x.velocity, self.velocity)]
        {
            for c in q.iter_mut() {
                *c = shift(stream, *c, h);
            }
        }
        Ok(s)
    }
}
