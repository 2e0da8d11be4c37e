"""Property tests over every Python entry point: whatever the arguments —
NaN, ±Inf, subnormals, huge floats and ints, bools, wrong types, mangled
scenario documents — each call returns finite results or raises
ValueError or TypeError (SafbError is a ValueError). Never another
exception (no OverflowError, no PanicException), never a non-finite value.

Each property also states its valid-input region in its docstring: inside
it the call must succeed, and an argument that breaks its own rule must be
refused by a message naming it (`refused_naming`); only between the two
(extreme magnitudes) is "finite, or a refusal" enough.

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
from hypothesis import HealthCheck, event, example, given, settings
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


def refused_naming(call, *names):
    """`call()` raises ValueError or TypeError whose message names one of `names`."""
    with pytest.raises((ValueError, TypeError)) as e:
        call()
    assert any(n in str(e.value) for n in names), f"{e.value!r} names none of {names}"
    event("refused by name")


def real(v):
    """A Python or numpy number that is not a bool."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def as_float(v):
    """A real number as a float, ±inf when it is an int too large for one."""
    try:
        return float(v)
    except OverflowError:
        return math.inf if v > 0 else -math.inf


def finite_real(v, bound=math.inf):
    return real(v) and math.isfinite(as_float(v)) and abs(as_float(v)) <= bound


def bad_value(v):
    """A value no float field takes: a non-number, or a non-finite one (an int beyond float64)."""
    return not real(v) or not math.isfinite(as_float(v))


def finite_vec(v, n, bound=math.inf):
    """`v` is n finite numbers (a list or a float64 array), each within ±bound."""
    if isinstance(v, np.ndarray):
        return v.shape == (n,) and bool(np.all(np.isfinite(v))) and bool(np.all(np.abs(v) <= bound))
    return isinstance(v, list) and len(v) == n and all(finite_real(x, bound) for x in v)


def bad_vec(v, n):
    """`v` is no vector of n finite floats: a wrong length or type, or a non-finite element."""
    if isinstance(v, np.ndarray):
        return v.shape != (n,) or not bool(np.all(np.isfinite(v)))
    if not isinstance(v, list) or len(v) != n:
        return True
    return any(bad_value(x) for x in v)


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
    """Inside the region (every field given a real number obeying its rule,
    as test_params_region states it, at a moderate magnitude) Params builds,
    its vehicle's true estimates are finite and with_thrust_to_weight(2)
    builds; a field given no real number (a str, None, a bool) or one beyond
    float64 (NaN, ±inf, an int too large) is refused naming one of the bad
    fields; between the two (a number breaking its rule, an extreme
    magnitude: test_params_region's cases) it builds or is refused."""
    build = lambda: safb.Params(**fields)  # noqa: E731
    # None is max_rotor_speed's default (no rotor limit).
    wrong = [k for k, v in fields.items() if bad_value(v) and not (k == "max_rotor_speed" and v is None)]
    numeric = {k: float(v) for k, v in fields.items() if k not in wrong and v is not None}
    breaking = [k for k, x in numeric.items() if k in PARAM_RULES and not _param_ok(PARAM_RULES[k], x)]
    if wrong:
        # A type error or a non-finite value, unless validation reaches a rule broken first.
        refused_naming(build, *wrong, *breaking, "max_rotor_speed")
        return
    values = {**{k: getattr(safb.Params(), k) for k in PARAM_RULES}, **numeric}
    moderate = all(v == 0 or 1e-100 <= abs(v) <= 1e100 for v in numeric.values())
    w = numeric.get("max_rotor_speed")
    hover = math.sqrt(values["mass"] * values["gravity"] / (4 * values["thrust_factor"])) if not breaking else 0.0
    if breaking or not moderate or (w is not None and not w > hover):
        p = outcome(build)
        event("between: built" if p is not None else "between: refused")
        return
    p = build()
    assert_finite(safb.Quadrotor(p).true_estimates())
    assert p.with_thrust_to_weight(2.0).max_rotor_speed == pytest.approx(2**0.5 * hover, rel=1e-12)
    event("built")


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
    """Inside the region (duration and dt one of the sane ticks, attitude and
    rates 3 finite floats, a finite set-point, a known law, the plant's mass
    finite in [1e-3, 1e3]) the scenario builds; a run of it with every a
    positive int below 2⁶³ returns, finite, with on_error="truncate" (a run
    the core stops is kept, not raised) and with "raise" unless the core
    stopped it, when it raises naming that tick; a batch of it returns,
    finite; an every < 1 or ≥ 2⁶³ is refused naming every. A field that breaks its own rule (a
    non-number, non-finite or ≤ 0 duration, dt or mass; a bad vector; a
    non-finite set-point; an unknown law; None is a default only for the
    set-point, the mass, attitude and rates) is refused naming one of the bad
    fields; between the two (extreme magnitudes) it builds or is refused."""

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

    positive_bad = lambda v: bad_value(v) or as_float(v) <= 0  # noqa: E731
    bad = [
        name
        for name, broken in [
            ("duration", positive_bad(duration)),
            ("dt", positive_bad(dt)),
            ("attitude", attitude is not None and bad_vec(attitude, 3)),
            ("rates", rates is not None and bad_vec(rates, 3)),
            # None is a set-point's and the plant mass's default
            *[(n, v is not None and bad_value(v)) for n, v in zip(("roll", "pitch", "yaw", "altitude"), setpoint)],
            ("controller", controller not in ("paper", "tracking", "pid", None)),
            ("mass", mass is not None and positive_bad(mass)),
        ]
        if broken
    ]
    if "duration" not in bad and "dt" not in bad and not 1 <= as_float(duration) / as_float(dt) <= 2**32:
        bad.append("duration")  # between dt and 2³² dt
    inside = (
        not bad
        and duration in (0.05, 0.2, 0.5)
        and dt in (1e-3, 1e-2, 2e-3)
        and all(v is None or abs(as_float(v)) <= 1e3 for v in setpoint)
        and (mass is None or 1e-3 <= as_float(mass) <= 1e3)
    )
    if bad:
        refused_naming(build, *bad)
        return
    if not inside:
        s = outcome(build)
        event("between: built" if s is not None else "between: refused")
        return
    s = build()
    event("scenario built")
    if s.steps > 500:
        return
    if not 1 <= every < 2**63:
        refused_naming(lambda: safb.simulate(s, every=every, on_error=on_error), "every")
        refused_naming(lambda: safb.simulate_batch(s, initial_states=np.zeros((2, 12)), every=every), "every")
        return
    kept = safb.simulate(s, every=every, on_error="truncate")
    assert_finite(kept)
    if on_error == "raise" and kept.stopped is not None:
        # The run the core stopped is raised, naming the tick it stopped at.
        with pytest.raises(safb.SafbError, match=f"the run stopped at tick {kept.stopped['tick']} "):
            safb.simulate(s, every=every, on_error=on_error)
        event("stopped")
    else:
        assert_finite(safb.simulate(s, every=every, on_error=on_error))
        event("simulated")
    assert_finite(safb.simulate_batch(s, initial_states=np.zeros((2, 12)), every=every, threads=2))


