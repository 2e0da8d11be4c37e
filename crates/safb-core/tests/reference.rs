//! Reference trajectories: analytic derivatives, the shaping filter's
//! limits and consistency, waypoint switching, sample interpolation and
//! validation. Every check runs for f32 and f64.
#![allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // step counts from durations, f32 from f64
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::{Vector2, Vector3};
use safb_core::{
    AnyReference, Circle, Error, Lissajous, Reference, ReferencePoint, Sample, Samples, ShapedSetpoint, Shaper,
    Shaping, Waypoint, Waypoints,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

fn dist<T: Float>(a: &Vector3<T>, b: &Vector3<T>) -> f64 {
    (a - b).norm().to()
}

#[allow(clippy::needless_pass_by_value)] // takes what the constructor returns
fn invalid<T>(r: Result<T, Error>) -> (&'static str, f64, &'static str) {
    match r {
        Err(Error::InvalidParameter { name, value, requirement }) => (name, value, requirement),
        Err(e) => panic!("wrong error {e:?}"),
        Ok(_) => panic!("accepted"),
    }
}

fn single<T: Float>() -> bool {
    T::EPS > 1e-10
}

/// Central differences of `target`: position → velocity, velocity → acceleration.
fn check_derivatives<T: Float, R: Reference<T>>(r: &R, times: &[f64], scale: f64) {
    let h = if single::<T>() { 1e-2 } else { 1e-5 };
    let tol = scale * if single::<T>() { 3e-3 } else { 1e-7 };
    for &t in times {
        let at = |s: f64| r.target(T::f(s));
        let (m, p) = (at(t - h), at(t + h));
        let c = at(t);
        let fd_v = (p.position - m.position) / T::f(2.0 * h);
        let fd_a = (p.velocity - m.velocity) / T::f(2.0 * h);
        assert!(dist(&fd_v, &c.velocity) < tol, "t = {t}: velocity {} vs fd {}", c.velocity, fd_v);
        assert!(dist(&fd_a, &c.acceleration) < tol, "t = {t}: acceleration {} vs fd {}", c.acceleration, fd_a);
        assert_eq!(c.yaw_rate, T::zero());
        assert_eq!(c.yaw_accel, T::zero());
    }
}

fn circle_derivatives_and_closed_form<T: Float>() {
    for omega in [0.7, -1.3] {
        let (cx, cy, cz, r) = (1.0, -2.0, 3.0, 1.5);
        let mut c = Circle::new(v3::<T>(cx, cy, cz), T::f(r), T::f(omega), T::f(0.25)).unwrap();
        let times = [0.0, 0.4, 1.7, 5.3, 9.9];
        check_derivatives(&c, &times, r * omega * omega);
        let tol = 1e3 * T::EPS * 10.0;
        for t in times {
            let got = c.target(T::f(t));
            let (s, co) = (omega * t).sin_cos();
            let want_p = v3::<T>(cx + r * co, cy + r * s, cz);
            let want_v = v3::<T>(-r * omega * s, r * omega * co, 0.0);
            let want_a = v3::<T>(-r * omega * omega * co, -r * omega * omega * s, 0.0);
            assert!(dist(&got.position, &want_p) < tol, "t = {t}");
            assert!(dist(&got.velocity, &want_v) < tol, "t = {t}");
            assert!(dist(&got.acceleration, &want_a) < tol, "t = {t}");
            assert_eq!(got.yaw, T::f(0.25));
            assert_eq!(c.next(T::f(t), T::f(0.01)), got); // not shaped
        }
        c.start(v3(9.0, 9.0, 9.0), T::f(1.0)); // a trajectory in absolute time
        assert_eq!(c.next(T::zero(), T::f(0.01)).position, v3::<T>(cx + r, cy, cz));
    }
}
for_both_floats!(circle_derivatives_and_closed_form);

fn lissajous_derivatives_and_figure8<T: Float>() {
    let (a, w, alt) = (2.0, 0.8, 1.5);
    let mut f8 = Lissajous::figure8(T::f(a), T::f(w), T::f(alt)).unwrap();
    let times = [0.0, 0.3, 1.1, 4.2, 7.7];
    check_derivatives(&f8, &times, a * 4.0 * w * w);
    let p0 = f8.next(T::zero(), T::f(0.01));
    assert_eq!(p0.position, v3::<T>(0.0, 0.0, alt));
    assert!(dist(&p0.velocity, &v3::<T>(a * w, a * w, 0.0)) < 4.0 * T::EPS);
    let tol = 1e4 * T::EPS;
    for t in times {
        let got = f8.target(T::f(t));
        let want = v3::<T>(a * (w * t).sin(), a / 2.0 * (2.0 * w * t).sin(), alt);
        assert!(dist(&got.position, &want) < tol, "t = {t}: {} vs {want}", got.position);
        let want_v = v3::<T>(a * w * (w * t).cos(), a * w * (2.0 * w * t).cos(), 0.0);
        assert!(dist(&got.velocity, &want_v) < tol, "t = {t}");
    }

    let (am, om, ph) = ([1.2, 0.7], [0.9, 2.1], [0.3, -1.0]);
    let l = Lissajous::new(
        v3::<T>(0.5, -0.5, 2.0),
        Vector2::new(T::f(am[0]), T::f(am[1])),
        Vector2::new(T::f(om[0]), T::f(om[1])),
        Vector2::new(T::f(ph[0]), T::f(ph[1])),
        T::f(-0.4),
    )
    .unwrap();
    check_derivatives(&l, &times, 0.7 * 2.1 * 2.1);
    for t in times {
        let got = l.target(T::f(t));
        let (sx, cx) = (om[0] * t + ph[0]).sin_cos();
        let (sy, cy) = (om[1] * t + ph[1]).sin_cos();
        let want_a = v3::<T>(-am[0] * om[0] * om[0] * sx, -am[1] * om[1] * om[1] * sy, 0.0);
        let want_v = v3::<T>(am[0] * om[0] * cx, am[1] * om[1] * cy, 0.0);
        assert!(dist(&got.acceleration, &want_a) < tol, "t = {t}");
        assert!(dist(&got.velocity, &want_v) < tol, "t = {t}");
        assert_eq!(got.position.z, T::f(2.0));
        assert_eq!(got.yaw, T::f(-0.4));
    }
    assert_eq!(invalid(Lissajous::figure8(T::zero(), T::one(), T::one())).0, "reference.lissajous.amplitude");
    assert_eq!(invalid(Lissajous::figure8(T::one(), T::zero(), T::one())).0, "reference.lissajous.omega");
    assert_eq!(invalid(Lissajous::figure8(T::one(), T::one(), T::f(f64::NAN))).0, "reference.lissajous.centre");
    assert_eq!(
        invalid(Circle::new(v3::<T>(0.0, 0.0, 1.0), T::zero(), T::one(), T::zero())).0,
        "reference.circle.radius"
    );
    assert_eq!(
        invalid(Circle::new(v3::<T>(0.0, 0.0, 1.0), T::one(), T::zero(), T::zero())).0,
        "reference.circle.omega"
    );
    let inf = T::f(f64::INFINITY);
    assert_eq!(invalid(Circle::new(v3::<T>(0.0, 0.0, 1.0), T::one(), inf, T::zero())).0, "reference.circle.omega");
    assert_eq!(invalid(Circle::new(v3::<T>(0.0, 0.0, 1.0), T::one(), T::one(), inf)).0, "reference.circle.yaw");
}
for_both_floats!(lissajous_derivatives_and_figure8);

/// Runs a set-point step of `seconds` at tick `dt` from `from`, returning the points.
fn run_step<T: Float>(
    shaping: Shaping<T>,
    from: Vector3<T>,
    to: Vector3<T>,
    dt: f64,
    seconds: f64,
) -> Vec<ReferencePoint<T>> {
    let mut r = ShapedSetpoint::new(to, T::zero(), shaping).unwrap();
    r.start(from, T::zero());
    let n = (seconds / dt).round() as usize;
    (0..=n).map(|k| r.next(T::f(k as f64 * dt), T::f(dt))).collect()
}

fn shaper_settles_without_overshoot<T: Float>() {
    for axis in [0, 2] {
        let mut to = v3::<T>(1.0, -1.0, 0.5);
        let from = to;
        to[axis] += T::f(2.0);
        let pts = run_step(Shaping::default(), from, to, 1e-3, 20.0);
        let peak = pts.iter().map(|p| p.position[axis].to()).fold(f64::MIN, f64::max);
        let overshoot = peak - to[axis].to();
        assert!(overshoot < 1e-3, "axis {axis}: overshoot {overshoot}");
        let last = pts.last().unwrap();
        assert!(dist(&last.position, &to) < 1e-4, "axis {axis}: ends at {}", last.position);
        assert!(last.velocity.norm().to() < 1e-4);
        // the other axes never move
        for p in &pts {
            for other in (0..3).filter(|&o| o != axis) {
                assert_eq!(p.position[other], from[other]);
            }
        }
    }
}
for_both_floats!(shaper_settles_without_overshoot);

fn shaper_respects_the_limits<T: Float>() {
    let slack = 1.0 + 1e2 * T::EPS;
    let horizontal = |v: &Vector3<T>| v.x.to().hypot(v.y.to());
    // 10 m horizontal step: 5 m/s and 3 m/s² bind.
    let pts = run_step::<T>(Shaping::default(), v3(0.0, 0.0, 1.0), v3(6.0, 8.0, 1.0), 1e-3, 15.0);
    let vmax = pts.iter().map(|p| horizontal(&p.velocity)).fold(0.0, f64::max);
    let amax = pts.iter().map(|p| horizontal(&p.acceleration)).fold(0.0, f64::max);
    assert!(vmax <= 5.0 * slack && vmax > 4.9, "peak horizontal speed {vmax}");
    assert!(amax <= 3.0 * slack && amax > 2.99, "peak horizontal acceleration {amax}");
    assert!(dist(&pts.last().unwrap().position, &v3::<T>(6.0, 8.0, 1.0)) < 1e-3);
    // 2 m vertical step: never beyond 3 m/s, 3 m/s²; with a 0.5 m/s limit, the limit binds.
    for (max_v, step) in [(3.0, 2.0), (3.0, 20.0), (0.5, 2.0)] {
        let shaping = Shaping { max_speed_vertical: T::f(max_v), ..Shaping::default() };
        let pts = run_step::<T>(shaping, v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 1.0 + step), 1e-3, 20.0);
        let vz = pts.iter().map(|p| p.velocity.z.to().abs()).fold(0.0, f64::max);
        let az = pts.iter().map(|p| p.acceleration.z.to().abs()).fold(0.0, f64::max);
        assert!(vz <= max_v * slack, "{step} m step: peak vertical speed {vz} > {max_v}");
        assert!(az <= 3.0 * slack, "{step} m step: peak vertical acceleration {az}");
        if step > 10.0 || max_v < 1.0 {
            assert!(vz > 0.99 * max_v, "{step} m step: the speed limit should bind, peak {vz}");
        }
    }
}
for_both_floats!(shaper_respects_the_limits);

