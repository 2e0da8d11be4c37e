"""What a new user trips on: the `safb simulate` summary and figure, scenario
files, output paths, Ctrl-C, argument errors and the resource caps."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import safb
from safb import cli
from safb._safb import VecQuadrotor

REPO = Path(__file__).resolve().parents[2]

PID = """duration = 3.0
[initial_state]
position = [0.0, 0.0, 1.0]
[controller]
law = "pid"
[reference]
kind = "setpoint"
position = [0.5, 0.0, 1.2]
"""

FIGURE8 = """duration = 3.0
[params]
thrust_to_weight = 2.0
[initial_state]
position = [0.0, 0.0, 1.0]
[controller]
law = "tracking"
[reference]
kind = "figure8"
amplitude = 1.0
omega = 0.7071067811865476
altitude = 1.0
"""


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def _simulate(capsys, *args):
    code = cli.main(["simulate", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


# -- 1. --plot with a law that has no estimates -------------------------------------------------


def test_simulate_plot_pid_writes_the_png(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    cfg = _write(tmp_path, "pid.toml", PID)
    code, out, err = _simulate(capsys, cfg, "--csv", tmp_path / "run.csv", "--plot", tmp_path / "run.png")
    assert code == 0, err
    assert (tmp_path / "run.csv").is_file()
    assert (tmp_path / "run.png").read_bytes().startswith(b"\x89PNG")


# -- the figure: its panels exist and hold finite data -------------------------------------------

PANELS = {
    "position",
    "top view",
    "position error",
    "attitude",
    "velocity",
    "angular rates",
    "thrust",
    "roll, pitch, yaw inputs",
    "rotor speeds",
    "estimates",
    "disturbance",
    "clipping",
}


def _panels(fig):
    return {ax.get_title().split(" (")[0]: ax for ax in fig.axes}


@pytest.mark.parametrize("text", [PID, FIGURE8])
def test_run_figure_has_the_panels_with_finite_data(tmp_path, text):
    plt = cli._pyplot()
    if plt is None:
        pytest.skip("matplotlib")
    scenario = safb.Scenario.load(_write(tmp_path, "s.toml", text))
    result = safb.simulate(scenario)
    fig = cli.run_figure(plt, scenario, result, "t")
    try:
        panels = _panels(fig)
        assert set(panels) == PANELS
        for name, ax in panels.items():
            lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1]
            if name in ("estimates", "clipping") and scenario.controller == "pid":
                continue
            assert lines, name
            for ln in lines:
                assert np.all(np.isfinite(np.asarray(ln.get_ydata(), dtype=float))), name
        inputs = panels["thrust"].get_lines() + panels["roll, pitch, yaw inputs"].get_lines()
        drawn = {ln.get_label() for ln in inputs}
        assert {"U1", "U2 [N]", "U3 [N]", "U4 [N·m]"} <= drawn
        u1 = next(ln for ln in inputs if ln.get_label() == "U1")
        np.testing.assert_array_equal(u1.get_ydata(), result.u[:, 0])
        # The commanded attitude φ_d, θ_d, dashed in the colour of φ, θ, over the recorded rows.
        att = {ln.get_label(): ln for ln in panels["attitude"].get_lines()}
        for i, (symbol, column) in enumerate((("φ", "phi"), ("θ", "theta"))):
            flown = next(ln for label, ln in att.items() if label.startswith(f"{symbol} "))
            commanded = att[f"{symbol}_d commanded"]
            assert commanded.get_linestyle() == "--" and commanded.get_color() == flown.get_color()
            np.testing.assert_array_equal(commanded.get_xdata(), result.t)
            np.testing.assert_array_equal(commanded.get_ydata(), result.attitude_setpoint[:, i])
            np.testing.assert_array_equal(flown.get_ydata(), result.x[:, safb.STATE_NAMES.index(column)])
            assert np.all(np.isfinite(commanded.get_ydata()))
        assert max(np.ptp(att[f"{a}_d commanded"].get_ydata()) for a in "φθ") > 0.01  # the set-point moves
        legend = {t.get_text() for t in panels["attitude"].get_legend().get_texts()}
        assert {"φ_d commanded", "θ_d commanded"} <= legend
        vel = {ln.get_label(): ln for ln in panels["velocity"].get_lines()}
        np.testing.assert_array_equal(vel["x_dot"].get_ydata(), result.x[:, safb.STATE_NAMES.index("x_dot")])
        err = panels["position error"]
        assert err.get_yscale() == "log"
        floor = err.get_lines()[0].get_ydata().min()
        assert ("floored" in err.get_ylabel()) == bool(np.any(cli.position_error(result) < floor))
    finally:
        plt.close(fig)


def _result(t, flown, ref):
    """A SimulationResult flying `flown` (N, 3) against `ref` (N, 3)."""
    n = len(t)
    x = np.zeros((n, 12))
    for i, name in enumerate(("x", "y", "z")):
        x[:, safb.STATE_NAMES.index(name)] = flown[:, i]
    return safb.SimulationResult(
        t=t,
        k=np.arange(n),
        x=x,
        u=np.zeros((n, 4)),
        estimates=np.zeros((n, 10)),
        omega_r=np.zeros(n),
        saturated=np.zeros(n, dtype=bool),
        reference=ref,
    )


@pytest.mark.parametrize("offset, floored", [(0.0, True), (0.3, False)])
def test_study_plot_keeps_coinciding_curves_visible_and_says_floored(tmp_path, monkeypatch, offset, floored):
    plt = cli._pyplot()
    if plt is None:
        pytest.skip("matplotlib")
    from safb import study

    t = np.linspace(0.0, 5.0, 501)
    ref = np.stack([np.cos(t), np.sin(t), np.ones_like(t)], axis=1)
    r = _result(t, ref + offset, ref)
    figures, close = [], plt.close
    monkeypatch.setattr(plt, "close", figures.append)
    study._plot(plt, "S4", {"tracking": r, "pid": r}, ref, tmp_path / "S4.png")
    ax = figures[0].axes[0]
    a, b = (next(ln for ln in ax.get_lines() if ln.get_label() == name) for name in ("tracking", "pid"))
    np.testing.assert_array_equal(a.get_ydata(), b.get_ydata())  # the same curve twice
    assert b.get_zorder() > a.get_zorder() and b.get_linewidth() < a.get_linewidth()
    assert a.get_linestyle() != b.get_linestyle()
    assert ("floored" in ax.get_ylabel()) == floored
    for f in figures:
        close(f)


# -- 2. and 3. the summary: the law's own gains, the scores that apply --------------------------


def test_pid_summary_names_the_pid_not_the_paper_gains(tmp_path, capsys):
    code, out, err = _simulate(capsys, _write(tmp_path, "pid.toml", PID))
    assert code == 0, err
    assert "PID" in out and "rate_p 25/25/10" in out
    assert "c2 = " not in out and "γ1" not in out


def test_trajectory_summary_has_no_step_scores(tmp_path, capsys):
    # the lag is scored from late_from on: within the 3 s run
    code, out, err = _simulate(capsys, _write(tmp_path, "f8.toml", FIGURE8 + "[metrics]\nlate_from = 1.0\n"))
    assert code == 0, err
    assert "overshoot" not in out and "settling" not in out
    assert "position_rms" in out and "position_max" in out
    lag = [line for line in out.splitlines() if "reference_lag" in line]
    assert len(lag) == 1
    printed = float(lag[0].split()[-2])
    want = safb.simulate(safb.Scenario.load(tmp_path / "f8.toml"), every=1000).metrics["reference_lag"]
    assert want is not None and printed == pytest.approx(want, abs=5e-5)  # the core's, to its 4 decimals


def test_step_summary_keeps_settling_and_overshoot(tmp_path, capsys):
    code, out, err = _simulate(capsys, _write(tmp_path, "pid.toml", PID))
    assert code == 0, err
    assert "overshoot" in out and "settling" in out
    assert "lag" not in out


def test_the_summary_names_the_metrics_keys():
    m = safb.simulate(safb.Scenario.paper(2), every=1000).metrics
    text = cli.metrics_summary(m, kind="step")
    shown = {name for name, _, _ in safb.METRIC_FIELDS if name in text}
    # every score a reader checks is under its key; a step has no lag
    assert {"position_rms", "position_max_late", "settling_time_band", "overshoot_percent", "max_tilt"} <= shown
    assert "reference_lag" not in text


# -- 4. [params] thrust_to_weight ---------------------------------------------------------------


def test_params_thrust_to_weight_is_the_api_limit():
    s = safb.Scenario.from_toml("[params]\nthrust_to_weight = 2.0\n")
    assert s.params.max_rotor_speed == safb.Params.paper().with_thrust_to_weight(2.0).max_rotor_speed
    heavy = safb.Scenario.from_toml("[params]\nmass = 0.8\nthrust_to_weight = 2.5\n")
    assert heavy.params.max_rotor_speed == safb.Params(mass=0.8).with_thrust_to_weight(2.5).max_rotor_speed


@pytest.mark.parametrize(
    "text, words",
    [
        ("[params]\nthrust_to_weight = 1.0\n", ["params.thrust_to_weight", "> 1"]),
        ("[params]\nthrust_to_weight = 2.0\nmax_rotor_speed = 300.0\n", ["thrust_to_weight", "max_rotor_speed"]),
        ('[params]\nthrust_to_weight = "2"\n', ["params.thrust_to_weight", "number"]),
    ],
)
def test_params_thrust_to_weight_refusals_name_the_key(text, words):
    with pytest.raises(ValueError) as e:
        safb.Scenario.from_toml(text)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_figure8_file_flies_thrust_to_weight_2():
    s = safb.Scenario.load(REPO / "docs" / "scenarios" / "figure8.toml")
    limit = safb.Params.paper().with_thrust_to_weight(2.0).max_rotor_speed
    assert s.params.max_rotor_speed == limit
    assert f"{limit:.4f}" in (REPO / "docs" / "scenarios" / "figure8.toml").read_text()


# -- 5. output paths checked before the run ------------------------------------------------------


@pytest.mark.parametrize("option", ["--csv", "--plot"])
def test_missing_output_directory_is_refused_before_the_run(tmp_path, capsys, monkeypatch, option):
    pytest.importorskip("matplotlib")
    ran = []
    monkeypatch.setattr(safb, "simulate", lambda *a, **k: ran.append(1))
    target = tmp_path / "nodir" / "run.out"
    code, out, err = _simulate(capsys, _write(tmp_path, "pid.toml", PID), option, target)
    assert code == 1
    assert ran == []
    assert f"{option} {target}" in err and "does not exist" in err
    assert "tmp" not in err.replace(str(tmp_path), "") and "Errno" not in err


def test_output_that_is_a_directory_is_refused(tmp_path, capsys):
    code, out, err = _simulate(capsys, _write(tmp_path, "pid.toml", PID), "--csv", tmp_path)
    assert code == 1 and "is a directory" in err


# -- 6. Ctrl-C ------------------------------------------------------------------------------------


def _interrupt_after(cmd, cwd, seconds):
    """(exit code, stderr, seconds from SIGINT to exit)."""
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(seconds)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, err, time.perf_counter() - sent


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child")
def test_simulate_ctrl_c_exits_130_without_a_traceback(tmp_path):
    cfg = _write(tmp_path, "long.toml", FIGURE8.replace("duration = 3.0", "duration = 100000.0"))
    code, err, _ = _interrupt_after(
        [sys.executable, "-m", "safb", "simulate", str(cfg), "--every", "100000", "--csv", str(tmp_path / "x.csv")],
        tmp_path,
        3.0,
    )
    assert code == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert not list(tmp_path.glob("*.csv"))


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child")
def test_sweep_ctrl_c_answers_within_the_readme_figure(tmp_path):
    pytest.importorskip("pandas")
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        "[scenario]\nduration = 10.0\n[scenario.controller]\nlaw = 'tracking'\n"
        "[samples]\nn = 100000\n'initial_state.attitude[0]' = { dist = 'uniform', low = -0.3, high = 0.3 }\n"
    )
    code, err, latency = _interrupt_after(
        [sys.executable, "-m", "safb", "sweep", str(sweep), "--out", str(tmp_path / "o.csv"), "--no-progress"],
        tmp_path,
        4.0,
    )
    assert code == 130, err
    assert "Traceback" not in err
    # The interrupt is seen within milliseconds, then the interpreter unloads pandas and pyarrow
    # (0.2-0.4 s, up to 1.1 s on a loaded 2-core machine); a chunk left running on a worker
    # thread held the exit for seconds.
    assert latency < 1.5, f"{latency:.2f} s from SIGINT to exit"


# -- 7. a bool where a float belongs names the argument ------------------------------------------


@pytest.mark.parametrize("field", ["mass", "gravity", "drag_factor", "max_rotor_speed"])
def test_params_bool_names_the_argument(field):
    with pytest.raises(TypeError, match=f"^{field} must be a float, got bool"):
        safb.Params(**{field: True})


@pytest.mark.parametrize("field", ["roll", "pitch", "yaw", "altitude"])
def test_setpoint_bool_names_the_argument(field):
    with pytest.raises(TypeError, match=f"^{field} must be a float, got bool"):
        safb.Setpoint(**{field: True})


def test_params_unknown_field_is_named():
    with pytest.raises(TypeError, match="masss"):
        safb.Params(masss=1.0)


def test_with_thrust_to_weight_bool_names_ratio():
    with pytest.raises(TypeError, match="^ratio must be a float, got bool"):
        safb.Params.paper().with_thrust_to_weight(True)


# -- 8. caps, checked up front; no abort under a memory limit -------------------------------------


def _hover():
    return safb.Scenario(initial_state=safb.State.from_paper([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]))


def test_vector_env_num_envs_cap():
    with pytest.raises(ValueError, match="MAX_NUM_ENVS"):
        VecQuadrotor(_hover(), 10**9)
    with pytest.raises(ValueError, match="MAX_NUM_ENVS"):
        VecQuadrotor([_hover()] * (2**20 + 1))


def test_batch_runs_cap():
    s = _hover().replace(duration=0.01)
    with pytest.raises(ValueError, match="MAX_BATCH_RUNS"):
        safb.simulate_batch([s] * (2**20 + 1), record=False)


def test_sweep_caps(tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    from safb import sweeps as sweep

    def ran(*args, **kwargs):
        raise AssertionError("the sweep ran: its cap was not checked up front")

    monkeypatch.setattr(sweep, "_stream", ran)
    s = _hover().replace(duration=0.01)
    samples = {"initial_state.attitude[0]": {"dist": "uniform", "low": -0.1, "high": 0.1}}
    with pytest.raises(ValueError, match="MAX_SWEEP_RUNS"):
        sweep.sweep_to_file(s, tmp_path / "never.csv", samples=samples, n_samples=sweep.MAX_SWEEP_RUNS + 1)
    with pytest.raises(ValueError, match="MAX_FRAME_RUNS"):
        sweep.sweep(s, samples=samples, n_samples=sweep.MAX_FRAME_RUNS + 1)
    with pytest.raises(ValueError, match="MAX_CHUNK"):
        sweep.sweep(s, samples=samples, n_samples=10, chunk=sweep.MAX_CHUNK + 1)


def test_sampled_reference_cap():
    n = safb.reference.MAX_SAMPLES + 1
    with pytest.raises(ValueError, match="MAX_SAMPLES"):
        safb.reference.Samples(t=np.arange(n, dtype=float), position=np.zeros((n, 3)))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS")
def test_under_a_memory_limit_the_vector_env_is_a_memory_error(tmp_path):
    code = (
        "import resource, safb\nfrom safb._safb import VecQuadrotor\n"
        "size = resource.getpagesize() * int(open('/proc/self/statm').read().split()[0])\n"
        "resource.setrlimit(resource.RLIMIT_AS, (size + (256 << 20), resource.RLIM_INFINITY))\n"
        "s = safb.Scenario(initial_state=safb.State.from_paper([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]))\n"
        "try:\n"
        "    VecQuadrotor(s, 2**20)\n"
        "except MemoryError as e:\n"
        "    print('MemoryError', e)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "MemoryError" in proc.stdout
