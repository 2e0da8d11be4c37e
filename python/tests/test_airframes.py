"""Real airframes from Python (MODEL.md §9): a rigid-body scenario with a user's rotors, the gain
rule, the schedule, and what is refused."""

import math

import pytest

import safb

X_ROTORS = [
    {"position": [0.17, 0.17, 0.0], "spin": 1.0},
    {"position": [0.17, -0.17, 0.0], "spin": -1.0},
    {"position": [-0.17, -0.17, 0.0], "spin": 1.0},
    {"position": [-0.17, 0.17, 0.0], "spin": -1.0},
]


def rigid(**changes):
    base = {
        "controller": "tracking",
        "duration": 3.0,
        "plant": {"model": "rigid_body"},
        "airframe": {"preset": "quadx_1kg"},
        "initial_state": safb.State(position=[0.0, 0.0, 1.0]),
    }
    base.update(changes)
    return safb.Scenario(**base)


def test_a_users_rotors_fly_as_the_preset_they_copy():
    """Four rotors given by hand at quadx_1kg's own positions: the same run, bit for bit."""
    preset = safb.simulate(rigid())
    own = safb.simulate(rigid(airframe={"preset": "quadx_1kg", "rotor": X_ROTORS}))
    assert (own.x == preset.x).all()
    assert abs(own.x[-1, 6] - 1.0) < 1e-3  # still hovering at 1 m


def test_the_rigid_body_is_not_the_paper_plant():
    """On a tilting flight the two plants differ (X frame, drag, lag), and the scenario says which it is."""
    circle = {"kind": "circle", "centre": [0.0, 0.0, 1.0], "radius": 1.0, "omega": 1.0}
    s = rigid(reference=circle, initial_state=safb.State(position=[1.0, 0.0, 1.0]))
    paper = s.replace(plant=None, airframe=None)
    assert s.plant["model"] == "rigid_body" and paper.plant["model"] == "paper"
    a, b = safb.simulate(s), safb.simulate(paper)
    assert a.metrics["position_rms"] < 0.2 and b.metrics["position_rms"] < 0.2
    assert abs(a.x[-1] - b.x[-1]).max() > 1e-3


def test_gain_rule():
    """`auto` takes §9.4's rule of the airframe on a rigid body; `given` the tracking_gains as they are."""
    step = {"kind": "setpoint", "position": [1.0, 0.0, 1.0]}
    auto = safb.simulate(rigid(reference=step))
    given = safb.simulate(rigid(reference=step, gain_rule="given"))
    assert rigid().gain_rule == "auto" and rigid(gain_rule="given").gain_rule == "given"
    assert not (auto.u == given.u).all()
    with pytest.raises(ValueError, match="gain_rule"):
        rigid(gain_rule="tuned")


def test_schedule_moves_the_true_vehicle():
    """A payload picked up at 1 s: the altitude dips after it, not before."""
    s = rigid(plant={"model": "rigid_body", "schedule": {"start": 1.0, "mass": 1.3}})
    r = safb.simulate(s)
    z = r.x[:, 6]
    before, after = z[r.t < 1.0], z[(r.t > 1.0) & (r.t < 2.0)]
    assert abs(before - 1.0).max() < 1e-6
    assert after.min() < 1.0 - 0.01
    assert s.true_estimates[9] == pytest.approx(1.0)  # scored against the vehicle before the pick-up
    with pytest.raises(ValueError, match=r"schedule\.mass"):
        rigid(plant={"model": "rigid_body", "schedule": {"mass": -1.0}})


@pytest.mark.parametrize(
    ("airframe", "field"),
    [
        ({"thrust_coefficient": 0.0}, "thrust_coefficient"),
        ({"max_rotor_speed": 100.0}, "max_rotor_speed"),
        ({"rotor_drag": -1e-6}, "rotor_drag"),
        ({"rotor": [{**r, "position": [0.0, 0.0, 0.0]} for r in X_ROTORS]}, "rotor"),
        ({"rotor": [{**r, "spin": 0.5} for r in X_ROTORS]}, "spin"),
        ({"preset": "hexa"}, "hexa"),
    ],
)
def test_bad_airframes_are_refused_by_name(airframe, field):
    # A bad value is a ValueError, an unknown preset name (not one of the type's variants) a TypeError.
    with pytest.raises((ValueError, TypeError), match=field):
        rigid(airframe={"preset": "quadx_1kg", **airframe})


