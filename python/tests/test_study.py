"""`safb study --quick` end to end: every file written, study.json valid with
the required names, the numbers the core's studies give."""

import csv
import json
import math

import numpy as np
import pytest
from test_cli import PNG_MAGIC, run_safb

import safb

REQUIRED = [
    "position_rms",
    "position_max",
    "last_window_mean_z",
    "last_window_mean_x",
    "overshoot_percent_x",
    "overshoot_percent_z",
    "settling_time_band",
    "min_altitude",
    "max_tilt",
    "attitude_effort",
    "estimate_excursion",
    "bound_hits",
    "finite",
]
S6 = ["runs", "success_rate", "success_lower95", "position_mean_late_median", "wall_time"]
CASES = ["S1", "S2", "S3", "S3b", "S4", "S5", "S7", "S8"]


def test_study_quick(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "q"
    proc = run_safb("study", "--quick", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "[" in proc.stderr  # the progress bar
    records = json.loads((out / "study.json").read_text(), parse_constant=lambda c: pytest.fail(f"JSON has {c}"))
    assert isinstance(records, list)
    seen = {(r["scenario"], r["controller"]) for r in records}
    assert seen == {(c, law) for c in CASES + ["S6"] for law in ("tracking", "pid", "paper")}
    for r in records:
        m = r["metrics"]
        names = S6 if r["scenario"] == "S6" else REQUIRED
        assert all(n in m for n in names), (r["scenario"], r["controller"], set(names) - set(m))
        if r["scenario"] != "S6":
            assert isinstance(m["bound_hits"], int) and isinstance(m["finite"], bool)
    by = {(r["scenario"], r["controller"]): r for r in records}
    # the same numbers as a run of the core's scenario here, under the same names (SI units)
    s3 = safb.simulate(safb.study.scenario("S3", controller="tracking")).metrics
    m = by["S3", "tracking"]["metrics"]
    assert m["position_rms"] == s3["position_rms"] and m["max_tilt"] == s3["max_tilt"]
    # MODEL.md §6.3: shaped, the step overshoots under 1 %. The law follows the shaped set-point
    # (its derivatives fed forward), so it enters the 5 cm band when the set-point does, later by
    # the command filters' lag 2ζ/ωn = 2/25 s (§6.4); the 5 Hz feedback low-pass adds 1/(2π·5) s.
    assert 0.0 < m["overshoot_percent_x"] < 1.0
    predicted = _shaped_step_enters_band(0.05) + 2.0 / 25.0
    assert abs(m["settling_time_band"] - predicted) < 1.0 / (2 * math.pi * 5), (m["settling_time_band"], predicted)
    mc = by["S6", "tracking"]["metrics"]
    # MODEL.md §8's S6: the draws (±30 % mass and inertia, ±0.3 rad) are inside what the tracking
    # law adapts to (§6), so every run must pass the success test: a requirement, not a reading.
    assert mc["runs"] == 100 and mc["success_rate"] == 1.0
    assert mc["success_lower95"] == pytest.approx(safb.study.wilson_lower(100, 100))
    assert by["S1", "paper"]["note"].startswith("hopeless") and by["S1", "tracking"]["note"] is None
    for case in CASES:
        png = out / f"{case}.png"
        assert png.read_bytes().startswith(PNG_MAGIC)
        with (out / f"{case}.csv").open() as fh:
            rows = csv.reader(fh)
            header = next(rows)
            assert header[:2] == ["controller", "t"] and header[-7:] == [
                "ref_x",
                "ref_y",
                "ref_z",
                "U1",
                "U2",
                "U3",
                "U4",
            ]
            assert len(header) == 2 + 12 + 3 + 4
            controllers = {row[0] for row in rows}
        assert controllers == {"tracking", "pid", "paper"}
    study_md = (out / "STUDY.md").read_text()
    assert "| scenario | controller | position_rms [cm] |" in study_md and "Wilson" in study_md
    assert "| S3 | tracking |" in proc.stdout
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left behind
    assert all(r["airframe"] is None and r["plant"] == "paper" for r in records)


def test_study_on_an_airframe(tmp_path):
    """`--airframe`: the studies on the Crazyflie's rigid body, tracking law and PID, under their own
    folder, the records naming the airframe, each estimate's final value over the true vehicle's."""
    out = tmp_path / "cf"
    proc = run_safb("study", "--quick", "--airframe", "crazyflie", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    records = json.loads((out / "study.json").read_text())
    assert {(r["scenario"], r["controller"]) for r in records} == {
        (c, law) for c in CASES + ["S6"] for law in ("tracking", "pid")
    }
    assert all(r["airframe"] == "crazyflie" and r["plant"] == "rigid_body" for r in records)
    assert (out / "crazyflie" / "S7.csv").exists() and "--airframe crazyflie" in (out / "STUDY.md").read_text()
    by = {(r["scenario"], r["controller"]): r["metrics"] for r in records}
    # The same numbers as the core's scenario run here; the true vehicle is the Crazyflie 30 % heavier.
    s = safb.study.scenario("S1", controller="tracking", airframe="crazyflie")
    assert s.plant["model"] == "rigid_body" and s.airframe["preset"] == "crazyflie"
    assert s.true_estimates[9] == pytest.approx(1 / (1.3 * 0.030))
    r = safb.simulate(s)
    assert by["S1", "tracking"]["position_rms"] == r.metrics["position_rms"]
    ratio = by["S1", "tracking"]["estimate_final_over_true"]["phi10"]
    assert ratio == pytest.approx(r.estimates[-1][9] / s.true_estimates[9])
    assert by["S1", "tracking"]["position_rms"] < by["S1", "pid"]["position_rms"]
    with pytest.raises(ValueError, match="airframe"):
        safb.study.scenario("S1", controller="tracking", airframe="hexa")


def test_study_out_is_a_file(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    proc = run_safb("study", "--quick", "--out", str(f), cwd=tmp_path)
    assert proc.returncode == 1
    assert "not a directory" in proc.stderr and "Errno" not in proc.stderr and "Traceback" not in proc.stderr
    proc = run_safb("study", "--quick", "--out", str(f / "sub"), cwd=tmp_path)
    assert proc.returncode == 1 and "not a directory" in proc.stderr and "Errno" not in proc.stderr


def _shaped_step_enters_band(band, dt=1e-3):
    """When S3's shaped set-point, from (0, 0, 1) to (2, 0, 3) m, enters `band` of the target [s]:
    MODEL.md §6.4's pre-filter (ωn 2 rad/s, ζ 1, acceleration ≤ 3 m/s², speed ≤ 5 and 3 m/s), the
    same 2 m on x and on z, integrated at the loop's dt as the shaper steps."""
    p, v, last = np.zeros(2), np.zeros(2), 0.0
    for k in range(1, 15_001):
        a = np.clip(4.0 * (2.0 - p) - 4.0 * v, -3.0, 3.0)
        v = np.clip(v + a * dt, [-5.0, -3.0], [5.0, 3.0])
        p = p + v * dt
        if np.hypot(*(p - 2.0)) > band:
            last = k * dt
    return last