fn shaper_output_is_self_consistent<T: Float>() {
    let dt = T::f(2e-3);
    let start = v3::<T>(1.0, 2.0, 3.0);
    let mut r = ShapedSetpoint::new(v3(11.0, -4.0, 20.0), T::f(1.5), Shaping::default()).unwrap();
    r.start(start, T::f(0.4));
    let first = r.next(T::zero(), dt);
    assert_eq!(first.position, start);
    assert_eq!(first.velocity, Vector3::zeros());
    assert_eq!(first.yaw, T::f(0.4));
    assert_eq!(first.yaw_rate, T::zero());
    // integrate the returned accelerations, semi-implicit Euler
    let (mut p, mut v, mut yaw, mut yaw_rate) = (first.position, first.velocity, first.yaw, first.yaw_rate);
    let (mut a, mut yaw_accel) = (first.acceleration, first.yaw_accel);
    let tol = 1e2 * T::EPS * 30.0;
    for k in 1..10_000 {
        if k == 4_000 {
            r.set_target(v3(-3.0, 0.0, 2.0), T::f(-1.0)).unwrap(); // mid-flight change
        }
        v += a * dt;
        p += v * dt;
        yaw_rate += yaw_accel * dt;
        yaw += yaw_rate * dt;
        let got = r.next(T::f(f64::from(k) * 2e-3), dt);
        assert!(dist(&got.velocity, &v) < tol && dist(&got.position, &p) < tol, "tick {k}");
        assert!((got.yaw - yaw).to().abs() < tol && (got.yaw_rate - yaw_rate).to().abs() < tol, "tick {k}");
        (a, yaw_accel) = (got.acceleration, got.yaw_accel);
    }
    assert!(dist(&p, &v3::<T>(-3.0, 0.0, 2.0)) < 1e-3, "ends at {p}");
    assert!((yaw.to() + 1.0).abs() < 1e-3);
    assert_eq!(r.target(T::f(100.0)), ReferencePoint::hold(v3(-3.0, 0.0, 2.0), T::f(-1.0)));
    assert_eq!(invalid(r.set_target(v3(f64::NAN, 0.0, 0.0), T::zero())).0, "reference.setpoint.position");
    assert_eq!(invalid(r.set_target(v3(0.0, 0.0, 0.0), T::f(f64::INFINITY))).0, "reference.setpoint.yaw");
    assert_eq!(r.target(T::zero()).position, v3::<T>(-3.0, 0.0, 2.0), "a refused target changes nothing");
    // dt not > 0: the filter does not advance, and nothing is NaN
    let before = *r.shaper();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let pt = r.next(T::zero(), T::f(bad));
        assert!(pt.is_finite());
        assert_eq!(*r.shaper(), before);
    }
}
for_both_floats!(shaper_output_is_self_consistent);

