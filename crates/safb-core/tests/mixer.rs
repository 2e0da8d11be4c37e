//! The allocation matrix, airframe validation and the mixer (MODEL.md §9.2):
//! A against §2's rotor map and hand-written X-frame matrices, wrenches
//! delivered exactly inside the envelope, PX4's order of desaturation
//! against closed forms, the bounds on 100 000 random wrenches, the plus
//! frame's rotor rule, and every refusal named.

#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

mod common;
use common::Float;
use nalgebra::{Matrix4, Vector3, Vector4};
use safb_core::{Airframe, Error, Input, Mixer, Params, Quadrotor, Rotor, Saturation};

/// xorshift64*, uniform in [0, 1).
struct Uniform(u64);

impl Uniform {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn v4<T: Float>(a: [f64; 4]) -> Vector4<T> {
    Vector4::from(a.map(T::f))
}

fn to64<T: Float>(v: &Vector4<T>) -> Vector4<f64> {
    v.map(Float::to)
}

fn mixer<T: Float>(a: &Airframe<T>) -> Mixer<T> {
    Mixer::new(a).unwrap()
}

fn limits<T: Float>(m: &Mixer<T>) -> (f64, f64) {
    let (lo, hi) = m.speed_squared_limits();
    (lo.to(), hi.to())
}

/// A lopsided but flyable frame: arms of different lengths, a rotor off
/// its diagonal, a floor on the rotor speed.
fn lopsided<T: Float>() -> Airframe<T> {
    let mut a = Airframe::<T>::quadx_1kg();
    let rotor = |x: f64, y: f64, s: f64| Rotor { position: Vector3::new(T::f(x), T::f(y), T::f(0.01)), spin: T::f(s) };
    a.rotors = [rotor(0.20, 0.15, 1.0), rotor(0.17, -0.19, -1.0), rotor(-0.15, -0.17, 1.0), rotor(-0.18, 0.13, -1.0)];
    a.min_rotor_speed = T::f(150.0);
    a
}

fn presets<T: Float>() -> [Airframe<T>; 4] {
    [Airframe::paper(), Airframe::crazyflie(), Airframe::quadx_1kg(), lopsided()]
}

/// Relative tolerance of a computation of a few roundings in T.
fn tol<T: Float>() -> f64 {
    64.0 * T::EPS
}

fn assert_wrench_close<T: Float>(got: &Vector4<T>, want: &Vector4<f64>, m: &Mixer<T>, rel: f64) {
    let (lo, hi) = limits(m);
    let range = m.allocation().map(|a| a.to().abs()) * Vector4::repeat(hi - lo);
    for j in 0..4 {
        assert!(
            (got[j].to() - want[j]).abs() <= rel * range[j],
            "axis {j}: {} vs {} ({got} vs {want})",
            got[j],
            want[j]
        );
    }
}

// ---------------------------------------------------------------- A itself

/// On the paper's plus frame A·Ω² is MODEL.md §2's rotor map,
/// (U1, L·U2, L·U3, U4), from `Quadrotor::rotor_output`, and A⁻¹ is
/// `rotor_speeds_squared`, for random speeds.
fn paper_allocation_is_the_rotor_map<T: Float>() {
    let quad = Quadrotor::new(Params::<T>::paper()).unwrap();
    let m = mixer(&Airframe::<T>::paper());
    let l = 0.23;
    let mut rng = Uniform(7);
    for _ in 0..1000 {
        let w = v4::<T>([0; 4].map(|_| rng.between(0.0, 1e5)));
        let (u, omega_r) = quad.rotor_output(&w);
        let want = Vector4::new(u.thrust.to(), l * u.roll_force.to(), l * u.pitch_force.to(), u.yaw_moment.to());
        assert_wrench_close(&m.wrench_of(&w), &want, &m, tol::<T>());
        assert!((m.residual_speed(&w).to() - omega_r.to()).abs() <= 1e3 * T::EPS * 4.0 * 316.0);
        let input =
            Input { thrust: u.thrust, roll_force: u.roll_force, pitch_force: u.pitch_force, yaw_moment: u.yaw_moment };
        let back = to64(&quad.rotor_speeds_squared(&input));
        let wrench = Vector4::new(u.thrust, u.roll_force * T::f(l), u.pitch_force * T::f(l), u.yaw_moment);
        let mine = to64(&(m.inverse() * wrench));
        assert!((mine - back).amax() <= 1e3 * T::EPS * 1e5, "{mine} vs {back}");
    }
}
for_both_floats!(paper_allocation_is_the_rotor_map);

/// The X presets against matrices written out by hand: rotors front-left,
/// front-right, back-right, back-left at (±d, ±d), s = (+1, −1, +1, −1).
fn x_frames_by_hand<T: Float>() {
    for (airframe, k_f, k_m, d) in [
        (Airframe::<T>::quadx_1kg(), 5e-6, 1e-7, 0.17),
        (Airframe::<T>::crazyflie(), 2.3e-8, 7.8e-10, 0.043 / 2f64.sqrt()),
    ] {
        let (f, fd, k) = (k_f, k_f * d, k_m);
        #[rustfmt::skip]
        let by_hand = Matrix4::new(
            f,   f,   f,   f,
            fd, -fd, -fd,  fd,
           -fd, -fd,  fd,  fd,
            k,  -k,   k,  -k,
        );
        let a = mixer(&airframe).allocation().map(Float::to);
        assert!((a - by_hand).amax() <= tol::<T>() * f, "{a} vs {by_hand}");
    }
}
for_both_floats!(x_frames_by_hand);

fn inverse_is_the_inverse<T: Float>() {
    for airframe in presets::<T>() {
        let m = mixer(&airframe);
        let product = (m.allocation() * m.inverse()).map(Float::to);
        assert!((product - Matrix4::identity()).amax() <= 1e3 * T::EPS, "{product}");
    }
}
for_both_floats!(inverse_is_the_inverse);

// ---------------------------------------------------------------- the mixer

/// A wrench the rotors can give (A·Ω², Ω² inside the limits) is given,
/// unclipped and unflagged.
fn inside_the_envelope_exactly<T: Float>() {
    let mut rng = Uniform(11);
    for airframe in presets::<T>() {
        let m = mixer(&airframe);
        let (lo, hi) = limits(&m);
        for _ in 0..2000 {
            let speeds = Vector4::from([0; 4].map(|_| rng.between(lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo))));
            let w = m.wrench_of(&speeds.map(T::f));
            let mix = m.mix(&w);
            assert_eq!(mix.saturation, Saturation::NONE, "{w}");
            assert_eq!(mix.speeds_squared, mix.unclipped);
            assert_wrench_close(&mix.wrench, &to64(&w), &m, tol::<T>());
            assert!((to64(&mix.speeds_squared) - speeds).amax() <= 1e3 * T::EPS * hi);
        }
    }
}
for_both_floats!(inside_the_envelope_exactly);

