//! The 1 kHz loop of the firmware example, shared by the Cortex-M4F
//! binaries and the host example so that both print the same lines.
//!
//! One tick is what an autopilot's control task does:
//!
//! 1. read the sensors (here: the simulated plant state x_k);
//! 2. run the controller (U_k from the current estimates);
//! 3. mix: rotor map U → Ω², clip to [0, Ωmax²], and what the clipped
//!    speeds really give (Ū_k, Ωr), then adapt the estimates on Ū_k;
//! 4. write the motors (here: step the simulated plant over dt with Ū_k).
//!
//! It is the order of safb-core's `ClosedLoop::tick` (MODEL.md §4.1), and
//! the host example checks that the two give the same bits.
//!
//! The third loop, [`crazyflie8`], flies the same law and figure-8 on
//! safb-core's rigid-body plant (`RigidBodyLoop`, MODEL.md §9): a
//! Crazyflie airframe with its X-frame mixer, motor lag and rotor drag, in
//! a steady wind. Its controller-only part is [`FlightController`].
//!
//! Values leave as raw bits (`f32::to_bits` in hex), so the image carries
//! no float formatting.
#![no_std]

use nalgebra::{ComplexField, RealField, Vector3, Vector4};
use safb_core::{
    AdaptiveBackstepping, Airframe, AttitudeKinematics, AttitudeTrig, Controller, Error, Estimates, Gains, Input,
    Lissajous, Mixer, Params, Quadrotor, Reference, ReferencePoint, RigidBody, RigidBodyLoop, RigidBodyState,
    Saturation, Setpoint, State, Tracking, TrackingGains,
};

/// The control period [s] (1 kHz).
pub const DT: f32 = 1e-3;
/// Ticks of the figure-2 run (10 s).
pub const FIGURE2_TICKS: u32 = 10_000;
/// Ticks of the figure-8 run (5 s).
pub const FIGURE8_TICKS: u32 = 5_000;
/// Ticks of the rigid-body figure-8 run (5 s).
pub const CRAZYFLIE8_TICKS: u32 = 5_000;
/// Ticks of each controller-only timing run.
pub const CONTROLLER_TICKS: u32 = 10_000;

/// The paper's law (figure 2).
pub type PaperLaw = AdaptiveBackstepping<f32>;
/// The tracking law on the figure-8.
pub type TrackingLaw = Tracking<f32, Lissajous<f32>>;

/// The tracking law on the rigid-body Crazyflie.
pub type RigidLaw = Tracking<f32, Figure8>;
/// The rigid-body loop of [`crazyflie8`].
pub type RigidLoop = RigidBodyLoop<f32, RigidLaw>;

/// The figure-8 of [`figure8`] as the rigid-body loop's own reference type,
/// so that its law is a separate instance of the tracking law's code: a
/// second and third call site of the figure-8 law's `adapt` would make
/// LLVM keep it out of line in the figure-8 loop too, which would then
/// count a call that a single control task does not make.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figure8(pub Lissajous<f32>);

impl Reference<f32> for Figure8 {
    #[inline(always)]
    fn start(&mut self, position: Vector3<f32>, yaw: f32) {
        self.0.start(position, yaw);
    }

    #[inline(always)]
    fn next(&mut self, t: f32, dt: f32) -> ReferencePoint<f32> {
        self.0.next(t, dt)
    }

    #[inline(always)]
    fn target(&self, t: f32) -> ReferencePoint<f32> {
        self.0.target(t)
    }

    #[inline(always)]
    fn next_with_target(&mut self, t: f32, dt: f32) -> (ReferencePoint<f32>, Vector3<f32>) {
        self.0.next_with_target(t, dt)
    }
}

/// What the mixer hands the motors, and the controller for its adaptation.
#[derive(Debug, Clone, Copy)]
pub struct Mix {
    /// Ω1²…Ω4² after clipping: the motor commands [rad²/s²].
    pub speeds_squared: Vector4<f32>,
    /// Ū, the inputs the clipped speeds give.
    pub applied: Input<f32>,
    /// Ωr = Ω2 + Ω4 − Ω1 − Ω3 of the clipped speeds [rad/s].
    pub omega_r: f32,
    /// Which channels the clipping touched.
    pub saturation: Saturation,
}