fn small_step_is_the_linear_response<T: Float>() {
    // 1 mm: no limit active, so the filter is the linear critically damped one.
    let step = 1e-3;
    let wn = 2.0;
    let mut errors = Vec::new();
    for dt in [1e-2, 1e-3] {
        let pts = run_step::<T>(Shaping::default(), v3(0.0, 0.0, 0.0), v3(step, 0.0, step), dt, 6.0);
        let mut worst: f64 = 0.0;
        for (k, p) in pts.iter().enumerate() {
            let t = k as f64 * dt;
            let want = 1.0 - (1.0 + wn * t) * (-wn * t).exp();
            worst = worst.max((p.position.x.to() / step - want).abs()).max((p.position.z.to() / step - want).abs());
        }
        assert!(worst < 0.5 * wn * dt, "dt = {dt}: error {worst}");
        errors.push(worst);
    }
    // O(dt): ten times smaller tick, about ten times smaller error
    assert!(errors[1] < errors[0] / 5.0, "{errors:?}");

    // the yaw filter is the same, unlimited: a 1 rad step
    let mut f = Shaper::new(Shaping::<T>::default()).unwrap();
    f.reset(Vector3::zeros(), T::zero());
    let dt = 1e-3;
    for k in 0..6000 {
        let p = f.step(Vector3::zeros(), T::one(), T::f(dt));
        let t = f64::from(k) * dt;
        let want = 1.0 - (1.0 + wn * t) * (-wn * t).exp();
        assert!((p.yaw.to() - want).abs() < 2.0 * wn * dt, "t = {t}");
    }
}
for_both_floats!(small_step_is_the_linear_response);

