"""safb.sweep: grids, the Monte Carlo sampler, seeds independent of chunking and
executor, local = Dask, validation before anything runs, files written whole or
not at all, and the extra's ImportError."""

import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import safb

pd = pytest.importorskip("pandas", reason='safb.sweep needs the dask extra: pip install "safb[dask]"')
from safb import sweeps as sweep_module  # noqa: E402
from safb.sweeps import METRIC_COLUMNS, load_sweep, sweep_to_file  # noqa: E402

BASE = safb.Scenario(controller="tracking", duration=0.3)
GRID = {"controller": ["tracking", "pid"], "plant.mass": [0.6, 0.65, 0.8]}
SAMPLES = {
    "initial_state.attitude[0]": {"dist": "uniform", "low": -0.2, "high": 0.2},
    "noise.angle": {"dist": "normal", "mean": 0.002, "std": 0.001, "low": 0.0},
}
METRICS = [n for n, _ in METRIC_COLUMNS]


def small(**kw):
    args = dict(grid=GRID, samples=SAMPLES, n_samples=3, seed=11, progress=False)
    args.update(kw)
    return safb.sweep(BASE, **args)


def test_grid_is_the_product_of_its_axes_with_the_right_columns():
    grid = {"controller": ["tracking", "pid"], "plant.mass": [0.6, 0.8], "tracking_gains.roll.c1": [8.0, 10.0, 12.0]}
    df = safb.sweep(BASE, grid=grid, progress=False)
    assert len(df) == 2 * 2 * 3
    assert list(df.columns) == ["run", *grid, "seed", "error", *METRICS]
    assert list(df.run) == list(range(12))
    # the product, last axis fastest
    got = list(zip(df["controller"], df["plant.mass"], df["tracking_gains.roll.c1"]))
    want = [(c, m, k) for c in grid["controller"] for m in grid["plant.mass"] for k in grid["tracking_gains.roll.c1"]]
    assert got == want
    assert df.error.isna().all() and df.finite.all() and (df.ticks == BASE.steps + 1).all()
    assert df.seed.nunique() == 12
    # the laws differ, the masses matter
    assert df.groupby("controller").position_rms.mean().nunique() == 2
    assert df[df["plant.mass"] == 0.8].position_rms.min() > df[df["plant.mass"] == 0.6].position_rms.max()


def test_a_row_is_the_run_of_its_scenario():
    df = small()
    assert len(df) == 6 * 3
    row = df.iloc[7]
    s = BASE.replace(
        controller=row["controller"],
        plant=dict(BASE.plant, mass=row["plant.mass"]),
        initial_state=safb.State(attitude=[row["initial_state.attitude[0]"], 0.0, 0.0]),
        noise=dict(BASE.noise, angle=row["noise.angle"], seed=int(row["seed"])),
    )
    r = safb.simulate(s)
    m = safb.study.study_metrics(r.metrics, estimate_names=r.estimate_names)
    assert row.position_rms == r.metrics["position_rms"] and row.max_tilt == r.metrics["max_tilt"]
    assert (
        row.attitude_effort == r.metrics["attitude_effort"]
        and row.overshoot_percent_z == r.metrics["overshoot_percent"][2]
    )
    # the columns are result.metrics' keys (a per-axis one as _x, _y, _z), in the same units
    fields = {name for name, _, kind in safb.METRIC_FIELDS if kind != "xyz"}
    fields |= {f"{name}_{a}" for name, _, kind in safb.METRIC_FIELDS if kind == "xyz" for a in "xyz"}
    assert set(METRICS) == fields | {"estimate_excursion_name"}
    for name in METRICS:  # every column is the studies' metric, to the bit (None: NaN / <NA>)
        got, want = row[name], m[name]
        if want is None:
            assert pd.isna(got), name
        else:
            assert got == want and type(want)(got) == want, name
    # the noise seed is the run's: another seed gives another run
    other = safb.simulate(s.replace(noise=dict(s.noise, seed=int(row["seed"]) + 1))).metrics
    assert other["position_rms"] != m["position_rms"]


def test_same_seed_same_rows_in_any_chunking():
    a = small(chunk=1000)
    for chunk in (1, 4, 7):
        pd.testing.assert_frame_equal(small(chunk=chunk), a)
    pd.testing.assert_frame_equal(small(chunk=5, threads=1), a)
    b = small(seed=12)
    assert not np.array_equal(b["initial_state.attitude[0]"], a["initial_state.attitude[0]"])
    assert not np.array_equal(b.seed, a.seed)


