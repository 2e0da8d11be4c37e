"""Scenario files: TOML and JSON through the core's serde derives, unknown
keys refused by name, every key optional."""

import json

import numpy as np
import pytest

import safb

TOML = """
duration = 5.0
dt = 0.002

[params]
mass = 0.7
max_rotor_speed = 320.0

[gains]
c = [0.0, 2.0, 0.0, 2.0, 0.0, 2.0, 0.0, 1.0]

[initial_state]
attitude = [0.1, -0.05, 0.2]

[setpoint]
altitude = 1.0
"""


def test_toml_partial_file():
    s = safb.Scenario.from_toml(TOML)
    assert (s.duration, s.dt, s.steps) == (5.0, 0.002, 2500)
    assert s.params == safb.Params(mass=0.7, max_rotor_speed=320.0)
    np.testing.assert_array_equal(s.gains.c, [0, 2, 0, 2, 0, 2, 0, 1])
    np.testing.assert_array_equal(s.gains.gamma, safb.Gains().gamma)  # not given: the default
    np.testing.assert_array_equal(s.initial_state.attitude, [0.1, -0.05, 0.2])
    np.testing.assert_array_equal(s.initial_state.rates, [0, 0, 0])
    assert s.setpoint == safb.Setpoint(altitude=1.0)
    assert s.initial_estimates is None


def test_empty_file_is_the_default():
    assert safb.Scenario.from_toml("") == safb.Scenario()
    assert safb.Scenario.from_json("{}") == safb.Scenario()


@pytest.mark.parametrize("figure", range(2, 11))
def test_round_trips(figure):
    s = safb.Scenario.paper(figure).replace(initial_estimates=np.linspace(1, 2, 10))
    assert safb.Scenario.from_toml(s.to_toml()) == s
    assert safb.Scenario.from_json(s.to_json()) == s


def test_load_files(tmp_path):
    (tmp_path / "a.toml").write_text(TOML)
    (tmp_path / "b.json").write_text(safb.Scenario.from_toml(TOML).to_json())
    assert safb.Scenario.load(tmp_path / "a.toml") == safb.Scenario.load(str(tmp_path / "b.json"))
    (tmp_path / "c.yaml").write_text("duration: 1")
    with pytest.raises(ValueError, match=".toml or .json"):
        safb.Scenario.load(tmp_path / "c.yaml")
    with pytest.raises(OSError):
        safb.Scenario.load(tmp_path / "missing.toml")


def test_unknown_keys_are_named():
    with pytest.raises(ValueError, match=r"unknown key `params\.mas`.*expected one of: .*gravity.*mass"):
        safb.Scenario.from_toml("[params]\nmas = 0.7\n")
    with pytest.raises(ValueError, match=r"unknown keys `durration`.*; `gains\.k`"):
        safb.Scenario.from_toml("durration = 5.0\n[gains]\nk = [1.0]\n")
    with pytest.raises(ValueError, match=r"`initial_state\.angles`"):
        safb.Scenario.from_json(json.dumps({"initial_state": {"angles": [0.1, 0, 0]}}))
    with pytest.raises(ValueError, match=r"`rotor_limit`"):
        safb.Scenario.from_json('{"rotor_limit": 300}')


def test_bad_files_say_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="invalid TOML"):
        safb.Scenario.from_toml("duration = = 1")
    with pytest.raises(ValueError, match="invalid JSON"):
        safb.Scenario.from_json("{")
    with pytest.raises(ValueError, match="in `duration`"):
        safb.Scenario.from_toml('duration = "ten"')
    with pytest.raises(ValueError, match="in `params`"):
        safb.Scenario.from_toml('[params]\nmass = "heavy"')
    with pytest.raises(ValueError, match="in `gains`"):
        safb.Scenario.from_toml("[gains]\nc = [1.0, 2.0]")
    with pytest.raises(ValueError, match="mass"):
        safb.Scenario.from_toml("[params]\nmass = -1.0")
    with pytest.raises(ValueError, match="dt"):
        safb.Scenario.from_json('{"dt": 0}')
    with pytest.raises(ValueError, match=r"`initial_state\.attitude\[0\]` is NaN"):
        safb.Scenario.from_toml("[initial_state]\nattitude = [nan, 0.0, 0.0]")
    with pytest.raises(ValueError, match="`duration` is inf"):
        safb.Scenario.from_toml("duration = inf")
    with pytest.raises(ValueError, match="a table"):
        safb.Scenario.from_json("[1, 2]")
    (tmp_path / "bad.toml").write_text("[params]\nmas = 1.0\n")
    with pytest.raises(ValueError, match=r"bad\.toml: unknown key `params\.mas`"):
        safb.Scenario.load(tmp_path / "bad.toml")