# --------------------------------------------------------------------------------------------
# The laws


def _dt_case(dt):
    """ "ok" (finite in [1e-6, 1]), "bad" (a non-finite or ≤ 0 number: refused naming dt),
    "type" (not a number: a TypeError; controller.rs and tracking.rs do not name the
    argument yet, see test_float_args.NOT_YET) or "between"."""
    if not real(dt) or (isinstance(dt, int) and math.isinf(as_float(dt))):
        return "type"
    if bad_value(dt) or as_float(dt) <= 0:
        return "bad"
    return "ok" if 1e-6 <= as_float(dt) <= 1.0 else "between"


def _commands_inside(x, omega_r):
    """The command region of test_laws_command_inside_their_region."""
    if not (finite_vec(x, 12, 1e3) and finite_real(omega_r, 1e4)):
        return False
    v = np.asarray(x, dtype=float)
    return bool(np.cos(v[0]) * np.cos(v[2]) >= 0.011)


def _bad_measurement(x, omega_r):
    """What a law must name refusing x and Ωr: x when it is no 12 finite floats
    (its shape, type, or a component's name x1…x12), omega_r when it is no
    finite float; [] when both are good."""
    bad = []
    if bad_vec(x, 12):
        bad += ["x", *(f"x{k + 1}" for k in range(12))]
    if bad_value(omega_r):
        bad.append("omega_r")
    return bad


def _adapts_inside(x, dt, applied):
    """Where one adaptation step cannot carry an estimate through 0: a state within
    ±10, dt ≤ 10 ms, the applied input 4 finite floats within ±10² (None: the
    command's own, inside the command region)."""
    return finite_vec(x, 12, 10.0) and as_float(dt) <= 1e-2 and (applied is None or finite_vec(applied, 4, 1e2))


def _bad_applied(applied):
    """The applied input is given (None is the command's own) and no 4 finite floats."""
    return applied is not None and bad_vec(applied, 4)


