"""`result.metrics` carries the core's scores: each one recomputed here with
numpy from the recorded rows (every tick recorded) and compared to 1e-9.
The core's own hand-computed cases are `crates/safb-core/tests/metrics.rs`."""

import math
import pickle

import numpy as np
import pytest

import safb
import safb.study

X, Y, Z = 8, 10, 6
PHI, THETA, PSI = 0, 2, 4
TOL = 1e-9


def close(a, b, tol=TOL):
    return math.isclose(a, b, rel_tol=tol, abs_tol=tol)


def recomputed(s: safb.Scenario, r: safb.SimulationResult, reference: np.ndarray) -> dict:
    """The scores of MODEL.md §8 from the rows, by their definitions (no NaN in these runs)."""
    t, x, u = r.t, r.x, r.u
    p = x[:, [X, Y, Z]]
    e_vec = p - reference
    e = np.linalg.norm(e_vec, axis=1)
    cfg = s.metrics
    start = s.initial_state.position
    late = t >= cfg["late_from"]
    last = t >= s.duration - cfg["last_window"]
    tilt_sq = x[:, PHI] ** 2 + x[:, THETA] ** 2
    step = reference - start
    step_norm = np.linalg.norm(step, axis=1)
    overshoot = []
    for i in range(3):
        moved = np.abs(step[:, i]) > 1e-6
        overshoot.append(100 * np.max((p[moved, i] - start[i]) / step[moved, i] - 1) if moved.any() else 0.0)

    def last_time(mask):
        return float(t[mask][-1]) if mask.any() else 0.0

    h = np.diff(t)
    plant = safb.Quadrotor(s.plant_params)
    truth = plant.true_estimates()
    nz = truth != 0
    ne = min(r.estimates.shape[1], len(truth))
    excursion = np.abs(r.estimates[:, :ne][:, nz[:ne]] / truth[:ne][nz[:ne]] - 1) if ne else np.zeros((len(t), 0))
    return {
        "ticks": len(t),
        "position_rms": math.sqrt(np.mean(e**2)),
        "position_max": e.max(),
        "position_rms_late": math.sqrt(np.mean(e[late] ** 2)),
        "position_max_late": e[late].max(),
        "position_mean_late": e[late].mean(),
        "angle_max_late": np.abs(x[late][:, [PHI, THETA, PSI]]).max(),
        "attitude_rms": math.sqrt(np.mean(tilt_sq)),
        "attitude_max": math.sqrt(tilt_sq.max()),
        "yaw_rms": math.sqrt(np.mean(x[:, PSI] ** 2)),
        "yaw_max": np.abs(x[:, PSI]).max(),
        "settling_time_band": last_time(e > cfg["settle_band"]),
        "settling_time_fraction": last_time(e > cfg["settle_band_fraction"] * step_norm),
        "overshoot_percent": tuple(overshoot),
        "last_window_mean": tuple(e_vec[last].mean(axis=0)),
        "effort": float(np.sum((u[:-1] ** 2).sum(axis=1) * h)),
        "attitude_effort": float(np.sum((u[:-1, 1:] ** 2).sum(axis=1) * h)),
        "saturated_ticks": int(r.saturated.sum()),
        "saturated_fraction": r.saturated.mean(),
        "peak_rotor_fraction": plant.rotor_speeds(u).max() / s.plant_params.max_rotor_speed,
        "max_tilt": math.acos(np.min(np.cos(x[:, PHI]) * np.cos(x[:, THETA]))),
        "min_altitude": x[:, Z].min(),
        "estimate_excursion": excursion.max() if excursion.size else 0.0,
        "finite": bool(np.isfinite(x).all() and np.isfinite(u).all()),
    }


CASES = [("S1", "tracking"), ("S3", "pid"), ("S3b", "tracking"), ("S2", "paper")]


@pytest.mark.parametrize("case,law", CASES)
def test_metrics_are_the_cores_scores(case, law):
    s = safb.study.scenario(case, controller=law)
    r = safb.simulate(s)
    m = r.metrics
    reference = r.reference
    if reference is None:  # the paper law: scored against the same reference as the tracking law
        reference = safb.simulate(s.replace(controller="tracking")).reference
    want = recomputed(s, r, reference)
    for name, value in want.items():
        got = m[name]
        if isinstance(value, tuple):
            assert all(close(g, v) for g, v in zip(got, value)), (name, got, value)
        elif isinstance(value, (bool, int)):
            assert got == value, (name, got, value)
        elif name == "max_tilt":  # acos near 0 magnifies the last bit of cos φ cos θ
            assert close(got, value, 1e-7), (name, got, value)
        else:
            assert close(got, value), (name, got, value)
    assert m["bound_hits"] == 0 and isinstance(m["bound_hits"], int)
    if law == "pid":
        assert m["estimate_excursion_index"] is None  # the PID estimates nothing
    else:
        assert isinstance(m["estimate_excursion_index"], int)


