//! The environments of `safb_core::env` against their documented formulas:
//! the reward term by term on hand-built states, each termination cause on
//! a state built to cause it, truncation at the step limit, a crash costing
//! exactly its penalty, the randomisation's ranges and means over 10⁴
//! episodes, the seed of the next episode, the vector env's auto-reset and
//! every action mode's mapping. (The environments are f64 only.)

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]
// The observation is float32: the nearest f32 of each f64 value.
#![allow(clippy::cast_possible_truncation)]

use nalgebra::{Vector3, Vector4};
use safb_core::env::{
    ActionMap, ActionMode, Env, EnvConfig, EpisodeStatus, Randomize, RewardWeights, VecEnv, DEFAULT_THRUST_TO_WEIGHT,
    MAX_OBS_DIM,
};
use safb_core::{Error, Law, NormalStream, Params, Quadrotor, ReferencePoint, Scenario, State, MIN_COS_TILT};

/// The default scenario hovering at (0, 0, 1) m, `ticks` ticks of 1 ms.
fn hover(ticks: u32) -> Scenario<f64> {
    let mut s = Scenario::<f64>::default();
    s.initial_state.position.z = 1.0;
    s.duration = f64::from(ticks) * 1e-3;
    s
}

fn weights() -> RewardWeights {
    RewardWeights {
        alive_bonus: 0.7,
        position_weight: 1.3,
        velocity_weight: 0.45,
        effort_weight: 0.07,
        crash_penalty: 37.0,
    }
}

fn at(p: [f64; 3], v: [f64; 3]) -> State<f64> {
    let mut x = State::zeros();
    x.position = Vector3::from(p);
    x.velocity = Vector3::from(v);
    x
}

fn target(p: [f64; 3], v: [f64; 3]) -> ReferencePoint<f64> {
    let mut t = ReferencePoint::hold(Vector3::from(p), 0.0);
    t.velocity = Vector3::from(v);
    t
}

// -- the reward -------------------------------------------------------------

#[test]
fn reward_is_the_alive_bonus_on_target_at_rest() {
    let x = at([1.0, 2.0, 3.0], [0.5, 0.0, 0.0]);
    let r = weights().reward(&x, &target([1.0, 2.0, 3.0], [0.5, 0.0, 0.0]), &[0.0; 4], false);
    assert_eq!(r, 0.7);
}

#[test]
fn reward_position_term_is_the_weighted_distance() {
    // e_p = (3, 4, 0): ‖e_p‖ = 5, either side of the target.
    for sign in [1.0, -1.0] {
        let x = at([sign * 3.0, sign * 4.0, 1.0], [0.0; 3]);
        let r = weights().reward(&x, &target([0.0, 0.0, 1.0], [0.0; 3]), &[0.0; 4], false);
        assert!((r - (0.7 - 1.3 * 5.0)).abs() < 1e-12, "{r}");
    }
}

#[test]
fn reward_velocity_term_is_the_weighted_speed_error() {
    // e_v = (0, -2, 2): ‖e_v‖ = √8.
    let x = at([0.0, 0.0, 1.0], [1.0, -1.0, 2.0]);
    let r = weights().reward(&x, &target([0.0, 0.0, 1.0], [1.0, 1.0, 0.0]), &[0.0; 4], false);
    assert!((r - (0.7 - 0.45 * 8f64.sqrt())).abs() < 1e-12, "{r}");
}

#[test]
fn reward_effort_term_is_a_quarter_of_the_squared_norm() {
    let x = at([0.0, 0.0, 1.0], [0.0; 3]);
    let a = [1.0, -0.5, 0.25, 0.0]; // ‖a‖² = 1.3125
    let r = weights().reward(&x, &target([0.0, 0.0, 1.0], [0.0; 3]), &a, false);
    assert!((r - (0.7 - 0.07 * 1.3125 / 4.0)).abs() < 1e-15, "{r}");
}

#[test]
fn reward_all_terms_together_and_the_crash() {
    let x = at([0.5, 0.0, 2.0], [0.0, 3.0, 0.0]);
    let t = target([0.5, 0.0, 1.0], [0.0, 0.0, 4.0]);
    let a = [0.5; 4];
    let free = 0.7 - 1.3 * 1.0 - 0.45 * 5.0 - 0.07 * 0.25;
    assert!((weights().reward(&x, &t, &a, false) - free).abs() < 1e-12);
    assert!((weights().reward(&x, &t, &a, true) - (free - 37.0)).abs() < 1e-12);
}