def test_seeds_repeat_each_point_with_its_own_seed():
    df = safb.sweep(
        BASE.replace(noise=dict(BASE.noise, angle=0.01)), grid={"plant.mass": [0.6, 0.7]}, seeds=4, progress=False
    )
    assert list(df["plant.mass"]) == [0.6] * 4 + [0.7] * 4
    assert df.seed.nunique() == 8 and df.position_rms.nunique() == 8
    # noise.seed as an axis wins over the derived seed
    df = safb.sweep(BASE.replace(noise=dict(BASE.noise, angle=0.01)), grid={"noise.seed": [5, 5]}, progress=False)
    assert df.position_rms[0] == df.position_rms[1]


def test_the_sampler():
    plan = sweep_module._Plan(
        BASE,
        None,
        {"plant.mass": ("uniform", 0.5, 0.9), "noise.angle": {"dist": "normal", "mean": 0.01, "std": 0.002}},
        4000,
        1,
        5,
    )
    draws = np.array([plan.changes(i)[0] for i in range(plan.size)])
    mass, angle = draws[:, 0], draws[:, 1]
    assert mass.min() >= 0.5 and mass.max() <= 0.9
    assert abs(mass.mean() - 0.7) < 0.01 and abs(mass.std() - 0.4 / math.sqrt(12)) < 0.005
    assert abs(angle.mean() - 0.01) < 2e-4 and abs(angle.std() - 0.002) < 1e-4
    assert abs(np.corrcoef(mass, angle)[0, 1]) < 0.05
    # run i's draw depends on (seed, i) only
    again = sweep_module._Plan(
        BASE,
        {"controller": ["pid"]},
        {"plant.mass": ("uniform", 0.5, 0.9), "noise.angle": ("normal", 0.01, 0.002)},
        4000,
        1,
        5,
    )
    assert again.changes(1234)[0][1:] == list(draws[1234])
    clipped = sweep_module._Plan(
        BASE, None, {"plant.mass": {"dist": "normal", "mean": 0.65, "std": 1.0, "low": 0.3}}, 500, 1, 1
    )
    assert min(clipped.changes(i)[0][0] for i in range(500)) == 0.3


@pytest.mark.parametrize(
    "kw, named",
    [
        ({"grid": {"plant.mas": [0.6]}}, "plant.mas"),
        ({"grid": {"plnt.mass": [0.6]}}, "plnt"),
        ({"grid": {"initial_state.attitude[3]": [0.1]}}, "initial_state.attitude[3]"),
        ({"grid": {"tracking_gains.roll.c9": [1.0]}}, "tracking_gains.roll.c9"),
        ({"grid": {"controller": ["tracking", "lqr"]}}, "'lqr'"),
        ({"grid": {"plant.mass": [0.6, -1.0]}}, "-1.0"),
        ({"grid": {"noise.angle": [0.01, float("nan")]}}, "noise.angle"),
        ({"grid": {"plant.mass": 0.6}}, "plant.mass"),
        ({"samples": {"plant.mass": ("uniform", 0.9, 0.5)}, "n_samples": 3}, "plant.mass"),
        ({"samples": {"plant.mass": ("uniform", -0.5, 0.5)}, "n_samples": 3}, "plant.mass"),
        ({"samples": {"noise.angle": {"dist": "normal", "mean": 0.0, "std": -1.0}}, "n_samples": 3}, "noise.angle"),
        ({"samples": {"noise.angle": {"dist": "gamma"}}, "n_samples": 3}, "noise.angle"),
        ({"samples": {"noise.angle": ("uniform", 0, 1)}}, "n_samples"),
    ],
)
def test_a_bad_axis_is_refused_before_anything_runs(monkeypatch, kw, named):
    def boom(*a, **k):
        raise AssertionError("a run started")

    monkeypatch.setattr(safb, "simulate_batch", boom)
    monkeypatch.setattr(safb, "simulate", boom)
    with pytest.raises(ValueError) as e:
        safb.sweep(BASE, progress=False, **kw)
    assert named in str(e.value)


def test_a_sampled_value_outside_the_domain_is_a_row_with_its_error():
    df = safb.sweep(
        BASE, samples={"plant.mass": {"dist": "normal", "mean": 0.1, "std": 0.2}}, n_samples=20, seed=3, progress=False
    )
    bad = df["plant.mass"] <= 0
    assert bad.any() and (~bad).any()
    assert df.error[bad].str.contains("plant.mass").all() and df.error[~bad].isna().all()
    assert not df.finite[bad].any() and df.position_rms[bad].isna().all() and df.position_rms[~bad].notna().all()