/// The mixer: rotor map, clip, forward map.
#[inline(always)]
pub fn mix(rotors: &Quadrotor<f32>, u: &Input<f32>) -> Mix {
    let commanded = rotors.rotor_speeds_squared(u);
    let (speeds_squared, saturated) = rotors.clip_speeds_squared(&commanded);
    let saturation = if saturated { Saturation::of_rotors(&commanded, &speeds_squared) } else { Saturation::NONE };
    let (applied, omega_r) = rotors.rotor_output(&speeds_squared);
    Mix { speeds_squared, applied, omega_r, saturation }
}

/// The control task and, standing in for sensors and motors, the plant.
#[derive(Debug, Clone)]
pub struct Autopilot<C> {
    /// The airframe: the mixer's rotor map and (simulation only) the plant.
    pub plant: Quadrotor<f32>,
    /// The control law.
    pub controller: C,
    /// The plant state x_k (what the sensors read).
    pub state: State<f32>,
    /// Ωr of the last mix [rad/s].
    pub omega_r: f32,
    /// The index k of the next tick.
    pub k: u32,
}

impl<C: Controller<f32>> Autopilot<C> {
    /// A control task from its parts, Ωr = 0 before the first tick.
    pub fn new(plant: Quadrotor<f32>, controller: C, initial: State<f32>) -> Self {
        Self { plant, controller, state: initial, omega_r: 0.0, k: 0 }
    }

    /// t_k = k·dt [s] (k < 2²⁴: exact in f32, as in `ClosedLoop::time`).
    #[inline(always)]
    fn time(&self) -> f32 {
        self.k as f32 * DT
    }

    /// The control part of a tick, from the state the sensors give:
    /// command, mix, adapt. Returns the motor commands.
    #[inline(always)]
    pub fn control(&mut self, sensed: &State<f32>) -> Result<Mix, Error> {
        self.control_with(sensed, AttitudeTrig::cos_tilt_of(&sensed.attitude))
    }

    /// [`control`](Self::control) with cos φ · cos θ of the sensed attitude
    /// already computed (the whole tick shares it with the plant's step).
    #[inline(always)]
    pub fn control_with(&mut self, sensed: &State<f32>, cos_tilt: f32) -> Result<Mix, Error> {
        let cmd = self.controller.command_with_cos_tilt(self.time(), sensed, self.omega_r, cos_tilt)?;
        let m = mix(&self.plant, &C::input(&cmd));
        self.controller.adapt(&cmd, &m.applied, &m.saturation)?;
        self.omega_r = m.omega_r;
        self.k += 1;
        Ok(m)
    }

    /// One whole tick: read sensors, control, mix, write motors (step the
    /// plant over dt with what the rotors deliver).
    #[inline(always)]
    pub fn tick(&mut self) -> Result<(), Error> {
        let sensed = self.state; // 1. sensors
        let trig = AttitudeTrig::of(&sensed.attitude); // once, for the law and the plant
        let m = self.control_with(&sensed, trig.cos_tilt())?; // 2.–3. controller, mixer, adaptation
        self.state = self.plant.step_with_trig(&sensed, &trig, &m.applied, m.omega_r, DT); // 4. motors → plant
        Ok(())
    }

    /// Runs `ticks` whole ticks.
    pub fn run(&mut self, ticks: u32) -> Result<(), Error> {
        self.drive(ticks, None)
    }

    /// Runs `ticks` control parts on a fixed sensor reading (no plant), the
    /// motor commands going nowhere (`black_box`): the controller-only timing.
    pub fn run_controller(&mut self, ticks: u32, sensed: &State<f32>) -> Result<(), Error> {
        self.drive(ticks, Some(sensed))
    }