#[test]
fn a_reward_that_overflows_is_minus_the_crash_penalty() {
    let x = at([f64::MAX, -f64::MAX, 1.0], [0.0; 3]);
    assert_eq!(weights().reward(&x, &target([0.0; 3], [0.0; 3]), &[0.0; 4], false), -37.0);
}

// -- termination --------------------------------------------------------------

fn status(x: &State<f64>) -> EpisodeStatus {
    EpisodeStatus::of(x, &Vector3::new(2.0, 3.0, 4.0))
}

#[test]
fn each_termination_fires_on_its_state() {
    let inside = at([1.9, -2.9, 3.9], [0.0; 3]);
    assert_eq!(status(&inside), EpisodeStatus::Running);
    assert_eq!(status(&at([0.0, 0.0, 0.0], [0.0; 3])), EpisodeStatus::Ground); // z = 0 is the ground
    assert_eq!(status(&at([0.0, 0.0, -1.0], [0.0; 3])), EpisodeStatus::Ground);
    assert_eq!(status(&at([2.01, 0.0, 1.0], [0.0; 3])), EpisodeStatus::OutOfBounds);
    assert_eq!(status(&at([-2.01, 0.0, 1.0], [0.0; 3])), EpisodeStatus::OutOfBounds);
    assert_eq!(status(&at([0.0, 3.01, 1.0], [0.0; 3])), EpisodeStatus::OutOfBounds);
    assert_eq!(status(&at([0.0, -3.01, 1.0], [0.0; 3])), EpisodeStatus::OutOfBounds);
    assert_eq!(status(&at([0.0, 2.5, 1.0], [0.0; 3])), EpisodeStatus::Running); // by, not bx, bounds y
    assert_eq!(status(&at([0.0, 0.0, 4.01], [0.0; 3])), EpisodeStatus::OutOfBounds);
    assert_eq!(status(&at([2.0, 3.0, 4.0], [0.0; 3])), EpisodeStatus::Running); // on the faces: inside
}

#[test]
fn tilt_fires_below_the_floor_and_before_the_ground() {
    let mut x = at([0.0, 0.0, 1.0], [0.0; 3]);
    let floor = MIN_COS_TILT.acos();
    x.attitude.x = floor - 1e-6;
    assert_eq!(status(&x), EpisodeStatus::Running);
    x.attitude.x = floor + 1e-6;
    assert_eq!(status(&x), EpisodeStatus::Tilt);
    x.attitude = Vector3::new(0.0, -(floor + 1e-6), 0.0);
    assert_eq!(status(&x), EpisodeStatus::Tilt);
    x.attitude = Vector3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(status(&x), EpisodeStatus::Tilt);
    x.attitude = Vector3::new(3.0, 0.0, 0.0); // upside down on the ground: the tilt first
    x.position.z = -1.0;
    assert_eq!(status(&x), EpisodeStatus::Tilt);
}

#[test]
fn the_names_are_the_documented_ones() {
    let all = [
        EpisodeStatus::Running,
        EpisodeStatus::Tilt,
        EpisodeStatus::Ground,
        EpisodeStatus::OutOfBounds,
        EpisodeStatus::Refused,
    ];
    assert_eq!(all.map(EpisodeStatus::name), ["running", "tilt", "ground", "out_of_bounds", "refused"]);
}

/// Steps `env` with `action` until it ends; the last step and its
/// reward without the crash.
fn run_to_end(env: &mut Env, action: [f64; 4]) -> (safb_core::env::Step, f64) {
    let mut obs = [0f32; MAX_OBS_DIM];
    for _ in 0..20_000 {
        let step = env.step(&action, &mut obs).unwrap();
        if step.terminated || step.truncated {
            let a = action.map(|v| v.clamp(-1.0, 1.0));
            let free = env.config().weights.reward(env.state(), &env.target(), &a, false);
            return (step, free);
        }
    }
    panic!("the episode did not end");
}

