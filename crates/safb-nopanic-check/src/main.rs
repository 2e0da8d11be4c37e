//! Each function below is one step of the control path for a concrete
//! scalar; `#[no_panic]` fails the link if the optimised code can panic.

use no_panic::no_panic;
use safb_core::{
    AdaptiveBackstepping, Airframe, AttitudeKinematics, ClosedLoop, Command, Controller, Environment, Error, Input,
    Mixer, ParameterSchedule, Quadrotor, ReferencePoint, RigidBody, RigidBodyLoop, RigidBodyState, Saturation,
    Scenario, ShapedSetpoint, State, Tick, Tracking, TrackingCommand, TrackingGains, TrajectorySetpoint,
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

/// The tracking law on body rates flying a rigid body through the mixer (MODEL.md §9).
type RigidLoop<T> = RigidBodyLoop<T, Tracking<T, ShapedSetpoint<T>>>;

macro_rules! checked_rigid {
    ($t:ty, $tick:ident, $mix:ident, $step:ident) => {
        #[no_panic]
        #[inline(never)]
        fn $tick(sim: &mut RigidLoop<$t>) -> Result<Tick<$t, [$t; 13]>, Error> {
            sim.tick()
        }
        #[no_panic]
        #[inline(never)]
        fn $mix(mixer: &Mixer<$t>, wrench: &nalgebra::Vector4<$t>) -> safb_core::Mix<$t> {
            mixer.mix(wrench)
        }
        #[no_panic]
        #[inline(never)]
        fn $step(
            plant: &RigidBody<$t>,
            x: &RigidBodyState<$t>,
            speeds: &nalgebra::Vector4<$t>,
            environment: &Environment<$t>,
            dt: $t,
        ) -> RigidBodyState<$t> {
            plant.step(x, speeds, environment, dt)
        }
    };
}

checked_rigid!(f32, rigid_tick_f32, mix_f32, rigid_step_f32);
checked_rigid!(f64, rigid_tick_f64, mix_f64, rigid_step_f64);

checked_tracking!(f32, tracking_tick_f32, tracking_command_f32, tracking_adapt_f32);
checked_tracking!(f64, tracking_tick_f64, tracking_command_f64, tracking_adapt_f64);

/// The autopilot's path (examples/autopilot.rs): this tick's point, the
/// command, the outputs an inner loop reads, the adaptation, the outer loop alone.
macro_rules! checked_autopilot {
    ($t:ty, $name:ident) => {
        #[no_panic]
        #[inline(never)]
        fn $name(
            ctrl: &mut Tracking<$t, TrajectorySetpoint<$t>>,
            t: $t,
            x: &State<$t>,
            point: &ReferencePoint<$t>,
        ) -> Result<(nalgebra::Vector4<$t>, nalgebra::UnitQuaternion<$t>, [nalgebra::Vector3<$t>; 3]), Error> {
            ctrl.reference_mut().set(*point)?;
            let cmd = ctrl.command_to(t, x, 0.0, point)?;
            ctrl.adapt(&cmd, &cmd.input, &Saturation::NONE)?;
            ctrl.adapt_outer_loop(&cmd, cmd.collective_thrust(), &Saturation::NONE)?;
            let rates = [cmd.attitude_setpoint(), cmd.body_rate_setpoint(), cmd.body_acceleration_setpoint()];
            Ok((cmd.wrench(), cmd.attitude_setpoint_quaternion(), rates))
        }
    };
}
checked_autopilot!(f32, autopilot_f32);
checked_autopilot!(f64, autopilot_f64);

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
    macro_rules! exercise_rigid {
        ($t:ty, $tick:ident, $mix:ident, $step:ident) => {{
            let airframe = Airframe::<$t>::crazyflie();
            let target = ShapedSetpoint::new(nalgebra::Vector3::new(1.0, 0.0, 1.5), 0.0, Default::default())?;
            let ctrl = Tracking::new(airframe.params(), TrackingGains::for_airframe(&airframe)?, target, 1e-3)?
                .with_kinematics(AttitudeKinematics::BodyRates);
            let start = nalgebra::Vector3::new(0.0, 0.0, std::hint::black_box(1.0));
            let pickup = ParameterSchedule { start: 1.0, duration: 0.5, mass: 1.3, ..ParameterSchedule::none() };
            let mut sim = RigidBodyLoop::hovering(&airframe, airframe, ctrl, start)?
                .with_wind(nalgebra::Vector3::new(1.0, 0.0, 0.0))?
                .with_schedule(pickup)?;
            let mixer = Mixer::new(&airframe)?;
            let mix = $mix(&mixer, &nalgebra::Vector4::new(0.3, 1e-3, -1e-3, 1e-5));
            let plant = RigidBody::new(airframe)?;
            let hover = plant.hover_state(start);
            let next =
                $step(&plant, &hover, &nalgebra::Vector4::repeat(plant.hover_speed()), &Environment::default(), 1e-3);
            for _ in 0..3000 {
                $tick(&mut sim)?;
            }
            println!(
                "{} rigid body: after 3 s at {:.4?} (a mix: {:.3?}; a hover step: {:.3e} m)",
                stringify!($t),
                sim.state().position,
                mix.speeds_squared,
                next.position.z - start.z
            );
        }};
    }
    exercise_rigid!(f32, rigid_tick_f32, mix_f32, rigid_step_f32);
    exercise_rigid!(f64, rigid_tick_f64, mix_f64, rigid_step_f64);
    macro_rules! exercise_autopilot {
        ($t:ty, $name:ident) => {{
            let airframe = Airframe::<$t>::crazyflie();
            let hover = ReferencePoint::hold(nalgebra::Vector3::new(0.0, 0.0, std::hint::black_box(1.0)), 0.0);
            let mut ctrl = Tracking::new(
                airframe.params(),
                TrackingGains::for_airframe(&airframe)?,
                TrajectorySetpoint::new(hover)?,
                2e-3,
            )?
            .with_kinematics(AttitudeKinematics::BodyRates);
            let mut x = State::zeros();
            x.position.z = 0.9;
            let (w, q, [eta, rates, accel]) = $name(&mut ctrl, 0.0, &x, &hover)?;
            println!(
                "{} autopilot: wrench {w:.3?}, q_d {:.3?}, eta_d {eta:.3?}, w_d {rates:.3?}, dw_d {accel:.3?}",
                stringify!($t),
                q.coords
            );
        }};
    }
    exercise_autopilot!(f32, autopilot_f32);
    exercise_autopilot!(f64, autopilot_f64);
    let (s, c) = sin_cos_f32(std::hint::black_box(1e6));
    println!("sin_cos_f32(1e6) = ({s:.6}, {c:.6})");
    let (s, c) = sin_cos_f64(std::hint::black_box(1e9));
    println!("sin_cos_f64(1e9) = ({s:.12}, {c:.12})");
    println!("no panic path in tick, command, adapt, step, actuate, sin_cos_f32, sin_cos_f64, the tracking law's tick, command and adapt, and the rigid body's tick, mixer and step, the autopilot's command_to, outputs and adaptations, for f32 and f64");
    Ok(())
}