/// Roll and pitch beyond the authority, at the thrust that lets them most
/// (the paper's hover at T/W 2, an X frame's mid-range): the thrust is
/// kept, roll and pitch keep their ratio 2 : 1 and are cut to the closed
/// form, only they are flagged.
fn roll_beyond_authority_keeps_thrust_and_ratio<T: Float>() {
    // Plus frame at hover = mid-range: Ω4² = Ω²max, Ω2² = 0 for the roll;
    // τx = b L Ω²max, τy = τx/2 (Ω3² − Ω1² = Ω²max/2).
    let airframe = Airframe::<T>::paper();
    let m = mixer(&airframe);
    let (_, hi) = limits(&m);
    let (b, l, weight) = (3.13e-5, 0.23, 0.65 * 9.81);
    let most = b * l * hi;
    let mix = m.mix(&v4([weight, 3.0 * most, 1.5 * most, 0.0]));
    assert_wrench_close(&mix.wrench, &Vector4::new(weight, most, most / 2.0, 0.0), &m, 1e2 * tol::<T>());
    assert_eq!(mix.saturation, Saturation { thrust: false, roll: true, pitch: true, yaw: false });

    // X frame: Ω1² = Ω4² = u + s, Ω2² = Ω3² = u − s for roll, u the mid-range
    // Ω²max/2 at 2 k_f Ω²max; τx = 4 k_f d s, s at most Ω²max/2, pitch half.
    let m = mixer(&Airframe::<T>::quadx_1kg());
    let (_, hi) = limits(&m);
    let (k_f, d) = (5e-6, 0.17);
    let mid = 2.0 * k_f * hi;
    // Roll r, pitch r/2: rotor 1 at u + (r + r/2)·q, q = 1/(4 k_f d); fits while 1.5 r q ≤ Ω²max/2.
    let most = hi / 2.0 / 1.5 * 4.0 * k_f * d;
    let mix = m.mix(&v4([mid, -4.0 * most, -2.0 * most, 0.0]));
    assert_wrench_close(&mix.wrench, &Vector4::new(mid, -most, -most / 2.0, 0.0), &m, 1e2 * tol::<T>());
    assert_eq!(mix.saturation, Saturation { thrust: false, roll: true, pitch: true, yaw: false });

    // Away from mid-range the roll still gets all there is: the thrust goes
    // to mid-range, the one level that fits the most of it (and is flagged).
    let mix = m.mix(&v4([0.6 * mid, -4.0 * most, -2.0 * most, 0.0]));
    assert_wrench_close(&mix.wrench, &Vector4::new(mid, -most, -most / 2.0, 0.0), &m, 1e2 * tol::<T>());
    assert_eq!(mix.saturation, Saturation { thrust: true, roll: true, pitch: true, yaw: false });
}
for_both_floats!(roll_beyond_authority_keeps_thrust_and_ratio);