#[test]
fn each_episode_termination_costs_exactly_its_penalty() {
    let config = EnvConfig { weights: weights(), bounds: Vector3::new(3.0, 3.0, 3.0), ..EnvConfig::default() };
    // (initial z, ż, roll, roll rate, x, ẋ), the action, the cause.
    let cases = [
        ([0.05, -2.0, 0.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], EpisodeStatus::Ground),
        ([1.0, 0.0, 1.5, 5.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], EpisodeStatus::Tilt),
        ([1.0, 0.0, 0.0, 0.0, 2.99, 5.0], [0.0; 4], EpisodeStatus::OutOfBounds),
    ];
    for ([z, vz, roll, rate, px, vx], action, cause) in cases {
        let mut s = hover(10_000);
        s.initial_state.position = Vector3::new(px, 0.0, z);
        s.initial_state.velocity = Vector3::new(vx, 0.0, vz);
        s.initial_state.attitude.x = roll;
        s.initial_state.rates.x = rate;
        let mut env = Env::new(s, config).unwrap();
        env.reset(0, &mut [0f32; MAX_OBS_DIM]).unwrap();
        let (step, free) = run_to_end(&mut env, action);
        assert!(step.terminated && !step.truncated, "{cause:?}");
        assert_eq!(env.status(), cause);
        assert!((step.reward - free + 37.0).abs() < 1e-9, "{cause:?}: {} vs {free}", step.reward);
        assert!(env.has_ended() && env.step(&action, &mut [0f32; MAX_OBS_DIM]).is_none());
    }
}

#[test]
fn a_refused_tick_ends_the_episode_and_costs_the_penalty_alone() {
    let mut s = hover(1_000);
    s.controller.law = Law::Tracking;
    s.initial_state.velocity.x = 1e308; // the law's measurement overflows
    let config = EnvConfig {
        residual: true,
        weights: weights(),
        bounds: Vector3::new(1e308, 1e308, 1e308),
        ..EnvConfig::default()
    };
    let mut env = Env::new(s, config).unwrap();
    let mut obs = [0f32; MAX_OBS_DIM];
    env.reset(0, &mut obs).unwrap();
    let step = env.step(&[0.0; 4], &mut obs).unwrap();
    assert!(step.terminated && env.status() == EpisodeStatus::Refused);
    assert_eq!(step.reward, -37.0);
    assert_eq!(env.state().velocity.x, 1e308); // nothing applied
}

// -- truncation ---------------------------------------------------------------

#[test]
fn truncation_at_the_step_limit() {
    for (ticks, frame_skip) in [(10, 1), (10, 3), (9, 3), (1, 1)] {
        let config = EnvConfig { frame_skip, ..EnvConfig::default() };
        let mut env = Env::new(hover(ticks), config).unwrap();
        let steps = env.max_episode_steps();
        assert_eq!(steps, (ticks as usize).div_ceil(frame_skip));
        let mut obs = [0f32; MAX_OBS_DIM];
        env.reset(1, &mut obs).unwrap();
        for k in 1..steps {
            let step = env.step(&[0.0; 4], &mut obs).unwrap();
            assert!(!step.truncated && !step.terminated, "step {k} of {steps}");
            assert_eq!(env.closed_loop().tick_index(), k * frame_skip);
        }
        let last = env.step(&[0.0; 4], &mut obs).unwrap();
        assert!(last.truncated && !last.terminated, "{ticks} ticks, frame skip {frame_skip}");
        assert_eq!(env.closed_loop().tick_index(), ticks as usize); // never past the duration
        assert!((env.time() - f64::from(ticks) * 1e-3).abs() < 1e-12);
        assert!(env.step(&[0.0; 4], &mut obs).is_none());
    }
}

#[test]
fn frame_skip_k_is_k_ticks_of_one() {
    let mut skip = Env::new(hover(1_000), EnvConfig { frame_skip: 4, ..EnvConfig::default() }).unwrap();
    let mut single = Env::new(hover(1_000), EnvConfig::default()).unwrap();
    let mut obs = [0f32; MAX_OBS_DIM];
    skip.reset(3, &mut obs).unwrap();
    single.reset(3, &mut obs).unwrap();
    assert_eq!(skip.step_dt(), 4.0 * single.step_dt());
    for k in 0..10 {
        let a = [0.1 * f64::from(k) - 0.5, 0.02, -0.01, 0.0];
        let r = skip.step(&a, &mut obs).unwrap();
        let mut r1 = None;
        for _ in 0..4 {
            r1 = single.step(&a, &mut obs);
        }
        assert_eq!(skip.state(), single.state());
        assert_eq!(Some(r), r1);
    }
}

// -- observation --------------------------------------------------------------

