//! Temporary: the §8 scenarios for the tracking law, printed.
#![allow(clippy::unwrap_used)] // a temporary probe
use nalgebra::Vector3;
use safb_core::*;

fn run<R: Reference<f64> + Clone>(
    name: &str,
    plant: Params<f64>,
    r: R,
    secs: f64,
    dist: Disturbance<f64>,
    noise: NoiseLevels<f64>,
) {
    let nominal = Params::<f64>::paper();
    let quad = Quadrotor::new(plant).unwrap();
    let mut g = TrackingGains::default();
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("LP") {
        g.feedback_cutoff = v;
    }
    if let Some(v) = env("CF") {
        g.command_filter_omega = v;
    }
    if let Some(v) = env("HC1") {
        g.horizontal.c1 = v;
    }
    if let Some(v) = env("HC2") {
        g.horizontal.c2 = v;
    }
    if let Some(v) = env("HKI") {
        g.horizontal.k_i = v;
    }
    let ctrl = Tracking::new(nominal, g, r, 1e-3).unwrap();
    let mut x0 = State::zeros();
    x0.position.z = 1.0;
    let mut sim = ClosedLoop::new(quad, ctrl, x0).unwrap().with_disturbance(dist).unwrap().with_noise(noise).unwrap();
    let n = (secs * 1000.0) as usize;
    let (mut sq, mut maxe, mut sq10, mut n10) = (0.0, 0.0f64, 0.0, 0);
    let mut lastz = 0.0;
    let mut lastx = 0.0;
    let mut nl = 0;
    let mut maxx = f64::MIN;
    let mut maxz = f64::MIN;
    let mut minz = f64::MAX;
    let mut tilt = 0.0f64;
    let mut settle = 0.0;
    let mut clipped = 0;
    let mut bound = false;
    let mut exc = 0.0f64;
    let truth0 = Tracking::<f64, Hold<f64>>::new(
        nominal,
        TrackingGains::default(),
        Hold::new(Vector3::zeros(), 0.0).unwrap(),
        1e-3,
    )
    .unwrap()
    .estimates();
    for k in 0..n {
        let row = sim.tick().unwrap();
        let t = row.time;
        let e = row.state.position - row.reference.unwrap();
        let en = e.norm();
        sq += en * en;
        maxe = maxe.max(en);
        if t >= 10.0 {
            sq10 += en * en;
            n10 += 1;
        }
        if t >= secs - 10.0 {
            lastz += e.z;
            lastx += e.x;
            nl += 1;
        }
        maxx = maxx.max(row.state.position.x);
        maxz = maxz.max(row.state.position.z);
        minz = minz.min(row.state.position.z);
        let a = row.state.attitude;
        tilt = tilt.max((a.x.cos() * a.y.cos()).acos());
        if en > 0.05 {
            settle = t;
        }
        if row.saturated {
            clipped += 1;
        }
        let d = sim.controller().diagnostics();
        bound |= d.on_bound();
        for (i, (&v, &t0)) in row.estimates.iter().zip(truth0.iter()).enumerate().take(10) {
            if t0 != 0.0 {
                exc = exc.max((v / t0 - 1.0).abs());
            }
            let _ = i;
        }
        let _ = k;
    }
    let f = sim.state();
    println!("{name}: rms {:.2} cm max {:.2} cm rms>10 {:.2} cm | mean last z {:.4} cm x {:.4} cm | maxx {:.3} maxz {:.3} minz {:.3} tilt {:.1}° settle5cm {:.2}s clipped {} | exc {:.3} bound {} | final {:?}",
        100.0 * (sq / n as f64).sqrt(), 100.0 * maxe, 100.0 * (sq10 / n10.max(1) as f64).sqrt(), 100.0 * lastz / nl.max(1) as f64, 100.0 * lastx / nl.max(1) as f64,
        maxx, maxz, minz, tilt.to_degrees(), settle, clipped, exc, bound, f.position);
    println!("   est {:?}", sim.controller().estimates().map(|v| (v * 1e4).round() / 1e4));
}

fn main() {
    let nominal = Params::<f64>::paper().with_thrust_to_weight(2.0);
    let heavy = Params { mass: 1.3 * nominal.mass, ..nominal };
    let sp = |p: [f64; 3]| ShapedSetpoint::new(Vector3::from(p), 0.0, Shaping::default()).unwrap();
    let none = Disturbance::default();
    let quiet = NoiseLevels::default();
    let which: Vec<String> = std::env::args().skip(1).collect();
    let want = |s: &str| which.is_empty() || which.iter().any(|w| w == s);
    if want("S1") {
        run("S1", heavy, sp([0.0, 0.0, 1.0]), 20.0, none, quiet);
    }
    if want("S2") {
        run("S2", nominal, Lissajous::figure8(1.0, 1.0 / 2f64.sqrt(), 1.0).unwrap(), 30.0, none, quiet);
    }
    if want("S3") {
        run("S3", nominal, sp([2.0, 0.0, 3.0]), 15.0, none, quiet);
    }
    if want("S3b") {
        run("S3b", nominal, sp([10.0, 10.0, 1.0]), 15.0, none, quiet);
    }
    let wind =
        Disturbance { force: Vector3::new(0.3, 0.0, 0.0), torque: Vector3::new(0.005, 0.0, 0.0), ..Default::default() };
    if want("S4") {
        run("S4", nominal, sp([0.0, 0.0, 1.0]), 60.0, wind, quiet);
    }
    let noise = NoiseLevels { angle: 0.5f64.to_radians(), rate: 0.05, position: 0.01, velocity: 0.05, seed: 5 };
    if want("S5") {
        run("S5", nominal, sp([0.0, 0.0, 1.0]), 600.0, none, noise);
    }
}