    /// The one loop behind [`run`](Self::run) and
    /// [`run_controller`](Self::run_controller). One call site of the law's
    /// `command` and `adapt`, so that the optimiser inlines them as it would
    /// in an autopilot's single control task (with two call sites LLVM keeps
    /// the tracking law's out of line, and the counts would measure a call
    /// no flight build makes).
    #[inline(never)]
    fn drive(&mut self, ticks: u32, fixed: Option<&State<f32>>) -> Result<(), Error> {
        for _ in 0..ticks {
            // Opaque, so that the optimiser does not unswitch the loop into two
            // copies of the law: one copy, as in a flight build.
            let hold = core::hint::black_box(fixed);
            // 1. sensors, and the attitude's sines and cosines: all three for
            // the law and the plant, or cos φ cos θ for the law alone.
            let (sensed, trig, cos_tilt) = match hold {
                None => {
                    let trig = AttitudeTrig::of(&self.state.attitude);
                    (self.state, Some(trig), trig.cos_tilt())
                }
                Some(x) => (*x, None, AttitudeTrig::cos_tilt_of(&x.attitude)),
            };
            // 2.–3. controller, mixer, adaptation
            let m = self.control_with(&sensed, cos_tilt)?;
            // 4. motors → plant
            match trig {
                Some(trig) => self.state = self.plant.step_with_trig(&sensed, &trig, &m.applied, m.omega_r, DT),
                None => {
                    core::hint::black_box(m.speeds_squared);
                }
            }
        }
        Ok(())
    }

    /// Prints the final state, Ωr and the estimates as `V <scenario> <name> <hex bits>` lines.
    pub fn report(&self, scenario: &str, out: &mut impl Sink) {
        let x = &self.state;
        let values = [
            ("phi", x.attitude.x),
            ("theta", x.attitude.y),
            ("psi", x.attitude.z),
            ("p", x.rates.x),
            ("q", x.rates.y),
            ("r", x.rates.z),
            ("x", x.position.x),
            ("y", x.position.y),
            ("z", x.position.z),
            ("vx", x.velocity.x),
            ("vy", x.velocity.y),
            ("vz", x.velocity.z),
            ("omega_r", self.omega_r),
        ];
        for (name, v) in values {
            value_line(out, scenario, name, v);
        }
        let estimates = self.controller.estimates();
        for (&name, &v) in self.controller.estimate_names().iter().zip(estimates.as_ref()) {
            value_line(out, scenario, name, v);
        }
    }
}

/// Figure 2 of the paper: the paper's law, roll gains, φ(0) = 0.1 rad.
pub fn figure2() -> Result<Autopilot<PaperLaw>, Error> {
    let quad = Quadrotor::<f32>::paper();
    let ctrl =
        AdaptiveBackstepping::paper(Estimates::true_values(&quad), &Gains::paper_roll(), Setpoint::default(), DT)?;
    Ok(Autopilot::new(quad, ctrl, figure2_initial()))
}

/// x(0) of figure 2.
pub fn figure2_initial() -> State<f32> {
    let mut x0 = State::zeros();
    x0.attitude.x = 0.1;
    x0
}

/// The tracking law along the figure-8 (amplitude 1 m, ω = 1/√2 rad/s,
/// altitude 1 m), rotors at T/W 2, from rest at (0, 0, 1).
pub fn figure8() -> Result<Autopilot<TrackingLaw>, Error> {
    let nominal = Params::<f32>::paper().with_thrust_to_weight(2.0);
    let quad = Quadrotor::new(nominal)?;
    let ctrl = Tracking::new(nominal, TrackingGains::default(), figure8_reference()?, DT)?;
    Ok(Autopilot::new(quad, ctrl, figure8_initial()))
}

/// x(0) of the figure-8 run.
pub fn figure8_initial() -> State<f32> {
    let mut x0 = State::zeros();
    x0.position.z = 1.0;
    x0
}

/// The figure-8 reference of [`figure8`] (amplitude 1 m, ω = 1/√2 rad/s, altitude 1 m).
fn figure8_reference() -> Result<Lissajous<f32>, Error> {
    Lissajous::figure8(1.0, core::f32::consts::FRAC_1_SQRT_2, 1.0)
}

/// The wind of the rigid-body run [m/s, inertial]: 1 m/s along x, so that
/// the rotor and parasitic drag act.
pub const WIND: Vector3<f32> = Vector3::new(1.0, 0.0, 0.0);

/// The tracking law on the Crazyflie's airframe (its gains, body-rate kinematics).
pub fn crazyflie8_law(airframe: &Airframe<f32>) -> Result<RigidLaw, Error> {
    let gains = TrackingGains::for_airframe(airframe)?;
    Ok(Tracking::new(airframe.params(), gains, Figure8(figure8_reference()?), DT)?
        .with_kinematics(AttitudeKinematics::BodyRates))
}