#[test]
fn the_observation_is_the_state_then_the_tracking_error() {
    let mut s = hover(1_000);
    s.initial_state.position = Vector3::new(0.25, -0.5, 1.5);
    s.initial_state.velocity = Vector3::new(0.125, 0.0, -0.25);
    s.initial_state.attitude = Vector3::new(0.1, -0.2, 0.3);
    s.reference = safb_core::ReferenceSpec::Setpoint {
        position: Some([1.0, 2.0, 3.0]),
        yaw: 0.0,
        shaping: safb_core::Shaping::default(),
    };
    let mut env = Env::new(s, EnvConfig::default()).unwrap();
    let mut obs = [f32::NAN; MAX_OBS_DIM];
    env.reset(0, &mut obs).unwrap();
    let x = env.state().to_paper_array();
    let t = env.target();
    assert_eq!(t.position, Vector3::new(1.0, 2.0, 3.0)); // the unshaped set-point
    for (o, v) in obs.iter().zip(x) {
        assert_eq!(*o, v as f32);
    }
    let e = [
        x[8] - t.position.x,
        x[10] - t.position.y,
        x[6] - t.position.z,
        x[9] - t.velocity.x,
        x[11] - t.velocity.y,
        x[7] - t.velocity.z,
    ];
    for (o, v) in obs[12..].iter().zip(e) {
        assert_eq!(*o, v as f32);
    }
    let mut short = Env::new(hover(10), EnvConfig { observe_error: false, ..EnvConfig::default() }).unwrap();
    assert_eq!(short.config().obs_dim(), 12);
    let mut obs = [f32::NAN; MAX_OBS_DIM];
    short.reset(0, &mut obs).unwrap();
    assert!(obs[..12].iter().all(|v| v.is_finite()) && obs[12..].iter().all(|v| v.is_nan()));
}

// -- action modes -------------------------------------------------------------

fn plant() -> (Params<f64>, Quadrotor<f64>) {
    let p = Params::<f64>::paper().with_thrust_to_weight(DEFAULT_THRUST_TO_WEIGHT);
    (p, Quadrotor::new(p).unwrap())
}

fn map(action: ActionMode, residual: bool) -> ActionMap {
    let config = EnvConfig { action, residual, residual_scale: 0.3, ..EnvConfig::default() };
    ActionMap::new(&config, &plant().0).unwrap()
}

fn close(a: [f64; 4], b: [f64; 4]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs()))
}

#[test]
fn thrust_mode_maps_to_u_around_half_thrust() {
    let (p, quad) = plant();
    let w2 = p.max_rotor_speed.unwrap().powi(2);
    let (b, d) = (p.thrust_factor, p.drag_factor);
    let m = map(ActionMode::Thrust, false);
    assert_eq!(m.half_range(), [2.0 * b * w2, b * w2, b * w2, 2.0 * d * w2]);
    let a = [0.5, -0.25, 1.0, -1.0];
    let u = m.input(&quad, &a).to_array();
    assert!(close(u, [2.0 * b * w2 * 1.5, -0.25 * b * w2, b * w2, -2.0 * d * w2]), "{u:?}");
    // a = 0: half the maximum thrust, hover at thrust-to-weight 2; a1 = -1: none.
    assert!((m.input(&quad, &[0.0; 4]).thrust - p.mass * p.gravity).abs() < 1e-9);
    assert_eq!(m.input(&quad, &[-1.0, 0.0, 0.0, 0.0]).thrust, 0.0);
}

#[test]
fn thrust_residual_mode_scales_the_half_ranges() {
    let (p, quad) = plant();
    let w2 = p.max_rotor_speed.unwrap().powi(2);
    let (b, d) = (p.thrust_factor, p.drag_factor);
    let a = [0.5, -0.25, 1.0, -1.0];
    let u = map(ActionMode::Thrust, true).input(&quad, &a).to_array();
    let h = [2.0 * b * w2, b * w2, b * w2, 2.0 * d * w2];
    assert!(close(u, [0.3 * h[0] * 0.5, -0.3 * h[1] * 0.25, 0.3 * h[2], -0.3 * h[3]]), "{u:?}");
    assert_eq!(map(ActionMode::Thrust, true).input(&quad, &[0.0; 4]).to_array(), [0.0; 4]);
}

#[test]
fn rotor_speed_mode_maps_to_speeds_through_the_rotor_map() {
    let (p, quad) = plant();
    let omega_max = p.max_rotor_speed.unwrap();
    let a = [-1.0, 0.0, 0.5, 1.0];
    let w = a.map(|ai| (omega_max * (1.0 + ai) / 2.0).powi(2));
    let expected = quad.rotor_output(&Vector4::from(w)).0.to_array();
    let u = map(ActionMode::RotorSpeeds, false).input(&quad, &a).to_array();
    assert!(close(u, expected), "{u:?} vs {expected:?}");
    // All at Ωmax: the maximum thrust, 4bΩmax², no moments.
    let full = map(ActionMode::RotorSpeeds, false).input(&quad, &[1.0; 4]);
    assert!((full.thrust - 4.0 * p.thrust_factor * omega_max * omega_max).abs() < 1e-9);
    assert!(full.roll_force.abs() < 1e-9 && full.pitch_force.abs() < 1e-9 && full.yaw_moment.abs() < 1e-12);
}