def test_hand_checked_values():
    """S1 (the plant 30 % heavier): φ10 = 1/m starts at the nominal 1/m, 1/1.3 of the truth."""
    r = safb.simulate(safb.study.scenario("S1", controller="tracking"))
    m = r.metrics
    assert r.estimate_names[m["estimate_excursion_index"]] == "phi10"
    assert close(m["estimate_excursion"], 0.3, 1e-6)
    # S3: the step of 2√2 m is the largest error, at t = 0.
    m3 = safb.simulate(safb.study.scenario("S3", controller="tracking")).metrics
    assert close(m3["position_max"], 2 * math.sqrt(2))
    assert m3["overshoot_percent"][1] == 0.0  # no step in y
    assert set(m3) == set(safb.simulate(safb.Scenario.paper(2), every=100).metrics)


def test_every_batch_and_pickle_keep_the_scores():
    s = safb.study.scenario("S3", controller="tracking")
    full = safb.simulate(s).metrics
    assert safb.simulate(s, every=37).metrics == full  # every tick is scored, recorded or not
    b = safb.simulate_batch([s, s.replace(controller="tracking")], every=100)
    assert b.metrics == [full, full] and b[1].metrics == full
    quiet = safb.simulate_batch([s, s], record=False)
    assert quiet.metrics == [full, full]
    assert quiet.x.shape == (2, 0, 12) and quiet.t.shape == (0,) and quiet.k.shape == (0,)
    assert quiet.reference is not None and quiet.reference.shape == (2, 0, 3)
    r = safb.simulate(s, every=100)
    again = pickle.loads(pickle.dumps(r))
    assert again.metrics == full
    assert pickle.loads(pickle.dumps(b)).metrics == [full, full]
    # built by hand: no scores unless given
    bare = safb.SimulationResult(
        t=r.t,
        k=r.k,
        x=r.x,
        u=r.u,
        estimates=r.estimates,
        omega_r=r.omega_r,
        saturated=r.saturated,
        estimate_names=r.estimate_names,
    )
    assert bare.metrics == {}
    m = r.metrics
    m["position_rms"] = "x"
    with pytest.raises(TypeError, match="position_rms"):
        safb.SimulationResult(
            t=r.t,
            k=r.k,
            x=r.x,
            u=r.u,
            estimates=r.estimates,
            omega_r=r.omega_r,
            saturated=r.saturated,
            estimate_names=r.estimate_names,
            metrics=m,
        )
    with pytest.raises(ValueError, match="unknown metric"):
        safb.SimulationResult(
            t=r.t,
            k=r.k,
            x=r.x,
            u=r.u,
            estimates=r.estimates,
            omega_r=r.omega_r,
            saturated=r.saturated,
            estimate_names=r.estimate_names,
            metrics={**full, "rms": 1.0},
        )
    with pytest.raises(ValueError, match="one per run"):
        safb.BatchResult(
            t=b.t,
            k=b.k,
            x=b.x,
            u=b.u,
            estimates=b.estimates,
            omega_r=b.omega_r,
            saturated=b.saturated,
            estimate_names=b.estimate_names,
            reference=b.reference,
            metrics=[full],
        )


def test_pid_law_and_sections():
    s = safb.Scenario(
        controller="pid", duration=2.0, pid_gains={"rate_p": [20.0, 20.0, 10.0]}, metrics={"late_from": 1.0}
    )
    assert s.controller == "pid" and s.pid_gains["rate_p"] == [20.0, 20.0, 10.0]
    assert s.metrics["late_from"] == 1.0
    assert pickle.loads(pickle.dumps(s)) == s and "pid_gains=" in repr(s) and "metrics=" in repr(s)
    r = safb.simulate(s)
    assert r.estimates.shape == (2001, 0) and r.reference.shape == (2001, 3)
    assert r.metrics["finite"]
    with pytest.raises(ValueError, match="pid"):
        safb.Scenario(controller="px4")
    mc = safb.study.monte_carlo(controller="pid", runs=3, seed=1)
    assert mc[0].metrics["late_from"] == 8.0 and pickle.loads(pickle.dumps(mc[0])) == mc[0]