def test_study_scenarios_on_every_airframe():
    for name in safb.study.AIRFRAMES:
        s = safb.study.scenario("S7", controller="tracking", airframe=name)
        r = safb.simulate(s)
        assert r.metrics["finite"]
        # MODEL.md §8 S7: the payload is back inside 2 cm within 3 s of the pick-up at 10 s.
        assert r.metrics["settling_time_band"] - 10.0 < 3.0, name
        assert math.isfinite(r.metrics["position_rms_late"])


def test_a_rigid_run_records_its_quaternion_and_body_rates():
    """The quaternion (w, x, y, z) against the recorded Euler angles through scipy's Z-Y-X
    rotation, and the body rates against W(η)⁻¹·η̇ of the recorded 12-state; None on the paper plant."""
    np = pytest.importorskip("numpy")
    rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    circle = safb.reference.Circle(centre=[0.0, 0.0, 1.0], radius=1.0, omega=1.5)
    r = safb.simulate(rigid(reference=circle, initial_state=safb.State(position=[1.0, 0.0, 1.0]), duration=2.0))
    assert r.quaternion.shape == (len(r), 4) and r.body_rates.shape == (len(r), 3)
    phi, theta, psi = r.x[:, 0], r.x[:, 2], r.x[:, 4]
    euler_rates = r.x[:, [1, 3, 5]]
    assert np.abs(r.x[:, [0, 2]]).max() > 0.05  # the circle tilts the vehicle
    # scipy's quaternions are scalar-last; "ZYX" intrinsic is R = Rz(ψ)·Ry(θ)·Rx(φ).
    expected = rotation.from_euler("ZYX", np.column_stack([psi, theta, phi])).as_quat()[:, [3, 0, 1, 2]]
    sign = np.sign(np.sum(expected * r.quaternion, axis=1))[:, None]  # q and −q are one rotation
    assert np.abs(r.quaternion - sign * expected).max() < 1e-12
    # ω = W(η)⁻¹ η̇: p = φ̇ − sθ ψ̇, q = cφ θ̇ + sφ cθ ψ̇, r = cφ cθ ψ̇ − sφ θ̇.
    pd, td, sd = euler_rates.T
    omega = np.column_stack(
        [
            pd - np.sin(theta) * sd,
            np.cos(phi) * td + np.sin(phi) * np.cos(theta) * sd,
            np.cos(phi) * np.cos(theta) * sd - np.sin(phi) * td,
        ]
    )
    assert np.abs(r.body_rates - omega).max() < 1e-10
    assert np.abs(r.body_rates).max() > 0.05
    paper = safb.simulate(safb.Scenario(controller="tracking", duration=0.1))
    assert paper.quaternion is None and paper.body_rates is None
    batch = safb.simulate_batch([rigid(duration=0.1)] * 2)
    assert batch.quaternion.shape == (2, len(batch.t), 4) and batch.body_rates.shape == (2, len(batch.t), 3)
    assert (batch[1].quaternion == batch.quaternion[1]).all()
    assert safb.SimulationResult(**r.to_dict()) == r
    with pytest.raises(ValueError, match="quaternion and body_rates"):
        safb.SimulationResult(**{**r.to_dict(), "body_rates": None})


@pytest.mark.parametrize(
    ("preset", "tau"),
    [("paper", 0.0), ("crazyflie", 0.072), ("quadx_1kg", 0.05), ("crazyflie", 0.2)],
)
def test_altitude_rule(preset, tau):
    """§9.4's altitude channel: §6.4's (c1 = c2 = 2, kI = 1, ks = 0.2) time-scaled by
    a = min(2 √(T/W − 1), 2 · 0.72/(10 τ_m)); the PID's z by min(1, 0.72/(10 τ_m))."""
    a = safb.Airframe(preset=preset, motor_time_constant=tau)
    tw = a.max_thrust / (a.to_dict()["mass"] * a.to_dict()["gravity"])
    scale = 2.0 * math.sqrt(tw - 1.0)
    pid_scale = 1.0
    if tau > 0.0:
        scale = min(scale, 2.0 * 0.072 / tau)
        pid_scale = min(1.0, 0.072 / tau)
    alt = a.tracking_gains().altitude
    assert alt["c1"] == pytest.approx(2.0 * scale, rel=1e-12)
    assert alt["c2"] == pytest.approx(2.0 * scale, rel=1e-12)
    assert alt["k_i"] == pytest.approx(scale * scale, rel=1e-12)
    assert alt["k_s"] == pytest.approx(0.2 * scale, rel=1e-12)
    assert alt["epsilon"] == 0.1
    pid = a.pid_gains()
    assert pid["position_p"][2] == pytest.approx(pid_scale, rel=1e-12)
    assert pid["velocity_i"][2] == pytest.approx(2.0 * pid_scale**2, rel=1e-12)
