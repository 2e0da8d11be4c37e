"""Property tests over every Python entry point: whatever the arguments —
NaN, ±Inf, subnormals, huge floats and ints, bools, wrong types, mangled
scenario documents — each call returns finite results or raises
ValueError or TypeError (SafbError is a ValueError). Never another
exception (no OverflowError, no PanicException), never a non-finite value.

The default budget is small (CI). A large run:

    HYPOTHESIS_PROFILE=scale python -m pytest python/tests/test_properties.py -q

(`HYPOTHESIS_MAX_EXAMPLES` sets the scale profile's examples per test,
default 5 000.)
"""

import json
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import safb

settings.register_profile(
    "ci", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
settings.register_profile(
    "scale",
    max_examples=int(os.environ.get("HYPOTHESIS_MAX_EXAMPLES", "5000")),
    deadline=None,
    suppress_health_check=list(HealthCheck),
    database=None,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: The metrics a run may report as NaN by definition: no rotor limit, no peak fraction.
NAN_BY_DEFINITION = {"peak_rotor_fraction"}

EDGES = [
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1e-300,
    1e300,
    -1e300,
    1.7976931348623157e308,
    -1.7976931348623157e308,
    math.nan,
    math.inf,
    -math.inf,
    1.0,
    -1.0,
    1e-3,
    0.65,
    10.0,
    1e6,
]

#: Any float, weighted towards the edges.
edgy = st.one_of(st.sampled_from(EDGES), st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
#: Mostly sensible floats, sometimes an edge (so that calls get past validation and run).
tame = st.integers(0, 19).flatmap(lambda i: edgy if i == 19 else st.floats(-2.0, 2.0))
#: What a caller might pass where a float belongs.
scalar = st.one_of(edgy, st.integers(-(10**400), 10**400), st.booleans(), st.none(), st.text(max_size=3))


def mostly(sane, wild):
    """`sane` nine times in ten, else `wild`: calls get past validation and run."""
    return st.integers(0, 9).flatmap(lambda i: wild if i == 9 else sane)


def vec(n, elements=tame):
    """n values as a list, a float64 array, a wrong length or a wrong type."""
    good = st.lists(elements, min_size=n, max_size=n)
    sane = st.one_of(good, good.map(lambda v: np.array(v, dtype=float)))
    wild = st.one_of(st.lists(elements, min_size=0, max_size=n + 2), st.lists(scalar, min_size=n, max_size=n), scalar)
    return st.integers(0, 4).flatmap(lambda i: wild if i == 4 else sane)


def assert_finite(value, path="result"):
    """Every number reachable from `value` is finite."""
    if isinstance(value, (bool, int, str, type(None))):
        return
    if isinstance(value, float):
        assert math.isfinite(value), f"{path} is {value}"
    elif isinstance(value, np.ndarray):
        if value.dtype.kind == "f":
            assert np.isfinite(value).all(), f"{path} has non-finite values"
    elif isinstance(value, dict):
        for k, v in value.items():
            if k not in NAN_BY_DEFINITION:
                assert_finite(v, f"{path}[{k!r}]")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            assert_finite(v, f"{path}[{i}]")
    elif isinstance(value, safb.SimulationResult):
        for name in ("t", "x", "u", "estimates", "omega_r", "reference", "metrics"):
            assert_finite(getattr(value, name), f"{path}.{name}")
    elif isinstance(value, safb.Actuation):
        for name in ("speeds_squared", "input", "omega_r"):
            assert_finite(getattr(value, name), f"{path}.{name}")
    elif isinstance(value, (safb.Command, safb.TrackingCommand)):
        assert_finite(value.input, f"{path}.input")
    elif isinstance(value, safb.Scenario):
        assert_finite(json.loads(value.to_json()), path)


def outcome(call):
    """`call()`'s result, checked finite; None when it raised ValueError or TypeError."""
    try:
        result = call()
    except (ValueError, TypeError):
        return None
    assert_finite(result)
    return result


# --------------------------------------------------------------------------------------------
# Construction


@given(
    fields=st.dictionaries(
        st.sampled_from(
            [
                "gravity",
                "mass",
                "arm_length",
                "inertia_x",
                "inertia_y",
                "inertia_z",
                "rotor_inertia",
                "thrust_factor",
                "drag_factor",
                "max_rotor_speed",
            ]
        ),
        scalar,
        max_size=4,
    )
)
def test_params(fields):
    p = outcome(lambda: safb.Params(**fields))
    if p is not None:
        outcome(lambda: safb.Quadrotor(p).true_estimates())
        outcome(lambda: p.with_thrust_to_weight(2.0))


#: Params' validation order and rule per field (MODEL.md §3's quantities).
PARAM_RULES = {
    "gravity": "positive",
    "mass": "invertible",
    "arm_length": "positive",
    "inertia_x": "invertible",
    "inertia_y": "invertible",
    "inertia_z": "invertible",
    "rotor_inertia": "non_negative",
    "thrust_factor": "invertible",
    "drag_factor": "invertible",
}


def _param_ok(rule, x):
    if not math.isfinite(x):
        return False
    if rule == "non_negative":
        return x >= 0
    if rule == "positive":
        return x > 0
    return x > 0 and math.isfinite(1.0 / x)


@given(
    fields=st.dictionaries(
        st.sampled_from([*PARAM_RULES, "max_rotor_speed"]),
        st.one_of(edgy, st.sampled_from([0, 0.0, 1, -1.0]), st.floats(1e-6, 1e3), st.integers(-5, 10**6)),
        max_size=4,
    )
)
def test_params_region(fields):
    """Inside the region (each field finite and > 0, rotor_inertia ≥ 0, mass,
    inertias and the rotor factors with a finite reciprocal, max_rotor_speed
    above the hover speed √(m g / 4b), every value within 1e±100 so that the
    lumped parameters of MODEL.md §2 stay normal floats) Params builds and
    holds the values; a field breaking its own rule is refused by a
    SafbError naming the first such field in validation order; between the
    two (extreme magnitudes) it builds or is refused."""
    values = {**{k: getattr(safb.Params(), k) for k in PARAM_RULES}, **{k: float(v) for k, v in fields.items()}}
    bad = [k for k, rule in PARAM_RULES.items() if not _param_ok(rule, values[k])]
    moderate = all(v == 0 or 1e-100 <= abs(v) <= 1e100 for v in map(float, fields.values()))
    if not bad and "max_rotor_speed" in fields:
        w = float(fields["max_rotor_speed"])
        hover = math.sqrt(values["mass"] * values["gravity"] / (4 * values["thrust_factor"]))
        if not (math.isfinite(w) and w > 0 and w > hover):
            bad = ["max_rotor_speed"]
    if bad:
        with pytest.raises(safb.SafbError, match=f"invalid {bad[0]} ="):
            safb.Params(**fields)
        event("refused")
    elif moderate:
        p = safb.Params(**fields)
        for k, v in fields.items():
            assert getattr(p, k) == float(v), k
        event("built")
    else:
        outcome(lambda: safb.Params(**fields))
        event("extreme")


@given(
    duration=mostly(st.sampled_from([0.05, 0.2, 0.5]), scalar),
    dt=mostly(st.sampled_from([1e-3, 1e-2, 2e-3]), scalar),
    attitude=mostly(st.lists(st.floats(-1.6, 1.6), min_size=3, max_size=3), vec(3)),
    rates=mostly(st.lists(st.floats(-50, 50), min_size=3, max_size=3), vec(3)),
    setpoint=st.lists(mostly(st.floats(-1.0, 1.0), tame), min_size=4, max_size=4),
    controller=st.sampled_from(["paper", "tracking", "pid", "nope", None]),
    mass=mostly(st.floats(0.1, 5.0), scalar),
    every=mostly(st.integers(1, 50), st.one_of(st.integers(-2, 0), st.integers(-(10**30), 10**30))),
    on_error=st.sampled_from(["raise", "truncate"]),
)
def test_scenario_and_simulate(duration, dt, attitude, rates, setpoint, controller, mass, every, on_error):
    def build():
        roll, pitch, yaw, altitude = setpoint
        return safb.Scenario(
            duration=duration,
            dt=dt,
            initial_state=safb.State(attitude=attitude, rates=rates),
            setpoint=safb.Setpoint(roll=roll, pitch=pitch, yaw=yaw, altitude=altitude),
            controller=controller,
            plant={"mass": mass},
        )

    s = outcome(build)
    event("scenario built" if s is not None else "scenario refused")
    if s is not None and s.steps <= 500:
        r = outcome(lambda: safb.simulate(s, every=every, on_error=on_error))
        event("simulated" if r is not None else "simulate refused")
        outcome(lambda: safb.simulate_batch(s, initial_states=np.zeros((2, 12)), every=every, threads=2))


# --------------------------------------------------------------------------------------------
# The laws


@given(dt=st.one_of(st.just(1e-3), scalar), x=vec(12), omega_r=st.one_of(st.just(0.0), scalar), applied=vec(4))
def test_adaptive_backstepping(dt, x, omega_r, applied):
    law = outcome(lambda: safb.AdaptiveBackstepping(dt=dt))
    if law is None:
        return
    cmd = outcome(lambda: law.command(x, omega_r=omega_r))
    if cmd is not None:
        outcome(lambda: law.adapt(cmd, applied))
        outcome(lambda: law.adapt(cmd))
        assert_finite(law.estimates)
    outcome(lambda: law.update(x, omega_r=omega_r))
    assert_finite(law.estimates)


@given(
    dt=st.one_of(st.just(1e-3), scalar),
    t=st.one_of(st.just(0.0), scalar),
    x=vec(12),
    omega_r=st.one_of(st.just(0.0), scalar),
    applied=vec(4),
    saturation=st.one_of(
        st.none(),
        st.booleans(),
        st.dictionaries(
            st.sampled_from(["thrust", "roll", "pitch", "yaw", "x"]), st.one_of(st.booleans(), scalar), max_size=3
        ),
    ),
    reference=st.sampled_from(
        [None, "hover", "figure8", {"kind": "circle", "radius": 1.0}, {"kind": "circle", "radius": math.nan}]
    ),
)
def test_tracking(dt, t, x, omega_r, applied, saturation, reference):
    law = outcome(lambda: safb.Tracking(dt=dt, reference=reference))
    if law is None:
        return
    cmd = outcome(lambda: law.command(t, x, omega_r=omega_r))
    if cmd is not None:
        outcome(lambda: law.adapt(cmd, applied, saturation))
        assert_finite(law.estimates)
    outcome(lambda: law.update(t, x, omega_r=omega_r))
    outcome(lambda: law.reference_position(t))
    assert_finite(law.estimates)


@given(
    base=st.lists(st.floats(-1.0, 1.0), min_size=12, max_size=12),
    i=st.integers(0, 12),
    v=edgy,
    omega_r=st.one_of(st.floats(-1e4, 1e4), edgy),
    law=st.sampled_from(["paper", "tracking"]),
)
def test_laws_command_inside_their_region(base, i, v, omega_r, law):
    """Inside the region (every state component finite and within ±10³,
    cos φ cos θ above the floor MIN_COS_TILT = 0.01 with a margin for the
    law's own trigonometry, Ωr finite within ±10⁴)
    each law commands, finite; a non-finite component is refused by its
    name (x1…x12 in the paper's order, then omega_r); beyond the region but
    finite, a finite command or a SafbError."""
    x = np.array(base)
    if i < 12:
        x[i] = v

    def command():
        if law == "paper":
            return safb.AdaptiveBackstepping(dt=1e-3).command(x, omega_r=omega_r)
        return safb.Tracking(dt=1e-3).command(0.0, x, omega_r=omega_r)

    bad = next((f"x{k + 1}" for k in range(12) if not math.isfinite(x[k])), None)
    if bad is None and not math.isfinite(omega_r):
        bad = "omega_r"
    if bad is not None:
        with pytest.raises(safb.SafbError, match=f"measured {bad} is not finite"):
            command()
        event("refused by name")
    elif np.all(np.abs(x) <= 1e3) and abs(omega_r) <= 1e4 and np.cos(x[0]) * np.cos(x[2]) >= 0.011:
        assert_finite(command())
        event("commanded")
    else:
        outcome(command)
        event("beyond the region")


# --------------------------------------------------------------------------------------------
# The plant


@given(
    x=vec(12),
    u=vec(4, st.one_of(st.floats(0.0, 20.0), st.floats(-1.0, 1.0), edgy)),
    omega_r=st.one_of(st.just(0.0), scalar),
    dt=st.one_of(st.just(1e-3), scalar),
    rows=st.lists(st.lists(tame, min_size=4, max_size=4), max_size=3),
    limit=st.booleans(),
)
def test_quadrotor(x, u, omega_r, dt, rows, limit):
    q = safb.Quadrotor(safb.Params.paper().with_thrust_to_weight(2.0) if limit else None)
    outcome(lambda: q.step(x, u, omega_r=omega_r, dt=dt))
    outcome(lambda: q.derivative(x, u, omega_r=omega_r))
    outcome(lambda: q.actuate(u))
    outcome(lambda: q.rotor_speeds(u))
    outcome(lambda: q.rotor_speeds(rows))
    outcome(lambda: q.rotor_speeds_squared(u))
    w = outcome(lambda: q.rotor_speeds_squared(u))
    if w is not None:
        clipped = outcome(lambda: q.clip_speeds_squared(w))
        if clipped is not None:
            outcome(lambda: q.rotor_output(clipped[0]))


# --------------------------------------------------------------------------------------------
# Scenario documents


def _leaves(doc, path=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _leaves(v, (*path, i))
    else:
        yield path


BASE = json.loads(safb.Scenario(duration=0.05).to_json())
BASE_TRACKING = json.loads(safb.Scenario(duration=0.05, controller="tracking").to_json())
PATHS = sorted(set(_leaves(BASE)) | set(_leaves(BASE_TRACKING)), key=str)
json_value = st.recursive(
    st.one_of(edgy, st.integers(-(10**20), 10**20), st.booleans(), st.text(max_size=6), st.none()),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=6,
)


def _set(doc, path, value):
    node = doc
    for key in path[:-1]:
        if isinstance(node, dict) and key in node:
            node = node[key]
        elif isinstance(node, list) and isinstance(key, int) and key < len(node):
            node = node[key]
        else:
            return
    if isinstance(node, dict) or (isinstance(node, list) and path[-1] < len(node)):
        node[path[-1]] = value


def _drop_nulls(v):
    if isinstance(v, dict):
        return {k: _drop_nulls(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_drop_nulls(x) for x in v if x is not None]
    return v


def _toml_key(k):
    return json.dumps(k) if not (k and all(c.isalnum() or c in "_-" for c in k)) else k


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, (int, str)):
        return json.dumps(v) if isinstance(v, str) else str(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(doc):
    """A document as TOML: scalars and arrays at the top, one table per section."""
    lines, tables = [], []
    for k, v in doc.items():
        (tables if isinstance(v, dict) else lines).append((k, v))
    out = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in lines]
    for k, v in tables:
        out.append(f"[{_toml_key(k)}]")
        out += [f"{_toml_key(kk)} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(out) + "\n"


@given(
    tracking=st.booleans(),
    changes=st.lists(st.tuples(st.sampled_from(PATHS), json_value), max_size=4),
    drops=st.lists(st.sampled_from(sorted(BASE)), max_size=3),
    extra=st.dictionaries(st.text(min_size=1, max_size=5), json_value, max_size=1),
    as_toml=st.booleans(),
)
def test_scenario_documents(tracking, changes, drops, extra, as_toml):
    doc = json.loads(json.dumps(BASE_TRACKING if tracking else BASE))
    for path, value in changes:
        _set(doc, path, value)
    for key in drops:
        doc.pop(key, None)
    doc.update(extra)
    if as_toml:
        try:
            text = to_toml(_drop_nulls(doc))
        except TypeError:
            return
        s = outcome(lambda: safb.Scenario.from_toml(text))
    else:
        s = outcome(lambda: safb.Scenario.from_json(json.dumps(doc)))
    event("document read" if s is not None else "document refused")
    if s is not None:
        short = outcome(lambda: s.replace(duration=max(s.dt, 0.02)) if s.dt <= 0.02 else None)
        if short is not None and short.steps <= 100:
            outcome(lambda: safb.simulate(short, on_error="truncate"))