def test_study_functions():
    assert safb.study.CASES == ("S1", "S2", "S3", "S3b", "S4", "S5", "S7", "S8")
    assert safb.study.scenario("S5", controller="pid", s5_duration=60.0).duration == 60.0
    with pytest.raises(ValueError, match="S9"):
        safb.study.scenario("S9", controller="pid")
    runs = safb.study.monte_carlo(controller="tracking", runs=4, seed=6)
    assert runs == safb.study.monte_carlo(controller="tracking", runs=4, seed=6)  # seeded
    assert runs != safb.study.monte_carlo(controller="tracking", runs=4, seed=7)
    b = safb.simulate_batch(runs, record=False)
    flags = safb.study.success(b)
    assert flags == [safb.study.success(m) for m in b.metrics] == safb.study.success(b.metrics)
    for m, ok in zip(b.metrics, flags):
        assert ok == (m["finite"] and m["position_max_late"] < 0.05 and m["angle_max_late"] < math.radians(1))
    # Wilson at 95 %: 1000 of 1000 gives 0.99617; 50 of 100 gives 0.40383 (the textbook values).
    assert close(safb.study.wilson_lower(1000, 1000), 0.9961732, 1e-6)
    assert close(safb.study.wilson_lower(50, 100), 0.4038315, 1e-6)
    assert safb.study.wilson_lower(0, 10) == 0.0
    with pytest.raises(ValueError):
        safb.study.wilson_lower(11, 10)
    with pytest.raises(TypeError):
        safb.study.success(3.0)


def test_study_metrics_are_the_metrics_names_and_units():
    r = safb.simulate(safb.study.scenario("S3", controller="tracking"))
    j = safb.study.study_metrics(r.metrics, estimate_names=r.estimate_names)
    m = r.metrics
    for name, _unit, kind in safb.METRIC_FIELDS:  # the same key, the same value (SI units: no conversion)
        if kind == "xyz":
            assert [j[f"{name}_{a}"] for a in "xyz"] == list(m[name]), name
        elif not (isinstance(m[name], float) and math.isnan(m[name])):
            assert j[name] == m[name] and type(j[name]) is type(m[name]), name
    assert j["bound_hits"] == 0 and j["finite"] is True
    assert j["estimate_excursion_name"] == r.estimate_names[m["estimate_excursion_index"]]
    nan = safb.simulate(safb.Scenario.paper(2), every=1000).metrics  # no rotor limit: Ω/Ωmax is NaN
    assert math.isnan(nan["peak_rotor_fraction"])
    assert safb.study.study_metrics(nan)["peak_rotor_fraction"] is None  # JSON has no NaN


def test_metric_fields_are_the_metrics_keys_with_si_units():
    m = safb.simulate(safb.study.scenario("S2", controller="tracking", s5_duration=1.0), every=1000).metrics
    assert [name for name, _, _ in safb.METRIC_FIELDS] == list(m)
    units = {name: unit for name, unit, _ in safb.METRIC_FIELDS}
    assert units["position_rms"] == "m" and units["max_tilt"] == "rad" and units["settling_time_band"] == "s"
    assert units["reference_lag"] == "s" and units["overshoot_percent"] == "%" and units["ticks"] == ""
    shapes = {
        "score": lambda v: isinstance(v, float) and math.isfinite(v),
        "maybe_nan": lambda v: isinstance(v, float),
        "optional": lambda v: v is None or isinstance(v, float),
        "xyz": lambda v: isinstance(v, tuple) and len(v) == 3,
        "count": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "index": lambda v: v is None or isinstance(v, int),
        "flag": lambda v: isinstance(v, bool),
    }
    for name, _, kind in safb.METRIC_FIELDS:
        assert shapes[kind](m[name]), (name, kind, m[name])


def test_a_metrics_flag_must_be_a_bool():
    m = safb.simulate(safb.Scenario.paper(2).replace(duration=0.1)).metrics
    assert safb.study.success(m) in (True, False)
    for bad in ("yes", 1, None):
        with pytest.raises(TypeError, match="finite"):
            safb.study.success({**m, "finite": bad})