def _build_law(make, dt):
    """The law, or None after checking its refusal by dt's case."""
    case = _dt_case(dt)
    if case == "bad":
        refused_naming(make, "dt")
        return None
    if case == "type":
        with pytest.raises((TypeError, ValueError)):
            make()
        return None
    if case == "between":
        return outcome(make)
    return make()


@given(dt=st.one_of(st.just(1e-3), scalar), x=vec(12), omega_r=st.one_of(st.just(0.0), scalar), applied=vec(4))
@example(dt=1e-3, x=[math.nan] + [0.0] * 11, omega_r=0.0, applied=None)  # a bad measurement, named
@example(dt=1e-3, x=[0.0] * 11, omega_r=0.0, applied=None)
@example(dt=1e-3, x=[0.0] * 12, omega_r=math.inf, applied=None)
def test_adaptive_backstepping(dt, x, omega_r, applied):
    """dt finite in [1e-6, 1] builds the law, a non-finite or ≤ 0 dt is refused
    naming dt. Inside the command region (see _commands_inside) it commands;
    inside the adaptation region (see _adapts_inside) the applied input adapts
    it and the estimates stay finite; a bad applied input is refused naming
    applied; a bad x or Ωr is refused naming it (see _bad_measurement); only
    a finite measurement beyond the region, or a dt between, may command or be
    refused."""
    law = _build_law(lambda: safb.AdaptiveBackstepping(dt=dt), dt)
    if law is None:
        return
    if _commands_inside(x, omega_r) and _dt_case(dt) == "ok":
        cmd = law.command(x, omega_r=omega_r)
        assert_finite(cmd)
        if _adapts_inside(x, dt, applied):
            law.adapt(cmd, applied)
            law.adapt(cmd)
            assert_finite(law.update(x, omega_r=omega_r))
            event("adapted")
        elif _bad_applied(applied):
            refused_naming(lambda: law.adapt(cmd, applied), "applied")
        else:
            outcome(lambda: law.adapt(cmd, applied))
    elif _bad_measurement(x, omega_r):
        refused_naming(lambda: law.command(x, omega_r=omega_r), *_bad_measurement(x, omega_r))
        refused_naming(lambda: law.update(x, omega_r=omega_r), *_bad_measurement(x, omega_r))
    else:
        cmd = outcome(lambda: law.command(x, omega_r=omega_r))
        if cmd is not None:
            if _bad_applied(applied):
                refused_naming(lambda: law.adapt(cmd, applied), "applied")
            else:
                outcome(lambda: law.adapt(cmd, applied))
        outcome(lambda: law.update(x, omega_r=omega_r))
    assert_finite(law.estimates)


