"""A run records the attitude its law commanded (issue 27): `attitude_setpoint`,
(R, 3) [rad] (φ_d, θ_d, ψ_d), replayed against the law driven tick by tick."""

import pickle

import numpy as np
import pytest

import safb

CIRCLE = safb.reference.Circle(centre=[0.0, 0.0, 1.0], radius=1.0, omega=1.5)


def scenario(controller, **changes):
    return safb.Scenario(
        controller=controller,
        reference=CIRCLE,
        initial_state=safb.State(position=[1.0, 0.0, 1.0]),
        duration=2.0,
        **changes,
    )


@pytest.mark.parametrize("controller", ["tracking", "pid"])
def test_the_recorded_setpoint_is_the_laws_command_replayed(controller):
    s = scenario(controller)
    r = safb.simulate(s)
    assert r.attitude_setpoint.shape == (len(r), 3)
    if controller == "tracking":
        law = safb.Tracking(params=s.params, gains=s.tracking_gains, reference=s.reference, dt=s.dt)
    else:
        law = safb.Pid(params=s.params, gains=s.pid_gains, reference=s.reference, dt=s.dt)
    rotors = safb.Quadrotor(s.plant_params)
    for k in range(300):  # the tracking law's rotors clip over the first ticks
        cmd = law.command(r.t[k], r.x[k], omega_r=r.omega_r[k])
        np.testing.assert_array_equal(r.attitude_setpoint[k], cmd.attitude_setpoint, err_msg=f"tick {k}")
        delivered = rotors.actuate(cmd.input)
        np.testing.assert_array_equal(r.u[k], delivered.input, err_msg=f"tick {k}")  # the replay is the run
        law.adapt(cmd, delivered.input, delivered)
    # The circle tilts the commanded attitude, and the flown one follows it.
    assert np.abs(r.attitude_setpoint[:, :2]).max() > 0.05
    assert np.abs(r.attitude_setpoint[-500:, :2] - r.x[-500:, [0, 2]]).max() < 0.1


def test_the_paper_law_records_its_constant_setpoint():
    setpoint = safb.Setpoint(roll=0.1, pitch=-0.05, yaw=0.2, altitude=0.0)
    r = safb.simulate(safb.Scenario.paper(2).replace(setpoint=setpoint, duration=0.5))
    np.testing.assert_array_equal(r.attitude_setpoint, np.tile([0.1, -0.05, 0.2], (len(r), 1)))


def test_a_rigid_body_and_a_batch_record_it_too():
    rigid = scenario("tracking", plant={"model": "rigid_body"}, airframe={"preset": "crazyflie"})
    r = safb.simulate(rigid)
    assert r.attitude_setpoint.shape == (len(r), 3) and r.quaternion is not None
    assert np.abs(r.attitude_setpoint[:, :2]).max() > 0.05
    s = scenario("tracking")
    b = safb.simulate_batch([s, s.replace(reference=safb.reference.Circle(centre=[0, 0, 1], radius=0.5, omega=1.5))])
    assert b.attitude_setpoint.shape == (2, len(b.t), 3)
    np.testing.assert_array_equal(b[0].attitude_setpoint, safb.simulate(s).attitude_setpoint)
    assert not np.array_equal(b.attitude_setpoint[0], b.attitude_setpoint[1])


def test_equality_pickling_slicing_and_none():
    b = safb.simulate_batch([scenario("pid"), scenario("pid")])
    one = b[1]
    assert pickle.loads(pickle.dumps(one)) == one and pickle.loads(pickle.dumps(b)) == b
    assert b[1:].attitude_setpoint.shape == (1, len(b.t), 3)
    assert not one.attitude_setpoint.flags.writeable
    d = one.to_dict()
    assert safb.SimulationResult(**d) == one
    changed = d["attitude_setpoint"].copy()
    changed[3, 1] += 1e-9
    assert safb.SimulationResult(**{**d, "attitude_setpoint": changed}) != one
    # None: a result built without one (every law safb flies has one).
    without = safb.SimulationResult(**{**d, "attitude_setpoint": None})
    assert without.attitude_setpoint is None and without != one
    with pytest.raises(ValueError, match=rf"attitude_setpoint must have shape \[{len(one)}, 3\]"):
        safb.SimulationResult(**{**d, "attitude_setpoint": changed[:, :2]})
    bd = b.to_dict()
    assert safb.BatchResult(**{**bd, "attitude_setpoint": None}).attitude_setpoint is None
    assert safb.BatchResult(**{**bd, "attitude_setpoint": None})[0].attitude_setpoint is None