/// The tracking law along the figure-8 on the rigid-body Crazyflie (X
/// frame, motor lag, rotor drag) in [`WIND`], from its hover at (0, 0, 1).
pub fn crazyflie8() -> Result<RigidLoop, Error> {
    let airframe = Airframe::<f32>::crazyflie();
    let law = crazyflie8_law(&airframe)?;
    RigidBodyLoop::hovering(&airframe, airframe, law, Vector3::new(0.0, 0.0, 1.0))?.with_wind(WIND)
}

/// Runs `ticks` ticks of a rigid-body loop, the rows going nowhere.
#[inline(never)]
pub fn run_rigid(sim: &mut RigidLoop, ticks: u32) -> Result<(), Error> {
    for _ in 0..ticks {
        core::hint::black_box(sim.tick()?.k);
    }
    Ok(())
}

/// Prints a rigid-body loop's final state (position, velocity, quaternion,
/// body rates, rotor speeds), Ωr and the estimates as `V` lines.
pub fn report_rigid(sim: &RigidLoop, scenario: &str, out: &mut impl Sink) {
    let x = sim.state();
    let values = [
        ("x", x.position.x),
        ("y", x.position.y),
        ("z", x.position.z),
        ("vx", x.velocity.x),
        ("vy", x.velocity.y),
        ("vz", x.velocity.z),
        ("qw", x.attitude.w),
        ("qx", x.attitude.i),
        ("qy", x.attitude.j),
        ("qz", x.attitude.k),
        ("p", x.body_rates.x),
        ("q", x.body_rates.y),
        ("r", x.body_rates.z),
        ("omega1", x.rotor_speeds.x),
        ("omega2", x.rotor_speeds.y),
        ("omega3", x.rotor_speeds.z),
        ("omega4", x.rotor_speeds.w),
        ("omega_r", sim.plant().residual_speed(x)),
    ];
    for (name, v) in values {
        value_line(out, scenario, name, v);
    }
    let controller = sim.controller();
    for (&name, &v) in controller.estimate_names().iter().zip(controller.estimates().as_ref()) {
        value_line(out, scenario, name, v);
    }
}

/// The control part of a rigid-body tick, as `RigidBodyLoop::tick` does it,
/// without the plant: the measurement (quaternion and body rates → the
/// laws' 12-state, Ωr of the measured rotor speeds), the command, the
/// airframe's mixer (behind the motor lag: the wrench of the rotors' mean
/// speed over the tick), the adaptation.
#[derive(Debug, Clone)]
pub struct FlightController<C> {
    /// The control law.
    pub controller: C,
    mixer: Mixer<f32>,
    body: RigidBody<f32>,
    /// L [m], the roll lever.
    arm: f32,
    /// λ = (τ/dt)(1 − e^(−dt/τ)) of the motor lag τ (None: no lag).
    lag_weight: Option<f32>,
    /// The index k of the next tick.
    pub k: u32,
}

impl<C: Controller<f32>> FlightController<C> {
    /// The flight controller of `airframe` running `controller`.
    pub fn new(airframe: &Airframe<f32>, controller: C) -> Result<Self, Error> {
        let tau = airframe.motor_time_constant;
        let dt = controller.dt();
        let lag_weight = (tau > 0.0 && dt > 0.0).then(|| tau / dt * (1.0 - ComplexField::exp(-dt / tau)));
        Ok(Self {
            controller,
            mixer: Mixer::new(airframe)?,
            body: RigidBody::new(*airframe)?,
            arm: airframe.roll_lever(),
            lag_weight,
            k: 0,
        })
    }

    /// One control part from the measured body state; returns the commanded rotor speeds [rad/s].
    #[inline(always)]
    pub fn control(&mut self, measured: &RigidBodyState<f32>) -> Result<Vector4<f32>, Error> {
        let t = self.k as f32 * DT;
        let sensed = measured.to_state()?;
        let omega_r = self.body.residual_speed(measured);
        let cos_tilt = AttitudeTrig::cos_tilt_of(&sensed.attitude);
        let cmd = self.controller.command_with_cos_tilt(t, &sensed, omega_r, cos_tilt)?;
        let u = C::input(&cmd);
        let arm = self.arm;
        let mix = self.mixer.mix(&Vector4::new(u.thrust, u.roll_force * arm, u.pitch_force * arm, u.yaw_moment));
        let speeds = mix.speeds_squared.map(|s| ComplexField::sqrt(RealField::max(s, 0.0)));
        let w = match self.lag_weight {
            None => mix.wrench,
            Some(weight) => {
                let mean = speeds + (measured.rotor_speeds - speeds) * weight;
                self.mixer.wrench_of(&mean.component_mul(&mean))
            }
        };
        let delivered = Input { thrust: w.x, roll_force: w.y / arm, pitch_force: w.z / arm, yaw_moment: w.w };
        self.controller.adapt(&cmd, &delivered, &mix.saturation)?;
        self.k += 1;
        Ok(speeds)
    }