def test_a_run_the_core_stops_does_not_stop_its_chunk():
    s = safb.Scenario(controller="paper", duration=0.5)
    df = safb.sweep(s, grid={"initial_state.attitude[0]": [0.1, 3.0, 0.2]}, chunk=3, progress=False)
    assert list(df.finite) == [True, False, True]
    assert (
        df.error[0] is pd.NA and df.error[2] is pd.NA and "stopped" in df.error[1] and not df.error[1].startswith("run")
    )
    assert df.position_rms[[0, 2]].notna().all() and math.isnan(df.position_rms[1])
    alone = safb.sweep(s, grid={"initial_state.attitude[0]": [0.2]}, progress=False)
    assert alone.position_rms[0] == df.position_rms[2]


def test_trajectories_only_when_asked():
    df, traj = small(keep_trajectories=[2, 9])
    assert sorted(traj) == [2, 9]
    assert traj[9].x.shape == (BASE.steps + 1, 12)
    assert traj[9].metrics["position_rms"] == df.position_rms[9]
    with pytest.raises(ValueError, match="keep_trajectories"):
        small(keep_trajectories=[99])


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as c:
            yield c


def test_local_and_dask_give_identical_frames(client):
    local = small(chunk=5)
    dask = small(chunk=4, executor=client)
    pd.testing.assert_frame_equal(dask, local)
    df, traj = small(chunk=3, executor=client, keep_trajectories=[4])
    pd.testing.assert_frame_equal(df, local)
    assert traj[4].metrics["position_rms"] == local.position_rms[4]


def test_dask_file_and_interrupt(client, tmp_path, monkeypatch):
    out = tmp_path / "runs.parquet"
    n = sweep_to_file(
        BASE, out, grid=GRID, samples=SAMPLES, n_samples=3, seed=11, chunk=2, executor=client, progress=False
    )
    assert n == 18
    pd.testing.assert_frame_equal(pd.read_parquet(out), small(), check_dtype=False)

    # Ctrl-C after the first chunk: the outstanding tasks are cancelled, no file.
    calls = []

    def interrupt(plan, cols):
        calls.append(cols)
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_module, "_frame", interrupt)
    out2 = tmp_path / "cut.parquet"
    with pytest.raises(KeyboardInterrupt):
        sweep_to_file(
            BASE, out2, grid=GRID, samples=SAMPLES, n_samples=30, seed=11, chunk=2, executor=client, progress=False
        )
    assert calls and list(tmp_path.iterdir()) == [out]
    deadline = time.time() + 10
    while client.processing() and any(client.processing().values()) and time.time() < deadline:
        time.sleep(0.05)
    assert not any(client.processing().values())


@pytest.mark.parametrize("ext", ["parquet", "csv"])
def test_files_hold_the_frame(tmp_path, ext):
    out = tmp_path / f"runs.{ext}"
    assert sweep_to_file(BASE, out, grid=GRID, samples=SAMPLES, n_samples=3, seed=11, chunk=4, progress=False) == 18
    back = pd.read_parquet(out) if ext == "parquet" else pd.read_csv(out)
    want = small()
    assert list(back.columns) == list(want.columns)
    assert list(back.run) == list(range(18))
    np.testing.assert_array_equal(back.position_rms.to_numpy(), want.position_rms.to_numpy())
    np.testing.assert_array_equal(back.seed.to_numpy().astype(np.uint64), want.seed.to_numpy())
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
    with pytest.raises(ValueError, match="extension"):
        sweep_to_file(BASE, tmp_path / "runs.xlsx", grid=GRID, progress=False)


def test_an_interrupted_file_leaves_nothing(tmp_path, monkeypatch):
    real = sweep_module._run_chunk
    seen = []

    def second_interrupts(plan, start, stop, keep=(), threads=None):
        seen.append(start)
        if len(seen) == 3:
            raise KeyboardInterrupt
        return real(plan, start, stop, keep, threads)

    monkeypatch.setattr(sweep_module, "_run_chunk", second_interrupts)
    for ext in ("parquet", "csv"):
        seen.clear()
        with pytest.raises(KeyboardInterrupt):
            sweep_to_file(
                BASE, tmp_path / f"runs.{ext}", grid=GRID, samples=SAMPLES, n_samples=3, chunk=2, progress=False
            )
    assert list(tmp_path.iterdir()) == []