/// Roll and pitch that fit only with the collective moved: they are
/// delivered whole, the thrust moves just far enough and is flagged.
fn roll_fits_by_shifting_the_collective<T: Float>() {
    let m = mixer(&Airframe::<T>::quadx_1kg());
    let (_, hi) = limits(&m);
    let (k_f, d) = (5e-6, 0.17);
    // Thrust 0.9 of the maximum: u = 0.9 Ω²max; roll with s = 0.3 Ω²max needs u ≤ 0.7 Ω²max.
    let roll = 4.0 * k_f * d * 0.3 * hi;
    let mix = m.mix(&v4([0.9 * 4.0 * k_f * hi, roll, 0.0, 0.0]));
    assert_wrench_close(&mix.wrench, &Vector4::new(0.7 * 4.0 * k_f * hi, roll, 0.0, 0.0), &m, 1e2 * tol::<T>());
    assert_eq!(mix.saturation, Saturation { thrust: true, roll: false, pitch: false, yaw: false });
}
for_both_floats!(roll_fits_by_shifting_the_collective);

/// A yaw torque that does not fit beside the roll is cut, roll and thrust
/// kept: on the plus frame at hover (Ω² = Ω²max/2 each), roll a = Ω²max/4
/// on rotors 4 and 2 leaves rotor 4 room for Ω²max/4 of yaw, so
/// τz = 4 d Ω²max/4 = d Ω²max.
fn yaw_is_cut_first<T: Float>() {
    let m = mixer(&Airframe::<T>::paper());
    let (_, hi) = limits(&m);
    let (b, l, d, weight) = (3.13e-5, 0.23, 7.5e-7, 0.65 * 9.81);
    let roll = b * l * hi / 2.0; // half the authority: Ω4² − Ω2² = Ω²max/2
    let mix = m.mix(&v4([weight, roll, 0.0, 5.0 * d * hi]));
    assert_wrench_close(&mix.wrench, &Vector4::new(weight, roll, 0.0, d * hi), &m, 1e2 * tol::<T>());
    assert_eq!(mix.saturation, Saturation { thrust: false, roll: false, pitch: false, yaw: true });
    // The same with the yaw the other way: rotors 1, 3 go up, 2 down.
    let mix = m.mix(&v4([weight, roll, 0.0, -5.0 * d * hi]));
    assert_wrench_close(&mix.wrench, &Vector4::new(weight, roll, 0.0, -d * hi), &m, 1e2 * tol::<T>());
    assert!(mix.saturation.yaw && !mix.saturation.roll && !mix.saturation.thrust);
}
for_both_floats!(yaw_is_cut_first);

