"""Edges of the Python face: a step that leaves the floats,
Ctrl-C in a long run, files never left half written, resource caps,
small silent-wrong cases, and a failed run's rows kept on request."""

import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import safb
from safb import cli

# --------------------------------------------------------------------------------------------
# 1. No silent non-finite results


def test_step_that_leaves_the_floats_is_refused():
    q = safb.Quadrotor()
    with pytest.raises(safb.SafbError, match="not finite after the step"):
        q.step(np.zeros(12), [1e308] * 4)


def test_derivative_that_overflows_is_refused():
    q = safb.Quadrotor()
    with pytest.raises(safb.SafbError, match="derivative is not finite"):
        q.derivative(np.zeros(12), [1e308] * 4)
    assert np.isfinite(q.derivative(np.zeros(12), [6.4, 0, 0, 0])).all()


# --------------------------------------------------------------------------------------------
# 2. Ctrl-C

_INTERRUPTED = {
    "simulate": "safb.simulate(safb.Scenario(duration=1e4), every=1000)",
    "simulate_tracking": "safb.simulate(safb.Scenario(duration=1e4, controller='tracking'), every=1000)",
    "simulate_batch": (
        "safb.simulate_batch(safb.Scenario(duration=1e3), initial_states=np.zeros((64, 12)), record=False)"
    ),
    "simulate_batch_one_thread": (
        "safb.simulate_batch(safb.Scenario(duration=1e3), initial_states=np.zeros((64, 12)), every=1000, threads=1)"
    ),
}


def _interrupt(call: str) -> "tuple[subprocess.CompletedProcess, float]":
    """A fresh interpreter whose first call is `call`, sent SIGINT 0.5 s in;
    returns the process and the seconds from the signal to its exit."""
    code = "import safb, numpy as np\nprint('go', flush=True)\n" + call + "\nprint('finished', flush=True)\n"
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline().strip() == "go"
    time.sleep(0.5)
    start = time.perf_counter()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=20)
    finally:
        p.kill()
    return subprocess.CompletedProcess(p.args, p.returncode, out, err), time.perf_counter() - start


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child")
@pytest.mark.parametrize("name", sorted(_INTERRUPTED))
def test_ctrl_c_stops_a_long_first_call(name):
    proc, latency = _interrupt(_INTERRUPTED[name])
    assert "finished" not in proc.stdout
    assert "KeyboardInterrupt" in proc.stderr, proc.stderr
    assert "PanicException" not in proc.stderr and "panicked" not in proc.stderr, proc.stderr
    assert latency < 2.0, f"{name}: {latency:.2f} s from SIGINT to exit"