fn shaping_validation_names_the_setting<T: Float>() {
    type Set<T> = fn(&mut Shaping<T>, T);
    let fields: [(&str, Set<T>); 6] = [
        ("reference.shaping.omega_n", |s, v| s.omega_n = v),
        ("reference.shaping.zeta", |s, v| s.zeta = v),
        ("reference.shaping.max_speed_horizontal", |s, v| s.max_speed_horizontal = v),
        ("reference.shaping.max_speed_vertical", |s, v| s.max_speed_vertical = v),
        ("reference.shaping.max_accel", |s, v| s.max_accel = v),
        ("reference.shaping.yaw_omega_n", |s, v| s.yaw_omega_n = v),
    ];
    for (name, set) in fields {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut s = Shaping::default();
            set(&mut s, T::f(bad));
            assert_eq!(invalid(Shaper::new(s)).0, name);
            assert_eq!(invalid(ShapedSetpoint::new(Vector3::zeros(), T::zero(), s)).0, name);
        }
    }
    let d = Shaping::<T>::default();
    assert_eq!(
        [d.omega_n, d.zeta, d.max_speed_horizontal, d.max_speed_vertical, d.max_accel, d.yaw_omega_n],
        [2.0, 1.0, 5.0, 3.0, 3.0, 2.0].map(T::f)
    );
}
for_both_floats!(shaping_validation_names_the_setting);

fn wp<T: Float>(time: f64, x: f64, yaw: f64) -> Waypoint<T> {
    Waypoint { time: T::f(time), position: v3(x, 0.0, 1.0), yaw: T::f(yaw) }
}

/// The waypoint reference against a bare shaper fed the expected set-point tick by tick.
fn check_waypoint_switching<T: Float, S: AsRef<[Waypoint<T>]>>(mut r: Waypoints<T, S>) {
    let dt = 0.25;
    let start = v3::<T>(-1.0, 0.0, 0.0);
    // ticks t = k/4; waypoints at 0.5, 1.0, 2.0: in force from ticks 2, 4, 8
    let expected = |k: usize| -> (Vector3<T>, T) {
        match k {
            0..=1 => (start, T::f(0.1)),
            2..=3 => (v3(1.0, 0.0, 1.0), T::f(0.0)),
            4..=7 => (v3(2.0, 0.0, 1.0), T::f(0.5)),
            _ => (v3(3.0, 0.0, 1.0), T::f(-0.5)),
        }
    };
    for _restart in 0..2 {
        r.start(start, T::f(0.1));
        let mut shadow = Shaper::new(*r.shaper().settings()).unwrap();
        shadow.reset(start, T::f(0.1));
        for k in 0..16 {
            let t = T::f(k as f64 * dt);
            let (p, yaw) = expected(k);
            assert_eq!(r.target(t), ReferencePoint::hold(p, yaw), "target at tick {k}");
            assert_eq!(r.next(t, T::f(dt)), shadow.step(p, yaw, T::f(dt)), "next at tick {k}");
        }
    }
    // time going backwards (a restart without `start`): the cursor follows
    let shaper = *r.shaper();
    let mut shadow = shaper;
    for k in (0..16).rev() {
        let (p, yaw) = expected(k);
        assert_eq!(r.next(T::f(k as f64 * dt), T::f(dt)), shadow.step(p, yaw, T::f(dt)), "backwards, tick {k}");
    }
}