/// Collective thrust beyond the rotors' range, no torque: the thrust is
/// flagged, alone, and every rotor sits on its limit.
fn thrust_beyond_range_is_flagged<T: Float>() {
    for airframe in [Airframe::<T>::paper(), Airframe::crazyflie(), Airframe::quadx_1kg()] {
        let k_f = airframe.thrust_coefficient.to();
        let m = mixer(&airframe);
        let (lo, hi) = limits(&m);
        assert!((m.max_thrust().to() - 4.0 * k_f * hi).abs() <= tol::<T>() * 4.0 * k_f * hi);
        for (thrust, rotors) in [(1.5 * m.max_thrust().to(), hi), (-1.0, lo)] {
            let mix = m.mix(&v4([thrust, 0.0, 0.0, 0.0]));
            assert_eq!(mix.saturation, Saturation { thrust: true, roll: false, pitch: false, yaw: false });
            assert!(to64(&mix.speeds_squared).iter().all(|&w| (w - rotors).abs() <= tol::<T>() * hi));
        }
    }
}
for_both_floats!(thrust_beyond_range_is_flagged);

/// The torque authority at hover in closed form: four rotors at
/// u = m g/(4 k_f), room min(Ω²max − u, u − Ω²min); X frame τx = τy =
/// 4 k_f d·room, τz = 4 k_m·room; plus frame τx = τy = 2 k_f L·room.
fn torque_authority_closed_form<T: Float>() {
    for (airframe, arm, x) in [
        (Airframe::<T>::paper(), 0.23, false),
        (Airframe::crazyflie(), 0.043 / 2f64.sqrt(), true),
        (Airframe::quadx_1kg(), 0.17, true),
    ] {
        let (k_f, k_m) = (airframe.thrust_coefficient.to(), airframe.moment_coefficient.to());
        let u = airframe.mass.to() * airframe.gravity.to() / (4.0 * k_f);
        let hi = airframe.max_rotor_speed.to().powi(2);
        let room = (hi - u).min(u);
        let lever = if x { 4.0 * k_f * arm } else { 2.0 * k_f * arm };
        let want = Vector3::new(lever * room, lever * room, 4.0 * k_m * room);
        let got = mixer(&airframe).torque_authority().map(Float::to);
        assert!(((got - want).component_div(&want)).amax() <= 1e2 * tol::<T>(), "{got} vs {want}");
        // The authority is delivered, and a little more is not.
        let m = mixer(&airframe);
        let weight = airframe.mass.to() * airframe.gravity.to();
        for (axis, most) in want.iter().enumerate() {
            let mut w = [weight, 0.0, 0.0, 0.0];
            w[axis + 1] = most * (1.0 - 1e-4);
            let mix = m.mix(&v4(w));
            assert!(!mix.saturation.any(), "{mix:?}");
            w[axis + 1] = most * (1.0 + 1e-3);
            assert!(m.mix(&v4(w)).saturation.any());
        }
    }
}
for_both_floats!(torque_authority_closed_form);