@given(
    dt=st.one_of(st.just(1e-3), scalar),
    t=st.one_of(st.just(0.0), st.floats(0.0, 100.0), scalar),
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
@example(dt=1e-3, t=0.0, x=[0.0] * 5 + [math.nan] * 7, omega_r=0.0, applied=None, saturation=None, reference=None)
@example(dt=1e-3, t="0", x=[0.0] * 12, omega_r=0.0, applied=None, saturation=None, reference=None)
def test_tracking(dt, t, x, omega_r, applied, saturation, reference):
    """As test_adaptive_backstepping, with a reference (None or a circle; a
    NaN radius is refused naming radius, a bare name naming reference) and
    a time t: t finite within [0, 10³] commands inside the region, a
    non-finite t or one that is no number is refused naming t."""
    if isinstance(reference, dict) and math.isnan(reference["radius"]):
        refused_naming(lambda: safb.Tracking(dt=1e-3, reference=reference), "radius")
        return
    if isinstance(reference, str):  # a name is no reference: safb.reference objects or dicts with a kind
        refused_naming(lambda: safb.Tracking(dt=1e-3, reference=reference), "reference")
        return
    law = _build_law(lambda: safb.Tracking(dt=dt, reference=reference), dt)
    if law is None:
        return
    if real(t) and bad_value(t):
        refused_naming(lambda: law.command(t, x, omega_r=omega_r), "t")
        refused_naming(lambda: law.reference_position(t), "t")
    elif _commands_inside(x, omega_r) and _dt_case(dt) == "ok" and finite_real(t, 1e3) and as_float(t) >= 0:
        cmd = law.command(t, x, omega_r=omega_r)
        assert_finite(cmd)
        assert_finite(law.reference_position(t))
        if _adapts_inside(x, dt, applied) and saturation is None:
            law.adapt(cmd, applied, saturation)
            assert_finite(law.update(t, x, omega_r=omega_r))
            event("adapted")
        elif _bad_applied(applied):
            refused_naming(lambda: law.adapt(cmd, applied, saturation), "applied", "saturation")
        else:
            outcome(lambda: law.adapt(cmd, applied, saturation))
    elif _bad_measurement(x, omega_r) or not real(t):
        names = [*_bad_measurement(x, omega_r), *([] if real(t) else ["t"])]
        refused_naming(lambda: law.command(t, x, omega_r=omega_r), *names)
        refused_naming(lambda: law.update(t, x, omega_r=omega_r), *names)
    else:
        cmd = outcome(lambda: law.command(t, x, omega_r=omega_r))
        if cmd is not None:
            outcome(lambda: law.adapt(cmd, applied, saturation))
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
    """Inside the region (x 12 finite floats within ±10³, u 4 finite floats
    within ±20 N, Ωr finite within ±10⁴, dt finite in (0, 0.01]) the
    derivative and the step return finite values; a bad x, u, Ωr or dt
    (a wrong shape or type, a non-finite value, dt ≤ 0) is refused naming
    one of the bad arguments; between the two a finite result or a refusal.
    The rotor maps take any finite u within ±20 N (and rows of them) and
    refuse a bad u naming it."""
    q = safb.Quadrotor(safb.Params.paper().with_thrust_to_weight(2.0) if limit else None)
    bad = [
        name
        for name, broken in [
            ("x", bad_vec(x, 12)),
            ("u", bad_vec(u, 4)),
            ("omega_r", bad_value(omega_r)),
            ("dt", bad_value(dt) or as_float(dt) <= 0),
        ]
        if broken
    ]
    inside_but_dt = finite_vec(x, 12, 1e3) and finite_vec(u, 4, 20.0) and finite_real(omega_r, 1e4)
    inside = inside_but_dt and finite_real(dt) and 0 < as_float(dt) <= 0.01
    step = lambda: q.step(x, u, omega_r=omega_r, dt=dt)  # noqa: E731
    derivative = lambda: q.derivative(x, u, omega_r=omega_r)  # noqa: E731
    if bad:
        refused_naming(step, *bad)
        if bad != ["dt"]:
            refused_naming(derivative, *(n for n in bad if n != "dt"))
        elif inside_but_dt:
            assert_finite(derivative())
    elif inside:
        assert_finite(step())
        assert_finite(derivative())
        event("stepped")
    else:
        outcome(step)
        outcome(derivative)
        event("beyond the region")
    if finite_vec(u, 4, 20.0):
        assert_finite(q.actuate(u))
        assert_finite(q.rotor_speeds_squared(u))
        w = q.rotor_speeds_squared(u)
        clipped = q.clip_speeds_squared(w)
        assert_finite(clipped)
        assert_finite(q.rotor_output(clipped[0]))
    elif bad_vec(u, 4):
        refused_naming(lambda: q.actuate(u), "u")
        refused_naming(lambda: q.rotor_speeds_squared(u), "u")
        if np.size(u) > 0:  # rotor_speeds also takes rows: [] is a batch of none
            refused_naming(lambda: q.rotor_speeds(u), "u")
    else:
        outcome(lambda: q.actuate(u))
        outcome(lambda: q.rotor_speeds(u))
        w = outcome(lambda: q.rotor_speeds_squared(u))
        if w is not None:
            clipped = outcome(lambda: q.clip_speeds_squared(w))
            if clipped is not None:
                outcome(lambda: q.rotor_output(clipped[0]))
    if all(finite_vec(r, 4, 20.0) for r in rows):
        speeds = q.rotor_speeds(rows)
        assert_finite(speeds)
        assert np.shape(speeds) == (len(rows), 4) or (not rows and np.size(speeds) == 0)
    elif any(bad_vec(r, 4) for r in rows):
        refused_naming(lambda: q.rotor_speeds(rows), "u")
    else:
        outcome(lambda: q.rotor_speeds(rows))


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


def _toml_string(text):
    """A TOML basic string: quotes, backslashes and control characters escaped, the rest as is."""
    body = "".join(f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F or c in '"\\' else c for c in text)
    return f'"{body}"'


def _toml_key(k):
    """A bare key when TOML allows one (ASCII letters, digits, _ and -), else quoted."""
    return _toml_string(k) if not (k and all(c.isascii() and (c.isalnum() or c in "_-") for c in k)) else k


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, (int, str)):
        return _toml_string(v) if isinstance(v, str) else str(v)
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


def _i64_ints(doc):
    """Every integer in the document fits TOML's 64 bits."""
    if isinstance(doc, dict):
        return all(_i64_ints(v) for v in doc.values())
    if isinstance(doc, list):
        return all(_i64_ints(v) for v in doc)
    return isinstance(doc, bool) or not isinstance(doc, int) or -(2**63) <= doc < 2**63