fn waypoints_switch_at_the_right_ticks<T: Float>() {
    let list = [wp::<T>(0.5, 1.0, 0.0), wp(1.0, 2.0, 0.5), wp(2.0, 3.0, -0.5)];
    check_waypoint_switching(Waypoints::new(list, Shaping::default()).unwrap());
    check_waypoint_switching(Waypoints::new(&list[..], Shaping::default()).unwrap());
    check_waypoint_switching(Waypoints::new(list.to_vec(), Shaping::default()).unwrap());
    // a waypoint at t = 0 is in force from the first tick
    let mut r = Waypoints::new([wp::<T>(0.0, 5.0, 0.0)], Shaping::default()).unwrap();
    r.start(Vector3::zeros(), T::zero());
    assert_eq!(r.target(T::zero()).position, v3::<T>(5.0, 0.0, 1.0));
    assert!(r.next(T::zero(), T::f(0.01)).acceleration.x > T::zero());
}
for_both_floats!(waypoints_switch_at_the_right_ticks);

fn waypoint_validation<T: Float>() {
    let s = Shaping::<T>::default();
    let empty: [Waypoint<T>; 0] = [];
    assert_eq!(invalid(Waypoints::new(empty, s)), ("reference.waypoints", 0.0, "at least one waypoint"));
    let (name, value, req) = invalid(Waypoints::new([wp::<T>(1.0, 0.0, 0.0), wp(0.5, 0.0, 0.0)], s));
    assert_eq!((name, value, req), ("reference.waypoints.time", 0.5, "strictly increasing"));
    assert_eq!(invalid(Waypoints::new([wp::<T>(1.0, 0.0, 0.0), wp(1.0, 0.0, 0.0)], s)).2, "strictly increasing");
    assert_eq!(invalid(Waypoints::new([wp::<T>(-1.0, 0.0, 0.0)], s)).0, "reference.waypoints.time");
    assert_eq!(invalid(Waypoints::new([wp::<T>(f64::NAN, 0.0, 0.0)], s)).0, "reference.waypoints.time");
    assert_eq!(invalid(Waypoints::new([wp::<T>(f64::INFINITY, 0.0, 0.0)], s)).0, "reference.waypoints.time");
    assert_eq!(invalid(Waypoints::new([wp::<T>(0.0, f64::INFINITY, 0.0)], s)).0, "reference.waypoints.position");
    assert_eq!(invalid(Waypoints::new([wp::<T>(0.0, 0.0, f64::NAN)], s)).0, "reference.waypoints.yaw");
    let bad = Shaping { max_accel: T::zero(), ..s };
    assert_eq!(invalid(Waypoints::new([wp::<T>(0.0, 0.0, 0.0)], bad)).0, "reference.shaping.max_accel");
}
for_both_floats!(waypoint_validation);

fn sample<T: Float>(time: f64, k: f64) -> Sample<T> {
    Sample {
        time: T::f(time),
        position: v3(k, 2.0 * k, -k),
        velocity: v3(-k, 0.5 * k, 3.0),
        acceleration: v3(0.25 * k, -k, k),
        yaw: T::f(0.1 * k),
    }
}

