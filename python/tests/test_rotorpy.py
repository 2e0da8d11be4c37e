"""safb.integrations.rotorpy against rotorpy's own code: the airframe's allocation, hover and
wrench against rotorpy's Multirotor, the measurement against rotorpy's quaternion kinematics,
short flights in rotorpy's own simulate, bad input refused by name, and docs/ROTORPY.md's
example run. Skipped only when rotorpy is not installed (scripts/test.sh installs it)."""

import copy
import math
import pathlib
import re

import numpy as np
import pytest

rotorpy = pytest.importorskip("rotorpy")

from rotorpy.estimators.nullestimator import NullEstimator  # noqa: E402
from rotorpy.sensors.external_mocap import MotionCapture  # noqa: E402
from rotorpy.sensors.imu import Imu  # noqa: E402
from rotorpy.simulate import simulate  # noqa: E402
from rotorpy.trajectories.hover_traj import HoverTraj  # noqa: E402
from rotorpy.vehicles.crazyflie_params import quad_params as crazyflie  # noqa: E402
from rotorpy.vehicles.hummingbird_params import quad_params as hummingbird  # noqa: E402
from rotorpy.vehicles.multirotor import Multirotor, quat_dot  # noqa: E402
from rotorpy.wind.default_winds import NoWind  # noqa: E402
from rotorpy.world import World  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

import safb  # noqa: E402
from safb.integrations.rotorpy import (  # noqa: E402
    PidController,
    TrackingController,
    airframe_from_quad_params,
    measurement,
)

DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "ROTORPY.md"
RATE = 500.0


def skewed(params):
    """An asymmetric quadrotor (every rotor somewhere else, spins as given), so that a rotor
    misnumbered or a sign flipped cannot pass by symmetry."""
    p = copy.deepcopy(params)
    d = 0.05
    p["rotor_pos"] = {
        "r1": d * np.array([1.0, 0.8, 0.0]),
        "r2": d * np.array([0.9, -1.1, 0.0]),
        "r3": d * np.array([-1.2, -0.7, 0.0]),
        "r4": d * np.array([-0.8, 1.3, 0.0]),
    }
    return p