    /// Runs `ticks` control parts on a fixed measurement, the motor
    /// commands going nowhere (`black_box`): the controller-only timing.
    #[inline(never)]
    pub fn run_controller(&mut self, ticks: u32, measured: &RigidBodyState<f32>) -> Result<(), Error> {
        for _ in 0..ticks {
            let m = core::hint::black_box(measured);
            core::hint::black_box(self.control(m)?);
        }
        Ok(())
    }
}

/// The flight controller of [`crazyflie8`] and the measurement of its start (the hover at (0, 0, 1)).
pub fn crazyflie8_controller() -> Result<(FlightController<RigidLaw>, RigidBodyState<f32>), Error> {
    let airframe = Airframe::<f32>::crazyflie();
    let fc = FlightController::new(&airframe, crazyflie8_law(&airframe)?)?;
    let hover = RigidBody::new(airframe)?.hover_state(Vector3::new(0.0, 0.0, 1.0));
    Ok((fc, hover))
}

/// Where the lines go: semihosting on the board, stdout on the host.
pub trait Sink {
    /// Writes raw bytes.
    fn write(&mut self, bytes: &[u8]);
}

/// A line of up to 96 bytes, built without `core::fmt`.
pub struct Line {
    buf: [u8; 96],
    len: usize,
}

impl Line {
    /// An empty line.
    pub fn new() -> Self {
        Self { buf: [0; 96], len: 0 }
    }

    /// Appends text (cut at the capacity).
    pub fn text(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
        self
    }

    /// Appends 8 lower-case hex digits.
    pub fn hex(&mut self, v: u32) -> &mut Self {
        const DIGITS: &[u8; 16] = b"0123456789abcdef";
        let mut s = [0u8; 8];
        for (i, d) in s.iter_mut().enumerate() {
            *d = DIGITS[((v >> (28 - 4 * i)) & 0xf) as usize];
        }
        self.text(core::str::from_utf8(&s).unwrap_or("????????"))
    }

    /// Appends a decimal number.
    pub fn dec(&mut self, mut v: u64) -> &mut Self {
        let mut s = [0u8; 20];
        let mut i = s.len();
        loop {
            i -= 1;
            s[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        self.text(core::str::from_utf8(&s[i..]).unwrap_or("?"))
    }

    /// Ends the line and writes it.
    pub fn send(&mut self, out: &mut impl Sink) {
        self.text("\n");
        out.write(&self.buf[..self.len]);
        self.len = 0;
    }
}

impl Default for Line {
    fn default() -> Self {
        Self::new()
    }
}

/// `V <scenario> <name> <bits of v in hex>`.
pub fn value_line(out: &mut impl Sink, scenario: &str, name: &str, v: f32) {
    Line::new().text("V ").text(scenario).text(" ").text(name).text(" ").hex(v.to_bits()).send(out);
}

/// Runs the three scenarios and prints their values; `Err(scenario)` if one stops on an error.
pub fn run_scenarios(out: &mut impl Sink) -> Result<(), &'static str> {
    let mut fig2 = figure2().map_err(|_| "figure2 set-up")?;
    fig2.run(FIGURE2_TICKS).map_err(|_| "figure2")?;
    fig2.report("figure2", out);
    let mut f8 = figure8().map_err(|_| "figure8 set-up")?;
    f8.run(FIGURE8_TICKS).map_err(|_| "figure8")?;
    f8.report("figure8", out);
    let mut cf = crazyflie8().map_err(|_| "crazyflie8 set-up")?;
    run_rigid(&mut cf, CRAZYFLIE8_TICKS).map_err(|_| "crazyflie8")?;
    report_rigid(&cf, "crazyflie8", out);
    Ok(())
}

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // No message formatting (it would pull core::fmt in): say so and fail.
    if let Ok(mut err) = cortex_m_semihosting::hio::hstderr() {
        let _ = err.write_all(b"panic\n");
    }
    loop {
        cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    }
}
