"""Every float argument of the public entry points names itself when refused
(issue 27: ``Params(mass=True)`` said "a float argument must be a float").

Each case passes a bool (a float's look-alike that must not become 1.0) and a
str to one argument and asserts the message names that argument."""

import numpy as np
import pytest

import safb
from safb._safb import VecQuadrotor, study_scenario

X = np.zeros(12)
U = np.array([0.65 * 9.81, 0.0, 0.0, 0.0])
PARAM_FIELDS = [f for f in safb.Params().to_dict() if f != "max_rotor_speed"]


def _hover():
    return safb.Scenario(controller="tracking", duration=1.0)


# (the argument's name as the message must spell it, a call taking the bad value)
CASES = [
    *[(f, lambda v, f=f: safb.Params(**{f: v})) for f in PARAM_FIELDS],
    ("max_rotor_speed", lambda v: safb.Params(max_rotor_speed=v)),
    ("params.mass", lambda v: safb.Params().replace(mass=v)),
    ("ratio", lambda v: safb.Params().with_thrust_to_weight(v)),
    *[(f, lambda v, f=f: safb.Setpoint(**{f: v})) for f in ("roll", "pitch", "yaw", "altitude")],
    ("duration", lambda v: safb.Scenario(duration=v)),
    ("dt", lambda v: safb.Scenario(dt=v)),
    ("duration", lambda v: safb.Scenario().replace(duration=v)),
    ("plant.mass", lambda v: safb.Scenario(plant={"mass": v})),
    ("noise.angle", lambda v: safb.Scenario(noise={"angle": v})),
    ("disturbance.start_time", lambda v: safb.Scenario(disturbance={"start_time": v})),
    ("dt", lambda v: safb.Scenario().replace(dt=v)),
    ("omega_r", lambda v: safb.Quadrotor().derivative(X, U, omega_r=v)),
    ("omega_r", lambda v: safb.Quadrotor().step(X, U, omega_r=v)),
    ("dt", lambda v: safb.Quadrotor().step(X, U, dt=v)),
    ("s5_duration", lambda v: study_scenario("S5", controller="pid", s5_duration=v)),
    *[
        (name, lambda v, name=name: VecQuadrotor(_hover(), 1, **{name: v}))
        for name in (
            "residual_scale",
            "alive_bonus",
            "position_weight",
            "velocity_weight",
            "effort_weight",
            "crash_penalty",
        )
    ],
    ("bounds", lambda v: VecQuadrotor(_hover(), 1, bounds=(v, 5.0, 5.0))),
    ("dt", lambda v: safb.AdaptiveBackstepping(dt=v)),
    ("omega_r", lambda v: safb.AdaptiveBackstepping().command(X, omega_r=v)),
    ("omega_r", lambda v: safb.AdaptiveBackstepping().update(X, omega_r=v)),
    ("dt", lambda v: safb.Tracking(dt=v)),
    ("t", lambda v: safb.Tracking().command(v, X)),
    ("omega_r", lambda v: safb.Tracking().command(0.0, X, omega_r=v)),
    ("t", lambda v: safb.Tracking().update(v, X)),
    ("omega_r", lambda v: safb.Tracking().update(0.0, X, omega_r=v)),
    ("t", lambda v: safb.Tracking().reference_position(v)),
    ("dt", lambda v: safb.Pid(dt=v)),
    ("t", lambda v: safb.Pid().command(v, X)),
    ("omega_r", lambda v: safb.Pid().command(0.0, X, omega_r=v)),
    ("t", lambda v: safb.Pid().update(v, X)),
    ("t", lambda v: safb.Pid().reference_position(v)),
]


def _ids(cases):
    return [f"{name}-{i}" for i, (name, _) in enumerate(cases)]


@pytest.mark.parametrize("bad", [True, np.True_, "1.0"], ids=["bool", "numpy-bool", "str"])
@pytest.mark.parametrize("name, call", CASES, ids=_ids(CASES))
def test_a_refused_float_names_its_argument(name, call, bad):
    with pytest.raises(TypeError) as e:
        call(bad)
    message = str(e.value)
    assert name.rsplit(".", 1)[-1] in message, message
    assert "a float argument" not in message


@pytest.mark.parametrize("name, call", CASES, ids=_ids(CASES))
def test_the_same_call_takes_a_float(name, call):
    """The cases call what they mean to: a good value is not refused as a type."""
    good = 5.0 if name == "bounds" else 0.5
    try:
        call(good)
    except TypeError as e:  # pragma: no cover - the case is wrong
        pytest.fail(f"{name}={good}: {e}")
    except ValueError:
        pass  # a value outside the argument's domain (e.g. s5_duration) is another refusal