def _strict_json(doc):
    """The document is JSON without NaN or infinities (else the parser refuses it first)."""
    try:
        json.dumps(doc, allow_nan=False)
    except ValueError:
        return False
    return True


def _numeric_paths(doc):
    """The paths of doc's float leaves (not bools, not ints)."""
    out = []
    for path in _leaves(doc):
        node = doc
        for key in path:
            node = node[key]
        if isinstance(node, float):
            out.append(path)
    return out


NUMERIC_PATHS = sorted(set(_numeric_paths(BASE)) & set(_numeric_paths(BASE_TRACKING)), key=str)


def _get(doc, path):
    node = doc
    for key in path:
        node = node[key]
    return node


def _names(path):
    """What a refusal of a change at `path` may name: any key along it."""
    return [str(k) for k in path if isinstance(k, str)]


@given(
    tracking=st.booleans(),
    nudges=st.lists(st.tuples(st.sampled_from(NUMERIC_PATHS), st.floats(0.95, 1.05)), max_size=4),
    # Half the documents inside the region: no leaf changed to anything.
    changes=st.one_of(st.just([]), st.lists(st.tuples(st.sampled_from(PATHS), json_value), min_size=1, max_size=3)),
    drops=st.lists(st.sampled_from(sorted(BASE)), max_size=3),
    extra=st.one_of(st.just({}), st.dictionaries(st.text(min_size=1, max_size=5), json_value, min_size=1, max_size=1)),
    as_toml=st.booleans(),
)
@example(tracking=True, nudges=[(("params", "mass"), 1.04)], changes=[], drops=[], extra={}, as_toml=True)
@example(tracking=False, nudges=[(("noise", "position"), 1.0)], changes=[], drops=[], extra={"bogus": 1}, as_toml=False)
def test_scenario_documents(tracking, nudges, changes, drops, extra, as_toml):
    """Inside the region (the document a Scenario writes, any of its float
    leaves moved by at most 5 % (dt and the duration excepted: a duration must
    stay a whole number of ticks), any top-level sections dropped: each has a
    default) it reads back, holding each moved value; with an unknown
    top-level key added it is refused naming the key. With leaves changed to
    anything (json_value), it reads, or is refused by a message naming a key
    along one of the changed paths or the added key; a document read runs."""
    doc = json.loads(json.dumps(BASE_TRACKING if tracking else BASE))
    for path, factor in nudges:
        if path[0] not in ("dt", "duration"):
            _set(doc, path, _get(doc, path) * factor)
    nudged = json.loads(json.dumps(doc))
    for path, value in changes:
        _set(doc, path, value)
    for key in drops:
        doc.pop(key, None)
    if as_toml:
        extra = {k: v for k, v in extra.items() if v is not None}  # TOML has no null: no key
    doc.update(extra)
    if as_toml:
        try:
            text = to_toml(_drop_nulls(doc))
        except TypeError:
            return
        read = lambda: safb.Scenario.from_toml(text)  # noqa: E731
    else:
        read = lambda: safb.Scenario.from_json(json.dumps(doc))  # noqa: E731
    changed = [path for path, _ in changes if path[0] not in drops and path[0] not in extra]
    if not changed and not extra:
        s = read()
        written = json.loads(s.to_json())
        for path, _ in nudges:
            if path[0] not in drops:
                assert _get(written, path) == _get(nudged, path), path
        event("document read")
    elif not as_toml and not _strict_json(doc):
        # NaN or an infinity: no JSON, refused by the parser.
        with pytest.raises(safb.SafbError, match="invalid JSON"):
            read()
        return
    elif as_toml and not _i64_ints(doc):
        # An integer beyond 64 bits: no TOML, refused by the parser at its line.
        with pytest.raises(safb.SafbError, match="invalid TOML"):
            read()
        return
    elif not changed and all(k not in BASE for k in extra):
        # Unknown, or (TOML) non-finite inside the unknown key's value: by its dotted path.
        refused_naming(read, *(f"`{k}" for k in extra))
        event("unknown key refused")
        return
    else:
        try:
            s = read()
        except (ValueError, TypeError) as e:
            names = [n for path in changed for n in _names(path)] + [f"`{k}" for k in extra]
            assert any(n in str(e) for n in names), f"{e!r} names none of {names}"
            event("document refused by name")
            return
        assert_finite(s)
        event("document read")
    short = outcome(lambda: s.replace(duration=max(s.dt, 0.02)) if s.dt <= 0.02 else None)
    if short is not None and short.steps <= 100:
        assert_finite(safb.simulate(short, on_error="truncate"))