fn samples_interpolate_and_hold<T: Float>() {
    let list = [sample::<T>(0.0, 1.0), sample(1.0, 3.0), sample(3.0, -2.0)];
    let mut r = Samples::new(list.to_vec()).unwrap();
    // exact at the knots
    for (i, s) in list.iter().enumerate() {
        let got = r.target(s.time);
        assert_eq!(
            (got.position, got.velocity, got.acceleration, got.yaw),
            (s.position, s.velocity, s.acceleration, s.yaw),
            "knot {i}"
        );
    }
    // midpoints, and the yaw slope
    let tol = 8.0 * T::EPS;
    for (t, a, b, span) in [(0.5, 1.0, 3.0, 1.0), (2.0, 3.0, -2.0, 2.0)] {
        let got = r.target(T::f(t));
        let mid = sample::<T>(t, f64::midpoint(a, b));
        assert!(dist(&got.position, &mid.position) < tol, "t = {t}");
        assert!(dist(&got.velocity, &mid.velocity) < tol, "t = {t}");
        assert!(dist(&got.acceleration, &mid.acceleration) < tol, "t = {t}");
        assert!((got.yaw - mid.yaw).to().abs() < tol, "t = {t}");
        assert!((got.yaw_rate.to() - 0.1 * (b - a) / span).abs() < tol, "t = {t}");
        assert_eq!(got.yaw_accel, T::zero());
    }
    // before the first sample: the first sample; after the last: hold at rest
    let before = r.target(T::f(-1.0));
    assert_eq!((before.position, before.velocity, before.yaw), (list[0].position, list[0].velocity, list[0].yaw));
    assert_eq!(before.yaw_rate, T::zero());
    for t in [3.001, 10.0, 1e6] {
        assert_eq!(r.target(T::f(t)), ReferencePoint::hold(list[2].position, list[2].yaw));
    }
    // next (cursor) = target (search), forwards, backwards, after a restart
    let ticks: Vec<f64> = (-4..=40).map(|k| f64::from(k) * 0.1).collect();
    for _restart in 0..2 {
        r.start(Vector3::zeros(), T::zero());
        for &t in ticks.iter().chain(ticks.iter().rev()) {
            assert_eq!(r.next(T::f(t), T::f(0.1)), r.target(T::f(t)), "t = {t}");
        }
    }
}
for_both_floats!(samples_interpolate_and_hold);

fn sample_validation_names_the_field<T: Float>() {
    type Set<T> = fn(&mut Sample<T>, T);
    let good = sample::<T>(0.0, 1.0);
    assert_eq!(invalid(Samples::new([good])), ("reference.samples", 1.0, "at least two samples"));
    let (name, value, req) = invalid(Samples::new([sample::<T>(0.0, 1.0), sample(2.0, 1.0), sample(1.5, 1.0)]));
    assert_eq!((name, value, req), ("reference.samples.time", 1.5, "strictly increasing"));
    assert_eq!(invalid(Samples::new([good, good])).1, 0.0);
    let fields: [(&str, Set<T>); 5] = [
        ("reference.samples.time", |s, v| s.time = v),
        ("reference.samples.position", |s, v| s.position.y = v),
        ("reference.samples.velocity", |s, v| s.velocity.z = v),
        ("reference.samples.acceleration", |s, v| s.acceleration.x = v),
        ("reference.samples.yaw", |s, v| s.yaw = v),
    ];
    for (name, set) in fields {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut s = sample::<T>(5.0, 1.0);
            set(&mut s, T::f(bad));
            let (got, value, req) = invalid(Samples::new([good, s]));
            assert_eq!((got, req), (name, "finite"), "{name} = {bad}");
            assert!(value.is_nan() || value == bad);
        }
    }
}
for_both_floats!(sample_validation_names_the_field);

fn any_reference_delegates<T: Float>() {
    let s = Shaping::<T>::default();
    let references: [AnyReference<T>; 5] = [
        ShapedSetpoint::new(v3(1.0, 2.0, 3.0), T::f(0.5), s).unwrap().into(),
        Waypoints::new(vec![wp::<T>(0.5, 1.0, 0.0), wp(1.0, 2.0, 0.5)], s).unwrap().into(),
        Circle::new(v3(0.0, 0.0, 1.0), T::f(2.0), T::f(0.5), T::f(0.1)).unwrap().into(),
        Lissajous::figure8(T::f(1.0), T::f(0.5), T::f(1.0)).unwrap().into(),
        Samples::new(vec![sample::<T>(0.0, 1.0), sample(1.0, 3.0)]).unwrap().into(),
    ];
    let dt = T::f(0.05);
    for any in references {
        let mut any2 = any.clone();
        let (start, yaw) = (v3::<T>(-1.0, 0.5, 0.2), T::f(0.3));
        any2.start(start, yaw);
        let mut direct = any.clone();
        let step = |d: &mut AnyReference<T>, t: T| -> ReferencePoint<T> {
            // the same calls on the inner value
            match d {
                AnyReference::Hold(r) => r.next(t, dt),
                AnyReference::Setpoint(r) => r.next(t, dt),
                AnyReference::Waypoints(r) => r.next(t, dt),
                AnyReference::Circle(r) => r.next(t, dt),
                AnyReference::Lissajous(r) => r.next(t, dt),
                AnyReference::Samples(r) => r.next(t, dt),
            }
        };
        match &mut direct {
            AnyReference::Hold(r) => r.start(start, yaw),
            AnyReference::Setpoint(r) => r.start(start, yaw),
            AnyReference::Waypoints(r) => r.start(start, yaw),
            AnyReference::Circle(r) => r.start(start, yaw),
            AnyReference::Lissajous(r) => r.start(start, yaw),
            AnyReference::Samples(r) => r.start(start, yaw),
        }
        for k in 0..60 {
            let t = T::f(f64::from(k) * 0.05);
            let got = any2.next(t, dt);
            assert_eq!(got, step(&mut direct, t), "{any:?} tick {k}");
            assert!(got.is_finite());
            let target = match &direct {
                AnyReference::Hold(r) => r.target(t),
                AnyReference::Setpoint(r) => r.target(t),
                AnyReference::Waypoints(r) => r.target(t),
                AnyReference::Circle(r) => r.target(t),
                AnyReference::Lissajous(r) => r.target(t),
                AnyReference::Samples(r) => r.target(t),
            };
            assert_eq!(any2.target(t), target);
        }
        assert_eq!(any2, direct);
    }
    // the shaped ones really start at the vehicle
    let mut r: AnyReference<T> = ShapedSetpoint::new(v3(1.0, 2.0, 3.0), T::zero(), s).unwrap().into();
    r.start(v3(-1.0, 0.5, 0.2), T::f(0.3));
    let first = r.next(T::zero(), dt);
    assert_eq!((first.position, first.velocity, first.yaw), (v3(-1.0, 0.5, 0.2), Vector3::zeros(), T::f(0.3)));
}
for_both_floats!(any_reference_delegates);