def test_interrupt_is_catchable_and_the_next_call_works():
    code = textwrap.dedent(
        """
        import os, signal, threading, safb, numpy as np
        threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        try:
            safb.simulate_batch(safb.Scenario(duration=1e3), initial_states=np.zeros((16, 12)), record=False)
        except KeyboardInterrupt:
            print("interrupted")
        r = safb.simulate(safb.Scenario(duration=1.0))
        print(len(r))
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30, check=False)
    assert proc.stdout.split() == ["interrupted", "1001"], proc.stderr


# --------------------------------------------------------------------------------------------
# 3. Atomic outputs


@pytest.mark.skipif(sys.platform == "win32", reason="SIGTERM")
def test_sigterm_during_reproduce_leaves_no_partial_file(tmp_path):
    out = tmp_path / "figs"
    env = dict(os.environ, MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "safb", "reproduce", "--out", str(out)]
    for delay in (0.3, 0.9, 1.5):
        p = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.time() + 20
        while not out.exists() and time.time() < deadline:
            time.sleep(0.01)
        time.sleep(delay)
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=20)
        for f in safb.paper_figures():
            csv_path = out / f"fig{f.figure:02d}.csv"
            if csv_path.exists():
                assert csv_path.read_text() == safb.simulate(f.scenario()).to_csv(), csv_path
            png_path = out / f"fig{f.figure:02d}.png"
            if png_path.exists():
                pytest.importorskip("matplotlib.image").imread(png_path)  # a whole PNG
        # no temporary file left behind either (SIGTERM became SystemExit)
        assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
        if (out / "summary.md").exists():
            # summary.md is written last: every figure is there
            assert len(list(out.glob("fig*.csv"))) == 9


def test_atomic_write_removes_its_temporary_file_on_failure(tmp_path):
    from safb._files import atomic_write

    target = tmp_path / "a.csv"
    target.write_text("old")

    def fail(p):
        p.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, fail)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]


# --------------------------------------------------------------------------------------------
# 4. Resource bounds


def test_recording_cap_refuses_before_allocating():
    with pytest.raises(ValueError, match=r"100000001 rows.*max_values = 200000000"):
        safb.simulate(safb.Scenario(duration=1e5))
    with pytest.raises(ValueError, match=r"10000 run\(s\) × 10001 rows"):
        safb.simulate_batch(safb.Scenario(), initial_states=np.zeros((10_000, 12)))
    # the cap is the caller's to move, and counts what is recorded
    with pytest.raises(ValueError, match="max_values = 1000"):
        safb.simulate(safb.Scenario(duration=1.0), max_values=1000)
    assert len(safb.simulate(safb.Scenario(duration=1.0), every=100, max_values=1000)) == 11
    assert (
        len(safb.simulate_batch(safb.Scenario(), initial_states=np.zeros((10_000, 12)), record=False, every=10**6))
        == 10_000
    )
    with pytest.raises(ValueError, match="max_values is 0"):
        safb.simulate(safb.Scenario(duration=1.0), max_values=0)


def test_threads_capped():
    cap = 4 * (os.cpu_count() or 1)
    with pytest.raises(ValueError, match=r"threads is 1000000: at most \d+"):
        safb.simulate_batch(safb.Scenario(duration=0.01), initial_states=np.zeros((2, 12)), threads=10**6)
    with pytest.raises(ValueError, match="threads is"):
        safb.simulate_batch(safb.Scenario(duration=0.01), initial_states=np.zeros((2, 12)), threads=10**30)
    r = safb.simulate_batch(safb.Scenario(duration=0.01), initial_states=np.zeros((2, 12)), threads=min(cap, 4))
    assert len(r) == 2


def test_huge_scenario_file_refused_before_reading(tmp_path):
    big = tmp_path / "big.toml"
    with big.open("wb") as fh:
        fh.truncate(1 << 40)  # 1 TiB, sparse: reading it would take hours
    start = time.perf_counter()
    with pytest.raises(safb.SafbError, match="over the 8388608-byte limit"):
        safb.Scenario.load(big)
    assert time.perf_counter() - start < 1.0
    with pytest.raises(safb.SafbError, match="limit"):
        safb.Scenario.from_toml("#" * (8 << 20) + "\n")


# --------------------------------------------------------------------------------------------
# 5. Small silent-wrong cases


def test_csv_onto_the_scenario_file_refused(tmp_path, capsys, monkeypatch):
    config = tmp_path / "s.toml"
    text = "duration = 0.1\n"
    config.write_text(text)
    assert cli.main(["simulate", str(config), "--csv", str(config)]) == 1
    assert "is the scenario file itself" in capsys.readouterr().err
    assert config.read_text() == text
    monkeypatch.chdir(tmp_path)
    assert cli.main(["simulate", "s.toml", "--csv", "./s.toml"]) == 1
    assert config.read_text() == text


@pytest.mark.parametrize(
    "call",
    [
        lambda: safb.Params(mass=True),
        lambda: safb.Params().replace(mass=True),
        lambda: safb.Params(max_rotor_speed=True),
        lambda: safb.Setpoint(roll=False),
        lambda: safb.Scenario(duration=True),
        lambda: safb.Scenario().replace(dt=True),
        lambda: safb.Scenario(plant={"mass": True}),
        lambda: safb.Quadrotor().step(np.zeros(12), [True, 0.0, 0.0, 0.0]),
        lambda: safb.Quadrotor().step(np.zeros(12), [0.0] * 4, dt=True),
        lambda: safb.Quadrotor().derivative([False] * 12, [0.0] * 4),
        lambda: safb.AdaptiveBackstepping(dt=True),
        lambda: safb.AdaptiveBackstepping().command(np.zeros(12), omega_r=np.True_),
        lambda: safb.Tracking().command(True, np.zeros(12)),
        lambda: safb.Gains(c=[True] * 12),
    ],
)
def test_bools_are_not_floats(call):
    with pytest.raises(TypeError, match="bool"):
        call()


def test_reproduce_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "figures"
    f.write_text("not a directory")
    assert cli.main(["reproduce", "--out", str(f)]) == 1
    err = capsys.readouterr().err
    assert "is a file, not a directory" in err and "Errno" not in err


def test_empty_batch_says_so():
    for kwargs in ({"initial_states": np.zeros((0, 12))}, {"params": []}):
        with pytest.raises(ValueError, match="simulate_batch needs at least one run"):
            safb.simulate_batch(safb.Scenario(), **kwargs)
    with pytest.raises(ValueError, match="simulate_batch needs at least one run"):
        safb.simulate_batch([])


# --------------------------------------------------------------------------------------------
# 6. A failed run's rows, on request


def _tumbling() -> safb.Scenario:
    return safb.Scenario(initial_state=safb.State(attitude=[1.4, 0, 0], rates=[5, 0, 0]), duration=5)


def test_on_error_truncate_keeps_the_rows():
    s = _tumbling()
    r = safb.simulate(s, on_error="truncate")
    assert r.stopped is not None
    n = r.stopped["tick"]
    # The run stops at the first state whose thrust axis has cos φ cos θ below
    # the floor every law refuses (MIN_COS_TILT = 0.01): every kept row is
    # above it, and the plant's step from the last kept row, with the input
    # the rotors delivered, lands below it.
    assert np.all(np.cos(r.x[:, 0]) * np.cos(r.x[:, 2]) >= 0.01)
    quad = safb.Quadrotor(s.plant_params)
    last = r.u[-1]
    following = quad.step(r.x[-1], last, omega_r=quad.actuate(last).omega_r, dt=s.dt)
    assert np.cos(following[0]) * np.cos(following[2]) < 0.01
    # Rolling freely at 5 rad/s from 1.4 rad it would get there after
    # (acos 0.01 − 1.4)/5 = 32.2 ms; the law can only brake the roll.
    assert n >= int((np.arccos(0.01) - 1.4) / 5.0 / s.dt)
    with pytest.raises(safb.SafbError, match=f"stopped at tick {n}"):
        safb.simulate(s)
    assert r.stopped["t"] == pytest.approx(n * s.dt)
    assert "thrust axis degenerate" in r.stopped["error"]
    assert len(r) == n and r.x.shape == (n, 12) and r.estimates.shape == (n, 10)
    np.testing.assert_array_equal(r.k, np.arange(n))
    assert np.isfinite(r.x).all()
    assert r.metrics["finite"] is False
    assert f"stopped at tick {n}" in repr(r)
    # every 10th row of the same run
    r10 = safb.simulate(_tumbling(), every=10, on_error="truncate")
    np.testing.assert_array_equal(r10.k, np.arange(0, n, 10))
    np.testing.assert_array_equal(r10.x, r.x[::10])
    # a whole run is not stopped; the result pickles with it
    assert safb.simulate(safb.Scenario(duration=0.1), on_error="truncate").stopped is None
    back = pickle.loads(pickle.dumps(r))
    assert back.stopped == r.stopped
    with pytest.raises(ValueError, match="on_error"):
        safb.simulate(_tumbling(), on_error="ignore")


def test_truncate_when_the_first_tick_fails():
    s = safb.Scenario(initial_state=safb.State(attitude=[1.565, 0, 0]), duration=1)
    r = safb.simulate(s, on_error="truncate")
    # the very first tick fails: no rows, but still a result that says why
    assert len(r) == 0 and r.stopped is not None and r.stopped["tick"] == 0


# --------------------------------------------------------------------------------------------
# What the property tests found (test_properties.py): each returned inf or NaN before


def test_found_by_the_property_tests():
    with pytest.raises(safb.SafbError, match="b1 = inf"):
        safb.Params(arm_length=1.7976931348623157e308)
    with pytest.raises(safb.SafbError, match="phi10"):
        safb.Scenario(duration=0.05, plant={"mass": 1.7976931348623157e308})
    law = safb.AdaptiveBackstepping()
    x = np.zeros(12)
    x[7] = 5.2589749437908754e157
    before = law.estimates
    with pytest.raises(safb.SafbError, match="adaptation overflowed"):
        law.update(x)
    np.testing.assert_array_equal(law.estimates, before)  # left as it was
    with pytest.raises(safb.SafbError, match="not finite"):
        safb.Quadrotor().rotor_speeds_squared([0.0, 0.0, 0.0, 1.7976931348623157e308])
    with pytest.raises(ValueError, match="too large for a float64"):
        safb.Params(mass=10**400)


def test_scores_that_overflow_are_refused_not_returned():
    s = safb.Scenario(duration=0.05, initial_state=safb.State(attitude=[0.0, 0.0, -1e300], rates=[0.0, 0.0, 1.0]))
    with pytest.raises(safb.SafbError, match="overflowed float64"):
        safb.simulate(s)
    r = safb.simulate(s, on_error="truncate")
    # Every tick ran (the state stays finite; only the scores' sums overflow), so the run keeps
    # all N + 1 rows and names tick N (SimulationResult.stopped's documented rule).
    n = s.steps
    assert n == round(s.duration / s.dt)
    assert len(r) == n + 1 and np.isfinite(r.x).all()
    assert r.stopped is not None and r.stopped["tick"] == n and r.metrics == {}
    with pytest.raises(safb.SafbError, match="run 0: .*overflowed"):
        safb.simulate_batch(s, record=False)
