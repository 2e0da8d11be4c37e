//! Each function below is one step of the control path for a concrete
//! scalar; `#[no_panic]` fails the link if the optimised code can panic.

use no_panic::no_panic;
use safb_core::{
    AdaptiveBackstepping, ClosedLoop, Command, Controller, Error, Input, Quadrotor, Saturation, Scenario,
    ShapedSetpoint, State, Tick, Tracking, TrackingCommand,
};

/// The tracking law on a shaped set-point, as an autopilot holds it.
type TrackingLoop<T> = ClosedLoop<T, Tracking<T, ShapedSetpoint<T>>>;

macro_rules! checked_tracking {
    ($t:ty, $tick:ident, $command:ident, $adapt:ident) => {
        #[no_panic]
        #[inline(never)]
        fn $tick(sim: &mut TrackingLoop<$t>) -> Result<Tick<$t, [$t; 13]>, Error> {
            sim.tick()
        }
        #[no_panic]
        #[inline(never)]
        fn $command(
            ctrl: &mut Tracking<$t, ShapedSetpoint<$t>>,
            t: $t,
            x: &State<$t>,
            omega_r: $t,
        ) -> Result<TrackingCommand<$t>, Error> {
            ctrl.command(t, x, omega_r)
        }
        #[no_panic]
        #[inline(never)]
        fn $adapt(
            ctrl: &mut Tracking<$t, ShapedSetpoint<$t>>,
            cmd: &TrackingCommand<$t>,
            applied: &Input<$t>,
            saturation: &Saturation,
        ) -> Result<(), Error> {
            ctrl.adapt(cmd, applied, saturation)
        }
    };
}

checked_tracking!(f32, tracking_tick_f32, tracking_command_f32, tracking_adapt_f32);
checked_tracking!(f64, tracking_tick_f64, tracking_command_f64, tracking_adapt_f64);

macro_rules! checked {
    ($t:ty, $tick:ident, $command:ident, $adapt:ident, $step:ident, $actuate:ident) => {
        #[no_panic]
        #[inline(never)]
        fn $tick(sim: &mut ClosedLoop<$t>) -> Result<Tick<$t>, Error> {
            sim.tick()
        }
        #[no_panic]
        #[inline(never)]
        fn $command(ctrl: &AdaptiveBackstepping<$t>, x: &State<$t>, omega_r: $t) -> Result<Command<$t>, Error> {
            ctrl.command(x, omega_r)
        }
        #[no_panic]
        #[inline(never)]
        fn $adapt(ctrl: &mut AdaptiveBackstepping<$t>, cmd: &Command<$t>, applied: &Input<$t>) -> Result<(), Error> {
            ctrl.adapt(cmd, applied)
        }
        #[no_panic]
        #[inline(never)]
        fn $step(quad: &Quadrotor<$t>, x: &State<$t>, u: &Input<$t>, omega_r: $t, dt: $t) -> State<$t> {
            quad.step(x, u, omega_r, dt)
        }
        #[no_panic]
        #[inline(never)]
        fn $actuate(quad: &Quadrotor<$t>, u: &Input<$t>) -> safb_core::Actuation<$t> {
            quad.actuate(u)
        }
    };
}

checked!(f32, tick_f32, command_f32, adapt_f32, step_f32, actuate_f32);

/// safb's own trigonometry: f64 everywhere, f32 in `no_std` builds.
#[no_panic]
#[inline(never)]
fn sin_cos_f32(x: f32) -> (f32, f32) {
    safb_core::trig::sin_cos_f32(x)
}

#[no_panic]
#[inline(never)]
fn sin_cos_f64(x: f64) -> (f64, f64) {
    safb_core::trig::sin_cos_f64(x)
}
checked!(f64, tick_f64, command_f64, adapt_f64, step_f64, actuate_f64);

fn main() -> Result<(), Error> {
    macro_rules! exercise {
        ($t:ty, $tick:ident, $command:ident, $adapt:ident, $step:ident, $actuate:ident) => {{
            let scenario = Scenario::<$t>::paper(std::hint::black_box(2))
                .ok_or(Error::NonFiniteCommand { channel: safb_core::Channel::Roll })?;
            let mut sim = scenario.closed_loop()?;
            let mut ctrl = *sim.controller();
            let quad = *sim.plant();
            let x = *sim.state();
            let cmd = $command(&ctrl, &x, 0.0)?;
            let applied = $actuate(&quad, &cmd.input);
            $adapt(&mut ctrl, &cmd, &applied.input)?;
            let next = $step(&quad, &x, &applied.input, applied.omega_r, scenario.dt);
            for _ in 0..1000 {
                $tick(&mut sim)?;
            }
            println!(
                "{}: after 1 s φ = {:.6} rad (one manual step: {:.6})",
                stringify!($t),
                sim.state().attitude.x,
                next.attitude.x
            );
        }};
    }
    exercise!(f32, tick_f32, command_f32, adapt_f32, step_f32, actuate_f32);
    exercise!(f64, tick_f64, command_f64, adapt_f64, step_f64, actuate_f64);
    macro_rules! exercise_tracking {
        ($t:ty, $tick:ident, $command:ident, $adapt:ident) => {{
            let nominal = safb_core::Params::<$t>::paper().with_thrust_to_weight(2.0);
            let quad = Quadrotor::new(nominal)?;
            let target = ShapedSetpoint::new(nalgebra::Vector3::new(2.0, 0.0, 3.0), 0.0, Default::default())?;
            let mut ctrl = Tracking::new(nominal, Default::default(), target, 1e-3)?;
            let mut x = State::zeros();
            x.position.z = std::hint::black_box(1.0);
            let cmd = $command(&mut ctrl, 0.0, &x, 0.0)?;
            let applied = quad.actuate(&cmd.input);
            $adapt(&mut ctrl, &cmd, &applied.input, &Saturation::NONE)?;
            let mut sim = ClosedLoop::new(quad, ctrl, x)?;
            for _ in 0..3000 {
                $tick(&mut sim)?;
            }
            println!("{} tracking law: after 3 s at {:.4?}", stringify!($t), sim.state().position);
        }};
    }
    exercise_tracking!(f32, tracking_tick_f32, tracking_command_f32, tracking_adapt_f32);
    exercise_tracking!(f64, tracking_tick_f64, tracking_command_f64, tracking_adapt_f64);
    let (s, c) = sin_cos_f32(std::hint::black_box(1e6));
    println!("sin_cos_f32(1e6) = ({s:.6}, {c:.6})");
    let (s, c) = sin_cos_f64(std::hint::black_box(1e9));
    println!("sin_cos_f64(1e9) = ({s:.12}, {c:.12})");
    println!("no panic path in tick, command, adapt, step, actuate, sin_cos_f32, sin_cos_f64 and the tracking law's tick, command and adapt, for f32 and f64");
    Ok(())
}