/// 100 000 random wrenches, from inside the envelope to far beyond it on
/// every axis: every Ω² within [Ω²min, Ω²max]; roll and pitch delivered as
/// one fraction k of the request, the largest any thrust fits (on the
/// symmetric frames in closed form: (Ω²max − Ω²min)/spread of A⁻¹(0, τx, τy, 0));
/// yaw as a fraction f in [0, 1]; a cut axis leaves a rotor on a limit; an
/// unflagged axis is delivered.
fn random_wrenches_stay_in_bounds<T: Float>() {
    let mut rng = Uniform(2024);
    for (n, airframe) in presets::<T>().into_iter().enumerate() {
        let symmetric = n < 3;
        let m = mixer(&airframe);
        let (lo, hi) = limits(&m);
        let authority = m.torque_authority().map(Float::to);
        let max_thrust = m.max_thrust().to();
        let range = m.allocation().map(|a| a.to().abs()) * Vector4::repeat(hi - lo);
        let slack = Mixer::<T>::relative_tolerance().to();
        for _ in 0..25_000 {
            let scale = [0.3, 1.0, 3.0, 30.0]
                [usize::from(rng.next() > 0.25) + usize::from(rng.next() > 0.5) + usize::from(rng.next() > 0.75)];
            let w = [
                rng.between(-0.2, 1.2) * max_thrust,
                rng.between(-scale, scale) * authority.x,
                rng.between(-scale, scale) * authority.y,
                rng.between(-scale, scale) * authority.z,
            ];
            let mix = m.mix(&v4(w));
            let speeds = to64(&mix.speeds_squared);
            assert!(mix.speeds_squared.iter().all(|s| s.to() >= lo && s.to() <= hi), "{speeds}");
            let got = to64(&mix.wrench);
            let w = Vector4::from(w.map(|x| T::f(x).to()));
            // Per axis, what was asked beyond the tolerance.
            let near = |j: usize, x: f64| (got[j] - x).abs() <= 20.0 * slack * range[j];
            for (j, flagged) in [mix.saturation.thrust, mix.saturation.roll, mix.saturation.pitch, mix.saturation.yaw]
                .into_iter()
                .enumerate()
            {
                assert_eq!(flagged, (got[j] - w[j]).abs() > slack * range[j], "axis {j} flag");
            }
            // Roll and pitch: one fraction k in [0, 1] for both.
            let k = (if w.y.abs() > w.z.abs() { got.y / w.y } else { got.z / w.z }).clamp(0.0, 1.0);
            assert!(near(1, k * w.y) && near(2, k * w.z), "ratio: {got} vs {w}");
            if symmetric {
                let p = m.inverse().map(Float::to) * Vector4::new(0.0, w.y, w.z, 0.0);
                let most = ((hi - lo) / (p.max() - p.min())).min(1.0);
                assert!(near(1, most * w.y) && near(2, most * w.z), "k = {k}, most {most}: {got} vs {w}");
            }
            // Yaw: a fraction in [0, 1].
            let f = (got.w / w.w).clamp(0.0, 1.0);
            assert!(near(3, f * w.w), "f = {f}: {got} vs {w}");
            // A cut leaves some rotor on a limit (on the lopsided frame roll
            // and pitch are fitted without the yaw, which might have made room).
            let on_limit =
                speeds.iter().any(|&s| (s - lo).abs() <= 1e-4 * (hi - lo) || (s - hi).abs() <= 1e-4 * (hi - lo));
            let s = mix.saturation;
            if s.thrust || s.yaw || (symmetric && s.any()) {
                assert!(on_limit, "{mix:?}");
            }
        }
    }
}
for_both_floats!(random_wrenches_stay_in_bounds);

/// Non-finite wrenches give rotors in range and flags, no panic; an
/// infinite torque does not cost the thrust.
fn non_finite_wrenches<T: Float>() {
    let m = mixer(&Airframe::<T>::quadx_1kg());
    let (lo, hi) = limits(&m);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for axis in 0..4 {
            let mut w = [9.81, 0.1, -0.1, 0.01];
            w[axis] = bad;
            let mix = m.mix(&v4(w));
            assert!(mix.speeds_squared.iter().all(|s| s.to() >= lo && s.to() <= hi), "{bad} on {axis}: {mix:?}");
            assert!(mix.saturation.any());
            // An axis that overflowed is dropped; the thrust is kept.
            if axis > 0 && bad.is_infinite() {
                assert!((mix.wrench.x.to() - 9.81).abs() < 1e-4, "{mix:?}");
            }
        }
    }
}
for_both_floats!(non_finite_wrenches);