#[test]
fn configuration_round_trips_through_serde() {
    let s: Shaping<f64> = serde_json::from_str(r#"{"max_accel": 1.5}"#).unwrap();
    assert_eq!(s, Shaping { max_accel: 1.5, ..Shaping::default() });
    assert!(serde_json::from_str::<Shaping<f64>>(r#"{"max_acel": 1.5}"#).is_err());
    let c = Circle::new(Vector3::new(1.0, 2.0, 3.0), 1.5, -0.5, 0.2).unwrap();
    assert_eq!(serde_json::from_str::<Circle<f64>>(&serde_json::to_string(&c).unwrap()).unwrap(), c);
    let l = Lissajous::<f32>::figure8(2.0, 0.5, 1.0).unwrap();
    assert_eq!(serde_json::from_str::<Lissajous<f32>>(&serde_json::to_string(&l).unwrap()).unwrap(), l);
    let w = vec![wp::<f64>(0.0, 1.0, 0.5), wp(2.0, 3.0, -0.5)];
    assert_eq!(serde_json::from_str::<Vec<Waypoint<f64>>>(&serde_json::to_string(&w).unwrap()).unwrap(), w);
    let smp = vec![sample::<f64>(0.0, 1.0), sample(1.0, 2.0)];
    assert_eq!(serde_json::from_str::<Vec<Sample<f64>>>(&serde_json::to_string(&smp).unwrap()).unwrap(), smp);
}

/// The limits of MODEL.md §6.4 on every shaped point: horizontal speed ≤ 5
/// m/s, vertical ≤ 3 m/s, horizontal and vertical acceleration ≤ 3 m/s²;
/// and, tick to tick, no jump: |Δp| ≤ |v| dt, |Δv| ≤ |a| dt.
fn assert_within_limits<T: Float>(pts: &[ReferencePoint<T>], dt: f64, what: &str) {
    let slack = 1.0 + 1e2 * T::EPS;
    let horizontal = |v: &Vector3<T>| v.x.to().hypot(v.y.to());
    for (k, p) in pts.iter().enumerate() {
        assert!(horizontal(&p.velocity) <= 5.0 * slack, "{what}, tick {k}: horizontal speed {}", p.velocity);
        assert!(p.velocity.z.to().abs() <= 3.0 * slack, "{what}, tick {k}: vertical speed {}", p.velocity);
        assert!(horizontal(&p.acceleration) <= 3.0 * slack, "{what}, tick {k}: {}", p.acceleration);
        assert!(p.acceleration.z.to().abs() <= 3.0 * slack, "{what}, tick {k}: {}", p.acceleration);
    }
    for (k, w) in pts.windows(2).enumerate() {
        let jump = dist(&w[1].position, &w[0].position);
        let speed = 5f64.hypot(3.0);
        assert!(jump <= speed * dt * slack + 1e2 * T::EPS, "{what}, tick {k}: the position jumps by {jump}");
        let kick = dist(&w[1].velocity, &w[0].velocity);
        assert!(kick <= 3f64.hypot(3.0) * dt * slack + 1e2 * T::EPS, "{what}, tick {k}: the velocity jumps by {kick}");
    }
}

/// Diagonal 3-D steps, large (the limits bind) and small (they do not).
/// With ζ = 1 and the start at rest, the horizontal acceleration
/// ωn²(p_t − p) − 2ωn v stays along p_t − p_0 and the limits scale it as a
/// vector, so the horizontal path is the straight segment; no coordinate
/// passes its target (critically damped, decelerating under the same
/// limits); and unlimited, each axis is the critically damped response
/// p_t − (p_t − p_0)(1 + ωn t) e^(−ωn t), to O(ωn dt) of the step.
fn shaped_diagonal_steps<T: Float>() {
    let dt = 1e-3;
    let from = v3::<T>(1.0, -1.0, 0.5);
    for to in [v3::<T>(7.0, 7.0, 4.0), v3(-3.0, 5.0, -2.0), v3(9.0, 1.0, 0.6), v3(1.03, -0.96, 0.54)] {
        let pts = run_step(Shaping::default(), from, to, dt, 20.0);
        let what = format!("step to {to:?}");
        assert_within_limits(&pts, dt, &what);
        let d = to - from;
        for (k, p) in pts.iter().enumerate() {
            let q = p.position - from;
            let cross = q.x.to() * d.y.to() - q.y.to() * d.x.to();
            let scale = d.norm().to() * (1.0 + from.norm().to() + to.norm().to());
            assert!(cross.abs() <= 64.0 * T::EPS * scale, "{what}, tick {k}: off the line by {cross}");
            for i in 0..3 {
                let (lo, hi) = (from[i].to().min(to[i].to()), from[i].to().max(to[i].to()));
                let x = p.position[i].to();
                assert!(x >= lo - 1e-9 && x <= hi + 1e-9, "{what}, tick {k}: axis {i} at {x}, outside [{lo}, {hi}]");
            }
        }
        let last = pts.last().unwrap();
        assert!(dist(&last.position, &to) < 1e-3 && last.velocity.norm().to() < 1e-3, "{what}: ends at {last:?}");
    }
    // Unlimited: 5 cm diagonal, peak acceleration ωn²|Δ| = 0.2 m/s².
    let to = v3::<T>(1.03, -0.96, 0.54);
    let pts = run_step(Shaping::default(), from, to, dt, 5.0);
    let w = 2.0;
    for (k, p) in pts.iter().enumerate() {
        let t = k as f64 * dt;
        let left = (1.0 + w * t) * (-w * t).exp();
        for i in 0..3 {
            let step = (to[i] - from[i]).to();
            let expected = to[i].to() - step * left;
            let err = (p.position[i].to() - expected).abs();
            assert!(err <= 2.0 * w * dt * step.abs() + 1e2 * T::EPS, "tick {k}, axis {i}: {err}");
        }
    }
}
for_both_floats!(shaped_diagonal_steps);

/// A set-point changed in flight: the filter continues from where it is,
/// so the shaped reference is exactly a bare `Shaper` fed the first target
/// and then the second, with no jump at the switch, within the limits
/// throughout, and at rest on the new target in the end; `target` gives
/// the new set-point from the switch on.
fn shaped_retargets_in_flight<T: Float>() {
    let dt = 1e-3;
    let (start, first) = (v3::<T>(0.0, 0.0, 1.0), v3::<T>(10.0, 0.0, 1.0));
    for (switch, second) in [(2.0, v3::<T>(-3.0, 4.0, 2.0)), (1.0, v3(10.0, 6.0, -1.0)), (2.5, v3(4.0, 0.0, 1.0))] {
        let mut r = ShapedSetpoint::new(first, T::zero(), Shaping::default()).unwrap();
        r.start(start, T::zero());
        let mut bare = Shaper::new(Shaping::<T>::default()).unwrap();
        bare.reset(start, T::zero());
        let mut pts = Vec::new();
        let switch_tick = (switch / dt) as usize;
        for k in 0..=25_000 {
            if k == switch_tick {
                r.set_target(second, T::f(0.3)).unwrap();
                assert!(
                    r.shaper().velocity().norm().to() > 1.0,
                    "switch at {switch}: speed {}",
                    r.shaper().velocity().norm()
                );
            }
            let (target, yaw) = if k < switch_tick { (first, 0.0) } else { (second, 0.3) };
            let p = r.next(T::f(k as f64 * dt), T::f(dt));
            assert_eq!(p, bare.step(target, T::f(yaw), T::f(dt)), "tick {k}");
            assert_eq!(r.target(T::f(k as f64 * dt)).position, target);
            pts.push(p);
        }
        let what = format!("switch at {switch} s to {second:?}");
        assert_within_limits(&pts, dt, &what);
        let last = pts.last().unwrap();
        assert!(dist(&last.position, &second) < 1e-3 && last.velocity.norm().to() < 1e-3, "{what}: {last:?}");
        assert!((last.yaw.to() - 0.3).abs() < 1e-3);
    }
}
for_both_floats!(shaped_retargets_in_flight);