#[test]
fn rotor_speed_residual_mode_is_a_change_of_squared_speeds() {
    let (p, quad) = plant();
    let omega_max = p.max_rotor_speed.unwrap();
    let a = [0.5, -0.25, 1.0, -1.0];
    let dw = a.map(|ai| 0.3 * omega_max * omega_max / 2.0 * ai);
    let expected = quad.rotor_output(&Vector4::from(dw)).0.to_array();
    let u = map(ActionMode::RotorSpeeds, true).input(&quad, &a).to_array();
    assert!(close(u, expected), "{u:?} vs {expected:?}");
}

#[test]
fn actions_are_clipped_to_the_box() {
    for action in [ActionMode::Thrust, ActionMode::RotorSpeeds] {
        let config = EnvConfig { action, ..EnvConfig::default() };
        let (mut a, mut b) = (Env::new(hover(100), config).unwrap(), Env::new(hover(100), config).unwrap());
        let mut obs = [0f32; MAX_OBS_DIM];
        a.reset(0, &mut obs).unwrap();
        b.reset(0, &mut obs).unwrap();
        let ra = a.step(&[3.0, -7.0, 1.5, -1.0], &mut obs).unwrap();
        let rb = b.step(&[1.0, -1.0, 1.0, -1.0], &mut obs).unwrap();
        assert_eq!(a.state(), b.state());
        assert_eq!(ra, rb); // the effort of the clipped action
    }
}

#[test]
fn residual_zero_action_flies_the_plain_law() {
    let mut s = hover(300);
    s.controller.law = Law::Tracking;
    s.initial_state.attitude.x = 0.1;
    s.params = s.params.with_thrust_to_weight(DEFAULT_THRUST_TO_WEIGHT);
    let mut plain = s.simulation().unwrap();
    let mut env = Env::new(s, EnvConfig { residual: true, ..EnvConfig::default() }).unwrap();
    let mut obs = [0f32; MAX_OBS_DIM];
    env.reset(0, &mut obs).unwrap();
    for _ in 0..300 {
        plain.tick().unwrap();
        env.step(&[0.0; 4], &mut obs).unwrap();
        assert_eq!(env.state(), plain.state());
    }
}

// -- randomisation --------------------------------------------------------------

/// Mean and standard deviation.
fn moments(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt())
}

/// Draws uniform on [centre − h, centre + h]: in range, mean within 4σ of
/// the centre, standard deviation h/√3 within 5 % (a uniform's sample
/// standard deviation has relative standard error √((κ − 1)/4n) = √(0.2/n),
/// κ = 1.8 its kurtosis: at n = 10⁴ draws 5 % is 11 of them).
fn assert_uniform(name: &str, draws: &[f64], centre: f64, h: f64) {
    let n = draws.len() as f64;
    assert!(draws.iter().all(|x| (x - centre).abs() <= h * (1.0 + 1e-12)), "{name}: out of range");
    let (mean, sd) = moments(draws);
    assert!((mean - centre).abs() < 4.0 * h / (3.0 * n).sqrt(), "{name}: mean {mean} vs {centre}");
    assert!((sd / (h / 3f64.sqrt()) - 1.0).abs() < 0.05, "{name}: sd {sd}");
}

const EPISODES: u64 = 10_000;