/// On the paper's plus frame the delivered-wrench flags never claim more
/// than the rotor rule (`Saturation::of_rotors`: rotors 2, 4 roll, 1, 3
/// pitch, any thrust and yaw), and where one rotor pair alone is cut they
/// agree on roll and pitch.
fn plus_frame_agrees_with_the_rotor_rule<T: Float>() {
    let m = mixer(&Airframe::<T>::paper());
    let (_, hi) = limits(&m);
    let (b, l, weight) = (3.13e-5, 0.23, 0.65 * 9.81);
    let most = b * l * hi;
    // The rotor rule asks which rotors' commands changed; a change by
    // rounding (the desaturated path recomputes every rotor) is none.
    let rule = |w: [f64; 4]| {
        let mix = m.mix(&v4(w));
        let unchanged = |c: T, u: T| if (c - u).abs().to() <= 1e2 * T::EPS * hi { u } else { c };
        let commanded = mix.speeds_squared.zip_map(&mix.unclipped, unchanged);
        (mix.saturation, Saturation::of_rotors(&mix.unclipped, &commanded))
    };
    let (mine, rotors) = rule([weight, 0.1 * most, -0.2 * most, 1e-4]);
    assert_eq!((mine, rotors), (Saturation::NONE, Saturation::NONE));
    let (mine, rotors) = rule([weight, 2.0 * most, 0.0, 0.0]);
    assert!(mine.roll && rotors.roll && !mine.pitch && !rotors.pitch, "{mine:?} {rotors:?}");
    let (mine, rotors) = rule([weight, 0.0, -3.0 * most, 0.0]);
    assert!(mine.pitch && rotors.pitch && !mine.roll && !rotors.roll, "{mine:?} {rotors:?}");
    let mut rng = Uniform(5);
    for _ in 0..20_000 {
        let w = [
            rng.between(0.0, 1.2) * 4.0 * b * hi,
            rng.between(-2.0, 2.0) * most,
            rng.between(-2.0, 2.0) * most,
            rng.between(-2.0, 2.0) * 7.5e-7 * hi,
        ];
        let (mine, rotors) = rule(w);
        for (a, r) in
            [(mine.thrust, rotors.thrust), (mine.roll, rotors.roll), (mine.pitch, rotors.pitch), (mine.yaw, rotors.yaw)]
        {
            assert!(!a || r, "{w:?}: {mine:?} beyond {rotors:?}");
        }
    }
}
for_both_floats!(plus_frame_agrees_with_the_rotor_rule);

// ---------------------------------------------------------------- refusals

fn refused<T: Float>(a: &Airframe<T>) -> (&'static str, f64) {
    let e = a.validate().unwrap_err();
    assert_eq!(Mixer::new(a).unwrap_err().to_string(), e.to_string());
    match e {
        Error::InvalidParameter { name, value, .. } => (name, value),
        other => panic!("{other:?}"),
    }
}