SWEEP_TOML = """
seed = 11
chunk = 4
[scenario]
duration = 0.3
[scenario.controller]
law = "tracking"

[grid]
controller = ["tracking", "pid"]
"plant.mass" = [0.6, 0.65, 0.8]

[samples]
n = 3
"initial_state.attitude[0]" = { dist = "uniform", low = -0.2, high = 0.2 }
"noise.angle" = { dist = "normal", mean = 0.002, std = 0.001, low = 0.0 }
"""


def run_sweep_cli(*args, cwd):
    code = "import sys; from safb.sweeps import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_cli_writes_the_sweep(tmp_path):
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP_TOML)
    spec = load_sweep(cfg)
    assert spec["n_samples"] == 3 and spec["chunk"] == 4 and spec["scenario"] == BASE
    proc = run_sweep_cli(str(cfg), "--out", "runs.parquet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "wrote 18 runs" in proc.stdout and "run/s" in proc.stderr  # the bar
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "runs.parquet"), small(), check_dtype=False)
    bad = tmp_path / "bad.toml"
    bad.write_text(SWEEP_TOML.replace('"plant.mass"', '"plant.masss"'))
    proc = run_sweep_cli(str(bad), "--out", "x.csv", "--no-progress", cwd=tmp_path)
    assert proc.returncode == 1 and "plant.masss" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.csv").exists()
    bad.write_text(SWEEP_TOML + "\nworkers = 3\n")
    proc = run_sweep_cli(str(bad), "--out", "x.csv", cwd=tmp_path)
    assert proc.returncode == 1 and "workers" in proc.stderr


def test_ctrl_c_leaves_no_output_file(tmp_path):
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(
        'chunk = 20\n[scenario]\nduration = 0.5\n[grid]\n"plant.mass" = ['
        + ", ".join(str(0.5 + 0.0001 * i) for i in range(4000))
        + "]\n"
    )
    code = "import sys; from safb.sweeps import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(cfg), "--out", "runs.parquet", "--no-progress"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.time() + 60
        while not [p for p in tmp_path.iterdir() if p.name.startswith(".runs.tmp")]:
            assert proc.poll() is None and time.time() < deadline, proc.communicate()
            time.sleep(0.02)
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted; nothing written" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.toml"]


def test_without_the_extra_a_clear_import_error(tmp_path):
    code = textwrap.dedent(
        """
        import sys
        sys.modules["pandas"] = None
        import safb
        s = safb.simulate(safb.Scenario(duration=0.1))  # the core works without the extra
        try:
            safb.sweep(safb.Scenario(duration=0.1), grid={"plant.mass": [0.6]})
        except ImportError as e:
            print(e)
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert 'pip install "safb[dask]"' in proc.stdout and "pandas" in proc.stdout


def test_the_lines_for_safb_cli(tmp_path):
    """What cli.py registers as `safb sweep`: a subparser with add_arguments, run_args."""
    import argparse

    from safb.sweeps import add_arguments, run_args

    parser = argparse.ArgumentParser(prog="safb")
    sub = parser.add_subparsers(dest="command", required=True)
    add_arguments(sub.add_parser("sweep"))
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP_TOML)
    out = tmp_path / "runs.csv"
    args = parser.parse_args(["sweep", str(cfg), "--out", str(out), "--no-progress", "--chunk", "5"])
    assert args.command == "sweep" and run_args(args) == 0
    assert len(pd.read_csv(out)) == 18


def test_dask_with_worker_processes_gives_the_local_frame():
    # Separate worker processes: scenarios, results and errors cross process
    # boundaries by pickling, which a threaded cluster never exercises.
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            pids = set(c.run(os.getpid).values())
            assert len(pids) == 2 and os.getpid() not in pids
            df, traj = small(chunk=4, executor=c, keep_trajectories=[5])
    local, local_traj = small(keep_trajectories=[5])
    pd.testing.assert_frame_equal(df, local)
    np.testing.assert_array_equal(traj[5].x, local_traj[5].x)


def test_concurrent_futures_executors_give_the_local_frame():
    import concurrent.futures
    import multiprocessing

    local = small()
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        pd.testing.assert_frame_equal(small(chunk=4, executor=ex, threads=1), local)
    # Worker processes started fresh (spawn): a fork would copy the parent's rayon pool without its threads.
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        df, traj = small(chunk=5, executor=ex, keep_trajectories=[3])
    pd.testing.assert_frame_equal(df, local)
    assert traj[3].metrics["position_rms"] == local.position_rms[3]
    with pytest.raises(TypeError, match="executor"):
        small(executor=object())