@pytest.mark.parametrize(
    "params", [crazyflie, hummingbird, skewed(crazyflie)], ids=["crazyflie", "hummingbird", "skewed"]
)
def test_allocation_is_rotorpys(params):
    """safb's A equals rotorpy's k_eta·f_to_TM, rotor for rotor (numbering, lever signs, yaw sign)."""
    a = airframe_from_quad_params(params)
    m = Multirotor(params)
    np.testing.assert_allclose(a.allocation, m.k_eta * m.f_to_TM, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("params", [crazyflie, skewed(crazyflie)], ids=["crazyflie", "skewed"])
def test_wrench_of_rotor_speeds_is_rotorpys(params):
    """Uneven rotor speeds at rest: safb's wrench A·Ω² is rotorpy's body wrench (its own
    thrust cross products and rotor_dir·k_m Ω² yaw), force along z and all three moments."""
    a = airframe_from_quad_params(params)
    m = Multirotor(params, aero=False)
    speeds = np.array([1500.0, 1900.0, 1700.0, 2100.0])
    force, moment = m.compute_body_wrench(np.zeros(3), speeds, np.zeros(3))
    w = a.wrench_of(speeds)
    np.testing.assert_allclose(w, [force[2], *moment], rtol=1e-12, atol=1e-18)


def test_hover_is_rotorpys():
    """The hover speed, and the mixer's answer for the hover wrench, are rotorpy's own."""
    a = airframe_from_quad_params(crazyflie)
    m = Multirotor(crazyflie, control_abstraction="cmd_ctbm")
    weight = crazyflie["mass"] * 9.81
    assert a.hover_rotor_speed == pytest.approx(math.sqrt(weight / (4 * crazyflie["k_eta"])), rel=1e-12)
    wrench = np.array([weight, 2e-6, -1e-6, 3e-7])
    mix = a.mix(wrench)
    theirs = m.get_cmd_motor_speeds({}, {"cmd_thrust": wrench[0], "cmd_moment": wrench[1:]})
    np.testing.assert_allclose(mix.rotor_speeds, theirs, rtol=1e-9)
    np.testing.assert_allclose(mix.wrench, wrench, rtol=1e-9, atol=1e-15)
    assert not any(mix.saturation.values())


def test_the_rules_gains_and_limits_are_the_airframes():
    """The law gets the airframe's rule (0.72/τ_m = 10 rad/s for the Crazyflie's 72 ms motors) and limit."""
    controller = TrackingController(crazyflie, initial_position=[0.0, 0.0, 1.0])
    g = controller.tracking.gains
    assert g == airframe_from_quad_params(crazyflie).tracking_gains()
    assert g.roll["c1"] == pytest.approx(10.0)
    assert controller.tracking.params.max_rotor_speed == crazyflie["rotor_speed_max"]
    assert controller.tracking.params.arm_length == pytest.approx(0.043 / math.sqrt(2))


def test_measurement_against_rotorpys_kinematics():
    """Angles as scipy's Z-Y-X Euler angles of rotorpy's [i, j, k, w] quaternion; Euler rates as
    the finite difference of those angles along rotorpy's own q̇ = quat_dot(q, ω)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = Rotation.from_euler("ZYX", rng.uniform([-3, -1.2, -1.2], [3, 1.2, 1.2])).as_quat()
        w = rng.normal(size=3)
        state = {"x": rng.normal(size=3), "v": rng.normal(size=3), "q": q, "w": w}
        x = measurement(state)
        psi, theta, phi = Rotation.from_quat(q).as_euler("ZYX")
        np.testing.assert_allclose([x[0], x[2], x[4]], [phi, theta, psi], atol=1e-12)
        h = 1e-7
        q2 = q + h * quat_dot(q, w)
        psi2, theta2, phi2 = Rotation.from_quat(q2 / np.linalg.norm(q2)).as_euler("ZYX")
        rates = (np.array([phi2, theta2, psi2]) - [phi, theta, psi]) / h
        np.testing.assert_allclose([x[1], x[3], x[5]], rates, atol=1e-5)
        np.testing.assert_array_equal(x[[8, 10, 6]], state["x"])
        np.testing.assert_array_equal(x[[9, 11, 7]], state["v"])


def fly(trajectory, t_final, start, abstraction, law=TrackingController):
    hover = math.sqrt(crazyflie["mass"] * 9.81 / (4 * crazyflie["k_eta"]))
    initial = {
        "x": start,
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }
    vehicle = Multirotor(crazyflie, initial_state=initial, control_abstraction=abstraction, aero=True)
    controller = law(crazyflie, initial_position=start, dt=1 / RATE)
    out = simulate(
        World.empty((-5, 5, -5, 5, -5, 5)),
        initial,
        vehicle,
        controller,
        trajectory,
        NoWind(),
        Imu(p_BS=np.zeros(3), R_BS=np.eye(3), sampling_rate=RATE),
        MotionCapture(sampling_rate=RATE, with_artifacts=False),
        NullEstimator(),
        t_final,
        1 / RATE,
        0.25,
        False,
        terminate=False,
    )
    t, state, control, flat = out[0], out[1], out[2], out[3]
    return t, np.linalg.norm(state["x"] - flat["x"], axis=1), state, control


@pytest.mark.parametrize("abstraction", ["cmd_motor_speeds", "cmd_ctbm"])
def test_hover_in_rotorpys_simulate(abstraction):
    """Started at the set-point at rest on hover speeds, rotorpy's plant and the law's model agree
    (no drag at rest, Euler rates equal body rates at zero rate, the mixer inverts rotorpy's
    allocation): nothing pushes the vehicle off, so the error stays at rounding level. The bound,
    1 mm over 0.5 s, is what a 2 % thrust error would cost, ½·0.02·g·0.5² = 2.5 cm open loop,
    cut by ten by the loop's reaction; a sign or scale slip anywhere in the chain breaks it."""
    _, err, _, control = fly(HoverTraj(x0=np.array([0.0, 0.0, 1.0])), 0.5, np.array([0.0, 0.0, 1.0]), abstraction)
    assert err.max() < 1e-3
    assert np.abs(control["cmd_q"][:, :3]).max() < 1e-3  # a level attitude set-point, [i, j, k, w]


def test_the_pid_hovers_in_rotorpys_simulate():
    """safb's PID through the same adapter, on §9.4's PID gains of the airframe: the same hover,
    the same bound as the tracking law's."""
    controller = PidController(crazyflie, initial_position=[0.0, 0.0, 1.0])
    assert controller.pid.gains == airframe_from_quad_params(crazyflie).pid_gains()
    _, err, _, _ = fly(
        HoverTraj(x0=np.array([0.0, 0.0, 1.0])), 0.5, np.array([0.0, 0.0, 1.0]), "cmd_ctbm", PidController
    )
    assert err.max() < 1e-3


def test_control_dict_has_se3s_keys():
    """Every key rotorpy's SE3Control returns, with its shape."""
    from rotorpy.controllers.quadrotor_control import SE3Control

    traj = HoverTraj(x0=np.array([0.0, 0.0, 1.0]))
    state = {
        "x": np.array([0.0, 0.0, 1.0]),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "rotor_speeds": np.full(4, 1788.5),
    }
    theirs = SE3Control(crazyflie).update(0.0, state, traj.update(0.0))
    ours = TrackingController(crazyflie, initial_position=[0.0, 0.0, 1.0]).update(0.0, state, traj.update(0.0))
    pid = PidController(crazyflie, initial_position=[0.0, 0.0, 1.0]).update(0.0, state, traj.update(0.0))
    assert set(ours) == set(theirs) == set(pid)
    for k in theirs:
        assert np.shape(ours[k]) == np.shape(theirs[k]), k
    assert ours["cmd_thrust"] == pytest.approx(crazyflie["mass"] * 9.81, rel=0.02)


def test_cmd_ctbm_and_cmd_motor_speeds_agree_and_restore():
    """Rolled 0.1 rad and yawing over a hover set-point: rotorpy's own allocation of cmd_thrust and
    cmd_moment gives back cmd_motor_speeds (the two abstractions fly the same), and the moment
    rolls the vehicle back (τx < 0 for φ > 0) and brakes the yaw rate (τz < 0 for r > 0)."""
    traj = HoverTraj(x0=np.array([0.0, 0.0, 1.0]))
    q = Rotation.from_euler("ZYX", [0.0, 0.0, 0.1]).as_quat()
    state = {
        "x": np.array([0.0, 0.0, 1.0]),
        "v": np.zeros(3),
        "q": q,
        "w": np.array([0.0, 0.0, 0.5]),
        "rotor_speeds": np.full(4, 1788.5),
    }
    ours = TrackingController(crazyflie, initial_position=[0.0, 0.0, 1.0]).update(0.0, state, traj.update(0.0))
    theirs = Multirotor(crazyflie, control_abstraction="cmd_ctbm").get_cmd_motor_speeds(state, ours)
    np.testing.assert_allclose(theirs, ours["cmd_motor_speeds"], rtol=1e-9)
    assert ours["cmd_moment"][0] < 0 and ours["cmd_moment"][2] < 0


@pytest.mark.parametrize("key", ["x", "v", "q", "w"])
def test_state_missing_a_key_is_refused_by_name(key):
    state = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3)}
    del state[key]
    with pytest.raises(ValueError, match=f"missing '{key}'"):
        measurement(state)