#[test]
fn randomisation_draws_in_range_with_the_right_mean() {
    let mut base = hover(1_000);
    base.disturbance.force = Vector3::new(0.1, 0.0, -0.1);
    base.disturbance.gust = Some(safb_core::Gust { force: 0.1, ..Default::default() });
    base.noise.position = 0.01;
    let r = Randomize {
        mass: 0.3,
        arm_length: 0.1,
        inertia: 0.2,
        rotor_inertia: 0.4,
        thrust_factor: 0.05,
        drag_factor: 0.15,
        force: 0.2,
        torque: 0.002,
        noise: 0.5,
        attitude: 0.1,
        position: 0.4,
        velocity: 0.3,
        enabled: true,
    };
    let nominal = base.plant.params(&base.params).unwrap();
    let mut draws: Vec<Vec<f64>> = vec![Vec::new(); 19];
    let mut seeds = (Vec::new(), Vec::new());
    for seed in 0..EPISODES {
        let s = r.episode(&base, &mut NormalStream::new(seed)).unwrap();
        let p = &s.plant;
        let row = [
            p.mass.unwrap() / nominal.mass,
            p.arm_length.unwrap() / nominal.arm_length,
            p.inertia_x.unwrap() / nominal.inertia_x,
            p.inertia_y.unwrap() / nominal.inertia_y,
            p.inertia_z.unwrap() / nominal.inertia_z,
            p.rotor_inertia.unwrap() / nominal.rotor_inertia,
            p.thrust_factor.unwrap() / nominal.thrust_factor,
            p.drag_factor.unwrap() / nominal.drag_factor,
            s.disturbance.force.x - 0.1,
            s.disturbance.force.z + 0.1,
            s.disturbance.torque.y,
            s.noise.position / 0.01,
            s.initial_state.attitude.x,
            s.initial_state.attitude.z,
            s.initial_state.position.x,
            s.initial_state.position.z - 1.0,
            s.initial_state.velocity.y,
            s.initial_state.velocity.z,
            s.initial_state.position.y,
        ];
        for (d, v) in draws.iter_mut().zip(row) {
            d.push(v);
        }
        seeds.0.push(s.noise.seed);
        seeds.1.push(s.disturbance.gust.unwrap().seed);
    }
    let expect = [
        ("mass", 1.0, 0.3),
        ("arm_length", 1.0, 0.1),
        ("inertia_x", 1.0, 0.2),
        ("inertia_y", 1.0, 0.2),
        ("inertia_z", 1.0, 0.2),
        ("rotor_inertia", 1.0, 0.4),
        ("thrust_factor", 1.0, 0.05),
        ("drag_factor", 1.0, 0.15),
        ("force.x", 0.0, 0.2),
        ("force.z", 0.0, 0.2),
        ("torque.y", 0.0, 0.002),
        ("noise", 1.0, 0.5),
        ("attitude.x", 0.0, 0.1),
        ("attitude.z", 0.0, 0.1),
        ("position.x", 0.0, 0.4),
        ("position.z", 0.0, 0.4),
        ("velocity.y", 0.0, 0.3),
        ("velocity.z", 0.0, 0.3),
        ("position.y", 0.0, 0.4),
    ];
    for ((name, centre, h), d) in expect.into_iter().zip(&draws) {
        assert_uniform(name, d, centre, h);
    }
    // One draw per Ix, Iy, Iz: independent, not one scale for the three.
    assert!(draws[2].iter().zip(&draws[3]).filter(|(a, b)| a == b).count() < 10);
    // The noise's and the gust's seeds are drawn per episode.
    for s in [&mut seeds.0, &mut seeds.1] {
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), EPISODES as usize);
    }
}

#[test]
fn episodes_of_the_env_draw_in_range_with_the_right_mean() {
    let config = EnvConfig {
        randomize: Randomize { mass: 0.3, position: 0.4, enabled: true, ..Randomize::default() },
        ..EnvConfig::default()
    };
    let mut env = Env::new(hover(1_000), config).unwrap();
    let base = env.scenario();
    let m = base.plant.params(&base.params).unwrap().mass; // nominal
    let (mut masses, mut x) = (Vec::new(), Vec::new());
    let mut obs = [0f32; MAX_OBS_DIM];
    for seed in 0..EPISODES {
        env.reset(seed, &mut obs).unwrap();
        masses.push(env.plant_params().mass);
        x.push(env.state().position.x);
    }
    assert_uniform("mass", &masses, m, 0.3 * m);
    assert_uniform("x", &x, 0.0, 0.4);
}

#[test]
fn without_randomisation_the_scenario_flies_as_written() {
    let mut base = hover(1_000);
    base.noise.angle = 0.01;
    base.noise.seed = 5;
    let s = Randomize::default().episode(&base, &mut NormalStream::new(9)).unwrap();
    assert_eq!(s, base);
    // Enabled with every half-width 0: only the seeds change.
    let s = Randomize { enabled: true, ..Randomize::default() }.episode(&base, &mut NormalStream::new(9)).unwrap();
    assert_eq!((s.initial_state, s.noise.angle), (base.initial_state, base.noise.angle));
    assert_ne!(s.noise.seed, base.noise.seed);
}

