"""Scenario.with_overrides: values set by dotted path (the core's one function),
the same scenario as the keywords build, and refusals that name the path."""

import pytest

import safb

BASE = safb.Scenario(controller="tracking", duration=0.3)


def test_paths_set_what_the_keywords_set():
    s = BASE.with_overrides(
        {
            "controller": "pid",
            "plant.mass": 0.8,
            "tracking_gains.roll.c1": 12.0,
            "initial_state.attitude[0]": 0.1,
            "noise.seed": 2**64 - 1,
            "disturbance.force": [0.1, 0.0, 0.0],
        }
    )
    want = BASE.replace(
        controller="pid",
        plant=dict(BASE.plant, mass=0.8),
        tracking_gains=BASE.tracking_gains.replace(roll=dict(BASE.tracking_gains.roll, c1=12.0)),
        initial_state=safb.State(attitude=[0.1, 0.0, 0.0]),
        noise=dict(BASE.noise, seed=2**64 - 1),
        disturbance=dict(BASE.disturbance, force=[0.1, 0.0, 0.0]),
    )
    assert s == want
    assert BASE.with_overrides({}) == BASE
    t = BASE.with_overrides({"params.thrust_to_weight": 2.5})
    assert t.params == BASE.params.with_thrust_to_weight(2.5)


@pytest.mark.parametrize(
    "changes, named",
    [
        ({"plant.mas": 0.6}, "`plant.mas`: unknown field `mas` in `plant`"),
        ({"plnt.mass": 0.6}, "`plnt.mass`: unknown field `plnt`"),
        ({"initial_state.attitude[3]": 0.1}, "`initial_state.attitude[3]`: index [3] is out of range"),
        ({"plant.mass": -1.0}, "`plant.mass` = -1.0: "),
        ({"plant.mass": 0.7, "duration": -1.0}, "`duration` = -1.0: "),
        ({"noise.angle": float("nan")}, "`noise.angle` is NaN: every value must be finite"),
        ({"controller": "lqr"}, '`controller` = "lqr": '),
    ],
)
def test_a_refusal_names_the_path(changes, named):
    with pytest.raises(ValueError) as e:
        BASE.with_overrides(changes)
    assert named in str(e.value)


def test_a_refused_reference_or_type_names_the_path():
    with pytest.raises(ValueError, match=r"^`reference.shaping.omega_n` = -1.0: "):
        BASE.with_overrides({"reference.shaping.omega_n": -1.0})
    with pytest.raises(TypeError, match=r"^`plant\.mass`"):
        BASE.with_overrides({"plant.mass": object()})