def test_non_unit_quaternion_is_refused():
    state = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.01]), "w": np.zeros(3)}
    with pytest.raises(ValueError, match=r"rotorpy state: quaternion: .* unit quaternion"):
        measurement(state)
    with pytest.raises(ValueError, match=r"rotorpy state: body_rates\[1\] is NaN"):
        measurement({**state, "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.array([0.0, np.nan, 0.0])})


@pytest.mark.parametrize(
    ("key", "value", "name"),
    [("mass", 0.0, "mass"), ("mass", -0.03, "mass"), ("Ixx", 0.0, "inertia"), ("Izz", -1e-5, "inertia")],
)
def test_quad_params_non_positive_mass_or_inertia_refused_by_name(key, value, name):
    with pytest.raises(ValueError, match=f"quad_params: invalid {name}"):
        airframe_from_quad_params({**crazyflie, key: value})


def test_quad_params_other_refusals():
    with pytest.raises(ValueError, match="missing 'k_eta'"):
        airframe_from_quad_params({k: v for k, v in crazyflie.items() if k != "k_eta"})
    with pytest.raises(ValueError, match="Ixy"):
        airframe_from_quad_params({**crazyflie, "Ixy": 1e-7})
    with pytest.raises(ValueError, match="4"):
        airframe_from_quad_params({**crazyflie, "num_rotors": 6})


def test_airframe_round_trips_with_rotorpys_coefficients():
    a = airframe_from_quad_params(crazyflie)
    assert safb.Airframe(**a.to_dict()) == a
    d = a.to_dict()
    pairs = {
        "thrust_coefficient": "k_eta",
        "moment_coefficient": "k_m",
        "rotor_drag": "k_d",
        "induced_drag": "k_z",
        "translational_lift": "k_h",
        "flapping": "k_flap",
        "motor_time_constant": "tau_m",
        "min_rotor_speed": "rotor_speed_min",
        "max_rotor_speed": "rotor_speed_max",
        "mass": "mass",
    }
    assert {k: d[k] for k in pairs} == {k: crazyflie[v] for k, v in pairs.items()}
    assert d["inertia"] == [crazyflie["Ixx"], crazyflie["Iyy"], crazyflie["Izz"]]
    assert d["parasitic_drag"] == [crazyflie["c_Dx"], crazyflie["c_Dy"], crazyflie["c_Dz"]]
    assert "Airframe(mass=0.03" in repr(a)


def test_the_docs_example_runs(capsys):
    """docs/ROTORPY.md's flight: from rest onto a 1 m circle at 0.2 Hz (1.26 m/s), 1.5 s. The
    reference leaves at v, and a vehicle that can accelerate at a = g·tan(tilt_max) = 6.0 m/s²
    at best trails it by v²/(2a) = 13 cm; before it tilts, it trails by v times the command
    filter's lag 2ζ/ωn and the motors' τ_m (133 and 72 ms: 26 cm more). By 1.5 s the loop
    must have closed the gap to under 5 cm, within the 40° tilt of issue 26's targets."""
    block = re.search(r"## A flight\n.*?```python\n(.*?)```", DOCS.read_text(encoding="utf-8"), re.S)
    assert block is not None, "docs/ROTORPY.md lost its example"
    ns: dict = {}
    exec(compile(block.group(1), "docs/ROTORPY.md", "exec"), ns)  # noqa: S102
    assert re.fullmatch(r"RMS \d+\.\d cm\n", capsys.readouterr().out)
    error, q = ns["error"], ns["result"]["state"]["q"]
    v = 2 * math.pi * 0.2
    gains = airframe_from_quad_params(crazyflie).tracking_gains()
    a = 9.81 * math.tan(gains.tilt_max)
    lag = 2 * gains.command_filter_zeta / gains.command_filter_omega + crazyflie["tau_m"]
    assert error.max() < v * lag + v**2 / (2 * a)
    assert error[-1] < 0.05
    assert np.degrees(np.arccos(1 - 2 * (q[:, 0] ** 2 + q[:, 1] ** 2))).max() < 40.0