#[test]
fn the_same_seed_is_the_same_episode() {
    let mut s = hover(200);
    s.controller.law = Law::Tracking;
    s.noise.angle = 0.01;
    let config = EnvConfig {
        residual: true,
        randomize: Randomize { mass: 0.2, attitude: 0.1, enabled: true, ..Randomize::default() },
        ..EnvConfig::default()
    };
    let run = |seed| {
        let mut env = Env::new(s.clone(), config).unwrap();
        let mut obs = [0f32; MAX_OBS_DIM];
        env.reset(seed, &mut obs).unwrap();
        let mut out = vec![obs];
        for k in 0..200 {
            env.step(&[0.01 * f64::from(k % 7), 0.0, 0.0, 0.0], &mut obs).unwrap();
            out.push(obs);
        }
        out
    };
    assert_eq!(run(42), run(42));
    assert_ne!(run(42)[0], run(43)[0]);
}

// -- the next episode's seed and the vector env's auto-reset -------------------

#[test]
fn the_next_episode_is_seeded_from_the_ended_ones_stream() {
    // Position randomised (three uniforms) and the noise's seed (a word): the
    // auto-reset's seed is the stream's fifth word.
    let config = EnvConfig {
        randomize: Randomize { position: 0.3, enabled: true, ..Randomize::default() },
        ..EnvConfig::default()
    };
    let mut env = Env::new(hover(2), config).unwrap();
    let mut obs = [0f32; MAX_OBS_DIM];
    env.reset(77, &mut obs).unwrap();
    while env.step(&[0.0; 4], &mut obs).is_some() {}
    env.step_or_reset(&[0.0; 4], &mut obs).unwrap();
    let mut stream = NormalStream::new(77);
    for _ in 0..4 {
        stream.next_u64();
    }
    let mut fresh = Env::new(hover(2), config).unwrap();
    fresh.reset(stream.next_u64(), &mut [0f32; MAX_OBS_DIM]).unwrap();
    assert_eq!(env.state(), fresh.state());
}

#[test]
fn vector_env_auto_resets_on_the_next_step() {
    let config = EnvConfig {
        randomize: Randomize { position: 0.2, enabled: true, ..Randomize::default() },
        ..EnvConfig::default()
    };
    let mut envs = VecEnv::new(&[hover(10)], 3, config).unwrap();
    let (n, d) = (envs.len(), envs.obs_dim());
    let mut obs = vec![0f32; n * d];
    let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    envs.reset(&[1, 2, 3], &mut obs).unwrap();
    let first: Vec<State<f64>> = envs.envs().iter().map(|e| *e.state()).collect();
    let mut a = vec![[0.0; 4]; n];
    a[1][0] = 0.5; // vehicle 1 climbs
    for k in 1..10 {
        envs.step(&a, &mut obs, &mut r, &mut te, &mut tr).unwrap();
        assert!(!tr.iter().any(|&t| t) && !te.iter().any(|&t| t), "step {k}");
    }
    envs.step(&a, &mut obs, &mut r, &mut te, &mut tr).unwrap(); // step 10: truncated
    assert_eq!((te.clone(), tr.clone()), (vec![false; 3], vec![true; 3]));
    envs.step(&[[1.0; 4]; 3], &mut obs, &mut r, &mut te, &mut tr).unwrap(); // step 11: the reset
    assert_eq!((r.clone(), te.clone(), tr.clone()), (vec![0.0; 3], vec![false; 3], vec![false; 3]));
    for (i, env) in envs.envs().iter().enumerate() {
        assert_eq!(env.time(), 0.0);
        assert!(!env.has_ended() && env.status() == EpisodeStatus::Running);
        assert_ne!(*env.state(), first[i]); // a new seed, a new draw
        let x = env.state().to_paper_array();
        assert_eq!(obs[i * d..i * d + 12], x.map(|v| v as f32)); // its first observation
    }
    envs.step(&a, &mut obs, &mut r, &mut te, &mut tr).unwrap(); // the new episode's first step
    assert!(envs.envs().iter().all(|e| (e.time() - 1e-3).abs() < 1e-15));
}

#[test]
fn vector_env_resets_only_the_vehicle_that_ended() {
    let mut envs = VecEnv::new(&[hover(10_000)], 2, EnvConfig::default()).unwrap();
    let mut obs = vec![0f32; 2 * envs.obs_dim()];
    let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
    envs.reset(&[0, 0], &mut obs).unwrap();
    let a = [[-1.0, 0.0, 0.0, 0.0], [0.0; 4]]; // vehicle 0 falls
    for _ in 0..5_000 {
        envs.step(&a, &mut obs, &mut r, &mut te, &mut tr).unwrap();
        if te[0] {
            break;
        }
    }
    assert!(te[0] && !te[1] && r[0] < -50.0);
    assert_eq!(envs.envs()[0].status(), EpisodeStatus::Ground);
    let t1 = envs.envs()[1].time();
    envs.step(&a, &mut obs, &mut r, &mut te, &mut tr).unwrap();
    assert_eq!((envs.envs()[0].time(), r[0]), (0.0, 0.0));
    assert_eq!(obs[6], 1.0);
    assert!((envs.envs()[1].time() - t1 - 1e-3).abs() < 1e-12);
}