fn every_refusal_names_its_field<T: Float>() {
    for a in presets::<T>() {
        assert_eq!(a.validate(), Ok(()));
    }
    let base = Airframe::<T>::quadx_1kg();
    let at = |x: f64, y: f64| Vector3::new(T::f(x), T::f(y), T::zero());
    let with = |f: &dyn Fn(&mut Airframe<T>)| {
        let mut a = base;
        f(&mut a);
        a
    };
    // All four rotors on one line: no roll torque at all.
    let (name, value) = refused(&with(&|a| {
        for (r, x) in a.rotors.iter_mut().zip([0.2, 0.1, -0.1, -0.2]) {
            r.position = at(x, 0.0);
        }
    }));
    assert_eq!(name, "rotors");
    assert!(value > 1e6, "{value}");
    // All spins alike: the yaw row is the thrust row scaled.
    assert_eq!(refused(&with(&|a| a.rotors.iter_mut().for_each(|r| r.spin = T::one()))).0, "rotors");
    // Nearly on one line: condition far beyond 1e6 (1e-9 m off the x axis).
    let (name, value) = refused(&with(&|a| {
        for (r, (x, y)) in a.rotors.iter_mut().zip([(0.2, 1e-9), (0.1, -1e-9), (-0.1, -1e-9), (-0.2, 1e-9)]) {
            r.position = at(x, y);
        }
    }));
    assert_eq!(name, "rotors");
    assert!(value > 1e6, "{value}");
    // Just beyond the bound: arm 1e-7 m, the roll rows 1e-7 of the thrust row.
    let (name, value) = refused(&with(&|a| a.rotors = scaled_x(a, 1e-7)));
    assert_eq!(name, "rotors");
    assert!(value > 1e6 && value < 1e8, "{value}");
    // ... and a frame of 1 mm arms is fine (condition ≈ 1e3).
    assert_eq!(with(&|a| a.rotors = scaled_x(a, 1e-3)).validate(), Ok(()));
    // Every rotor ahead of the centre of mass: no level hover.
    let (name, value) = refused(&with(&|a| {
        for (r, (x, y)) in a.rotors.iter_mut().zip([(0.3, 0.17), (0.3, -0.17), (0.05, -0.17), (0.05, 0.17)]) {
            r.position = at(x, y);
        }
    }));
    assert_eq!(name, "rotors");
    assert!(value < 0.0, "{value}");
    assert_eq!(
        refused(&with(&|a| a.rotors[2].position = Vector3::new(T::zero(), T::zero(), T::f(0.05)))).0,
        "rotor.position"
    );
    assert_eq!(refused(&with(&|a| a.rotors[1].position.y = T::f(f64::NAN))).0, "rotor.position");
    assert_eq!(refused(&with(&|a| a.rotors[2].spin = T::f(0.5))), ("rotor.spin", 0.5));
    assert_eq!(refused(&with(&|a| a.rotors[0].spin = T::zero())).0, "rotor.spin");
    assert_eq!(refused(&with(&|a| a.thrust_coefficient = T::zero())).0, "thrust_coefficient");
    assert_eq!(refused(&with(&|a| a.thrust_coefficient = T::f(-5e-6))).0, "thrust_coefficient");
    assert_eq!(refused(&with(&|a| a.moment_coefficient = T::zero())).0, "moment_coefficient");
    // Hover at 700.4 rad/s: Ωmax 700 cannot lift it.
    assert_eq!(refused(&with(&|a| a.max_rotor_speed = T::f(700.0))), ("max_rotor_speed", T::f(700.0).to()));
    assert_eq!(refused(&with(&|a| a.min_rotor_speed = T::f(750.0))).0, "min_rotor_speed");
    assert_eq!(refused(&with(&|a| a.min_rotor_speed = T::f(1000.0))).0, "min_rotor_speed");
    assert_eq!(refused(&with(&|a| a.min_rotor_speed = T::f(-1.0))).0, "min_rotor_speed");
    assert_eq!(refused(&with(&|a| a.rotor_drag = T::f(-1e-6))).0, "rotor_drag");
    assert_eq!(refused(&with(&|a| a.induced_drag = T::f(-1e-6))).0, "induced_drag");
    assert_eq!(refused(&with(&|a| a.translational_lift = T::f(-1e-6))).0, "translational_lift");
    assert_eq!(refused(&with(&|a| a.flapping = T::f(-1e-6))).0, "flapping");
    assert_eq!(refused(&with(&|a| a.parasitic_drag.y = T::f(-0.01))).0, "parasitic_drag");
    assert_eq!(refused(&with(&|a| a.motor_time_constant = T::f(-0.01))).0, "motor_time_constant");
    assert_eq!(refused(&with(&|a| a.rotor_inertia = T::f(-1e-6))).0, "rotor_inertia");
    assert_eq!(refused(&with(&|a| a.mass = T::f(f64::NAN))).0, "mass");
    assert_eq!(refused(&with(&|a| a.mass = T::zero())).0, "mass");
    assert_eq!(refused(&with(&|a| a.inertia.z = T::f(-0.03))).0, "inertia");
    assert_eq!(refused(&with(&|a| a.gravity = T::f(f64::INFINITY))).0, "gravity");
}
for_both_floats!(every_refusal_names_its_field);

/// The X frame of `a` with its hubs at (±d, ±d).
fn scaled_x<T: Float>(a: &Airframe<T>, d: f64) -> [Rotor<T>; 4] {
    let mut rotors = a.rotors;
    for r in &mut rotors {
        r.position = r.position.map(|x| x.signum() * T::f(d));
        r.position.z = T::zero();
    }
    rotors
}
