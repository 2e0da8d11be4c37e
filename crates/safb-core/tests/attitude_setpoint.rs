//! Each tick records the attitude set-point its command tracked (issue 27):
//! the row's `attitude_setpoint` is what a twin of the controller, given the
//! same state, returns from `command`, on the paper's plant and on a rigid
//! body, for the tracking law and the PID; the paper law's is its constant
//! set-point; a controller without one records `None`.

#![allow(clippy::unwrap_used, clippy::float_cmp, clippy::cast_precision_loss)]

mod common;
use common::Float;
use nalgebra::Vector3;
use safb_core::{
    Airframe, Circle, ClosedLoop, Controller, Error, Input, Params, Pid, PidGains, Quadrotor, RigidBodyLoop,
    Saturation, Scenario, Setpoint, State, Tracking, TrackingGains,
};

fn v3<T: Float>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(T::f(x), T::f(y), T::f(z))
}

fn circle<T: Float>() -> Circle<T> {
    Circle::new(v3(0.0, 0.0, 1.0), T::f(1.0), T::f(1.5), T::f(0.0)).unwrap()
}

/// Ticks a loop on the paper's plant, each row against a twin's command.
fn replayed<T: Float, C: Controller<T> + Clone>(mut sim: ClosedLoop<T, C>, expect: impl Fn(&C::Command) -> Vector3<T>) {
    let mut tilted = T::zero();
    for _ in 0..2000 {
        let (t, x, omega_r) = (sim.time(), *sim.state(), sim.omega_r());
        let cmd = sim.controller().clone().command(t, &x, omega_r).unwrap();
        let row = sim.tick().unwrap();
        assert_eq!(row.attitude_setpoint, Some(expect(&cmd)), "t = {t:?}");
        tilted = tilted.max(expect(&cmd).x.abs());
    }
    let cmd = sim.controller().clone().command(sim.time(), sim.state(), sim.omega_r()).unwrap();
    assert_eq!(sim.peek().unwrap().attitude_setpoint, Some(expect(&cmd)));
    assert!(tilted > T::f(0.02), "the circle barely tilts the set-point: {tilted:?}");
}

fn tracking_rows_hold_the_commands_setpoint<T: Float>() {
    let p = Params::paper().with_thrust_to_weight(T::f(2.0));
    let law = Tracking::new(p, TrackingGains::default(), circle(), T::f(1e-3)).unwrap();
    let mut x0 = State::zeros();
    x0.position = v3(1.0, 0.0, 1.0);
    replayed(
        ClosedLoop::new(Quadrotor::new(p).unwrap(), law, x0).unwrap(),
        safb_core::TrackingCommand::attitude_setpoint,
    );
}
for_both_floats!(tracking_rows_hold_the_commands_setpoint);

fn pid_rows_hold_the_commands_setpoint<T: Float>() {
    let p = Params::paper().with_thrust_to_weight(T::f(2.0));
    let law = Pid::new(p, PidGains::default(), circle(), T::f(1e-3)).unwrap();
    let mut x0 = State::zeros();
    x0.position = v3(1.0, 0.0, 1.0);
    replayed(ClosedLoop::new(Quadrotor::new(p).unwrap(), law, x0).unwrap(), safb_core::PidCommand::attitude_setpoint);
}
for_both_floats!(pid_rows_hold_the_commands_setpoint);

/// On a rigid body: the twin commands from the plant's 12-state read-out.
fn rigid_rows_hold_the_commands_setpoint<T: Float>() {
    let airframe = Airframe::<T>::crazyflie();
    let gains = TrackingGains::for_airframe(&airframe).unwrap();
    let law = Tracking::new(airframe.params(), gains, circle(), T::f(1e-3)).unwrap();
    let mut sim = RigidBodyLoop::hovering(&airframe, airframe, law, v3(1.0, 0.0, 1.0)).unwrap();
    for _ in 0..1500 {
        let (t, state) = (sim.time(), *sim.state());
        let omega_r = sim.plant().residual_speed(&state);
        let x = state.to_state_with_kinematics().unwrap().0;
        let cmd = sim.controller().clone().command(t, &x, omega_r).unwrap();
        assert_eq!(sim.tick().unwrap().attitude_setpoint, Some(cmd.attitude_setpoint()), "t = {t:?}");
    }
    let (t, state) = (sim.time(), *sim.state());
    let x = state.to_state_with_kinematics().unwrap().0;
    let cmd = sim.controller().clone().command(t, &x, sim.plant().residual_speed(&state)).unwrap();
    assert_eq!(sim.peek().unwrap().attitude_setpoint, Some(cmd.attitude_setpoint()));
}
for_both_floats!(rigid_rows_hold_the_commands_setpoint);

/// The paper law's rows hold its constant (φ_d, θ_d, ψ_d), and follow a
/// set-point changed between ticks; the scenario driver (AnyController)
/// records the same.
fn paper_rows_hold_the_constant_setpoint<T: Float>() {
    let mut sim = Scenario::<T>::paper(2).unwrap().closed_loop().unwrap();
    let zero = Some(Vector3::zeros());
    assert_eq!(sim.tick().unwrap().attitude_setpoint, zero);
    let setpoint = Setpoint { roll: T::f(0.1), pitch: T::f(-0.2), yaw: T::f(0.3), altitude: T::f(1.0) };
    sim.controller_mut().set_setpoint(setpoint).unwrap();
    assert_eq!(sim.tick().unwrap().attitude_setpoint, Some(v3(0.1, -0.2, 0.3)));
    assert_eq!(sim.peek().unwrap().attitude_setpoint, Some(v3(0.1, -0.2, 0.3)));
    let mut any = Scenario::<T>::paper(2).unwrap().simulation().unwrap();
    assert_eq!(any.tick().unwrap().attitude_setpoint, zero);
}
for_both_floats!(paper_rows_hold_the_constant_setpoint);

/// A controller that does not override `attitude_setpoint`: hover thrust, nothing else.
#[derive(Clone)]
struct Hover(f64);

impl Controller<f64> for Hover {
    type Command = Input<f64>;
    type Estimates = [f64; 0];
    fn estimate_names(&self) -> &'static [&'static str] {
        &[]
    }
    fn dt(&self) -> f64 {
        1e-3
    }
    fn command(&mut self, _t: f64, _x: &State<f64>, _omega_r: f64) -> Result<Input<f64>, Error> {
        Ok(Input::from_array([self.0, 0.0, 0.0, 0.0]))
    }
    fn input(cmd: &Input<f64>) -> Input<f64> {
        *cmd
    }
    fn adapt(&mut self, _cmd: &Input<f64>, _applied: &Input<f64>, _saturation: &Saturation) -> Result<(), Error> {
        Ok(())
    }
    fn estimates(&self) -> [f64; 0] {
        []
    }
    fn diagnostics(&self) -> safb_core::Diagnostics<f64> {
        safb_core::Diagnostics::default()
    }
}

#[test]
fn a_controller_without_one_records_none() {
    let plant = Quadrotor::<f64>::paper();
    let hover = Hover(plant.params().mass * 9.81);
    let mut sim = ClosedLoop::new(plant, hover, State::zeros()).unwrap();
    assert_eq!(sim.tick().unwrap().attitude_setpoint, None);
    assert_eq!(sim.peek().unwrap().attitude_setpoint, None);
}