#[test]
fn vector_env_matches_single_envs() {
    let mut s = hover(50);
    s.controller.law = Law::Tracking;
    let config = EnvConfig {
        residual: true,
        randomize: Randomize { mass: 0.2, attitude: 0.05, enabled: true, ..Randomize::default() },
        ..EnvConfig::default()
    };
    let mut envs = VecEnv::new(&[s.clone()], 3, config).unwrap();
    let mut singles: Vec<Env> = (0..3).map(|_| Env::new(s.clone(), config).unwrap()).collect();
    let d = envs.obs_dim();
    let mut obs = vec![0f32; 3 * d];
    let (mut r, mut te, mut tr) = (vec![0.0; 3], vec![false; 3], vec![false; 3]);
    envs.reset(&[5, 6, 7], &mut obs).unwrap();
    let mut one = [0f32; MAX_OBS_DIM];
    for (e, seed) in singles.iter_mut().zip([5, 6, 7]) {
        e.reset(seed, &mut one).unwrap();
    }
    for k in 0..120 {
        let a: Vec<[f64; 4]> = (0..3).map(|i| [0.01 * f64::from(k % 5) * f64::from(i), 0.0, 0.0, 0.0]).collect();
        envs.step(&a, &mut obs, &mut r, &mut te, &mut tr).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            let step = e.step_or_reset(&a[i], &mut one).unwrap();
            assert_eq!((r[i], te[i], tr[i]), (step.reward, step.terminated, step.truncated));
            assert_eq!(obs[i * d..(i + 1) * d], one[..d]);
        }
    }
}

// -- validation -----------------------------------------------------------------

fn refused(config: EnvConfig) -> &'static str {
    match Env::new(hover(10), config) {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("not refused: {other:?}"),
    }
}

#[test]
fn a_bad_option_is_refused_by_its_name() {
    let c = EnvConfig::default;
    let w = RewardWeights::default;
    let rnd = Randomize::default;
    assert_eq!(refused(EnvConfig { residual_scale: -1.0, ..c() }), "residual_scale");
    assert_eq!(refused(EnvConfig { frame_skip: 0, ..c() }), "frame_skip");
    assert_eq!(refused(EnvConfig { weights: RewardWeights { alive_bonus: f64::NAN, ..w() }, ..c() }), "alive_bonus");
    assert_eq!(refused(EnvConfig { weights: RewardWeights { crash_penalty: -1.0, ..w() }, ..c() }), "crash_penalty");
    assert_eq!(refused(EnvConfig { weights: RewardWeights { effort_weight: -1.0, ..w() }, ..c() }), "effort_weight");
    assert_eq!(refused(EnvConfig { bounds: Vector3::new(1.0, 0.0, 1.0), ..c() }), "bounds.y");
    assert_eq!(refused(EnvConfig { randomize: Randomize { mass: 1.0, ..rnd() }, ..c() }), "randomize.mass");
    assert_eq!(refused(EnvConfig { randomize: Randomize { noise: 1.5, ..rnd() }, ..c() }), "randomize.noise");
    assert_eq!(refused(EnvConfig { randomize: Randomize { force: -0.1, ..rnd() }, ..c() }), "randomize.force");
    assert!(EnvConfig { randomize: Randomize { noise: 1.0, ..rnd() }, ..c() }.validate().is_ok());
    let mut ground = hover(10);
    ground.initial_state.position.z = 0.0;
    assert!(matches!(Env::new(ground, c()), Err(Error::InvalidParameter { name: "initial_state.position.z", .. })));
    assert!(VecEnv::new(&[hover(10), hover(10)], 3, c()).is_err());
    assert!(VecEnv::new(&[], 1, c()).is_err());
}

#[test]
fn a_scenario_without_a_rotor_limit_gets_thrust_to_weight_two() {
    let env = Env::new(hover(10), EnvConfig::default()).unwrap();
    let p = env.plant_params();
    let max_thrust = 4.0 * p.thrust_factor * p.max_rotor_speed.unwrap().powi(2);
    assert!((max_thrust / (p.mass * p.gravity) - DEFAULT_THRUST_TO_WEIGHT).abs() < 1e-12);
}
