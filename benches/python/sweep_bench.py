"""Benchmark of safb.sweep (a benchmark, not a test). Needs ``pip install "safb[dask]"``.

Prints, in one run on this machine:

* local, metrics only: ``safb.sweep`` of N runs of 10 s (the paper's law, a Monte
  Carlo over the plant's mass and the initial roll) in M ticks/s, beside a bare ``simulate_batch(record=False)`` of
  the same N scenarios (built beforehand) in the same run;
* Dask: the same sweep of 10 000 runs of 10 s on a 2-worker ``LocalCluster``
  (processes, one thread each) on this machine, against local: the ratio of
  throughputs (cluster start-up not counted);
* memory: peak RSS of a child process writing a sweep to parquet
  (``sweep_to_file``, O(chunk)) for R runs, and of one returning the DataFrame.

    python benches/python/sweep_bench.py                 # 10 000 runs; RSS of 10^5 x 10 s, 10^6 x 0.05 s
    python benches/python/sweep_bench.py --quick         # 2 000 runs; RSS of 10^4 x 10 s
    python benches/python/sweep_bench.py --rss 1000000:10:file   # the full 10^6 x 10 s (about 15 min)

Targets: local >= 12 M ticks/s on 2 cores; Dask within 15 % of local; a 10^6-run
sweep to a file holds no trajectories (its RSS does not grow with the runs).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time

import safb

CODE_RSS = """
import resource, sys, time, numpy as np, safb
from safb.sweeps import sweep_to_file
runs, duration, mode, out = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4]
base = safb.Scenario(controller="paper", duration=duration)
mc = dict(samples={"plant.mass": ("uniform", 0.55, 0.75), "initial_state.attitude[0]": ("uniform", -0.2, 0.2)},
          n_samples=max(runs, 1))
t = time.perf_counter()
if mode == "import":
    import pandas, pyarrow.parquet
elif mode == "file":
    sweep_to_file(base, out, chunk=1000, progress=False, **mc)
else:
    df = safb.sweep(base, chunk=1000, progress=False, **mc)
wall = time.perf_counter() - t
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, wall)
"""


def monte_carlo(n: int) -> dict:
    """n runs: the plant's mass and the initial roll drawn uniformly."""
    return dict(
        samples={"plant.mass": ("uniform", 0.55, 0.75), "initial_state.attitude[0]": ("uniform", -0.2, 0.2)},
        n_samples=n,
        seed=1,
    )


def bare(base: safb.Scenario, n: int, chunk: int) -> float:
    """simulate_batch(record=False) of the same n scenarios (built beforehand), in chunks: ticks/s."""
    from safb import sweeps as module

    mc = monte_carlo(n)
    plan = module._Plan(base, None, mc["samples"], n, 1, mc["seed"])
    scenarios = [plan.build(changes) for _, changes, _ in plan.changes_many(0, n)]
    t = time.perf_counter()
    for i in range(0, n, chunk):
        safb.simulate_batch(scenarios[i : i + chunk], record=False)
    return n * (base.steps + 1) / (time.perf_counter() - t)


def swept(base: safb.Scenario, n: int, chunk: int, executor=None) -> float:
    t = time.perf_counter()
    df = safb.sweep(base, chunk=chunk, executor=executor, progress=False, **monte_carlo(n))
    wall = time.perf_counter() - t
    assert len(df) == n and df.finite.all()
    return n * (base.steps + 1) / wall


def rss(runs: int, duration: float, mode: str) -> tuple:
    out = f"/tmp/safb-sweep-bench-{os.getpid()}.parquet"
    proc = subprocess.run(
        [sys.executable, "-c", CODE_RSS, str(runs), str(duration), mode, out],
        capture_output=True,
        text=True,
        check=True,
    )
    if os.path.exists(out):
        os.unlink(out)
    kb, wall = proc.stdout.split()
    return int(kb) / 1024, float(wall)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs", type=int, help="runs of the throughput comparisons (default 10 000; 2 000 with --quick)")
    ap.add_argument("--chunk", type=int, default=1000)
    ap.add_argument(
        "--rss",
        nargs="*",
        metavar="RUNS:DURATION:MODE",
        help="memory measurements, MODE file (sweep_to_file, parquet) or frame (safb.sweep); default "
        "100000:10:file 1000000:0.05:file 1000000:0.05:frame (--quick: 10000:10:file 10000:10:frame)",
    )
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--repeat", type=int, default=3, help="rounds of (bare, local, Dask); the best of each is compared")
    a = ap.parse_args()
    n = a.runs or (2000 if a.quick else 10_000)
    specs = (
        a.rss
        if a.rss is not None
        else (
            ["10000:10:file", "10000:10:frame"]
            if a.quick
            else ["100000:10:file", "1000000:0.05:file", "1000000:0.05:frame"]
        )
    )
    base = safb.Scenario(controller="paper", duration=10.0)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(
        f"safb {safb.__version__}, {cores} cores, load {os.getloadavg()[0]:.2f}; {n} runs of 10 s "
        f"(paper law; Monte Carlo over the mass and the initial roll), chunk {a.chunk}"
    )

    # The machine may be shared: the measurements alternate (bare, local, Dask) for
    # --repeat rounds, every figure is printed, the best of each is compared.
    swept(base, min(n, 200), a.chunk)  # warm up
    cluster = client = None
    if not a.no_dask:
        from dask.distributed import Client, LocalCluster

        t = time.perf_counter()
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        print(
            "dask    2-worker LocalCluster (processes, 1 thread each) started in "
            f"{time.perf_counter() - t:.1f} s (not counted)"
        )
        swept(base, min(n, 200), a.chunk, client)  # warm up the workers
    best = {"bare": 0.0, "local": 0.0, "dask": 0.0}
    try:
        for r in range(a.repeat):
            got = {"bare": bare(base, n, a.chunk), "local": swept(base, n, a.chunk)}
            if client is not None:
                got["dask"] = swept(base, n, a.chunk, client)
            for k, v in got.items():
                best[k] = max(best[k], v)
            print(
                f"round {r + 1}: " + ", ".join(f"{k} {v / 1e6:.2f}" for k, v in got.items()) + " M ticks/s "
                f"(load {os.getloadavg()[0]:.2f})",
                flush=True,
            )
    finally:
        if client is not None:
            client.close()
            cluster.close()
    b, s, d = best["bare"], best["local"], best["dask"]
    print(f"local   bare simulate_batch(record=False): {b / 1e6:6.2f} M ticks/s (best of {a.repeat})")
    print(
        f"local   safb.sweep (metrics only):         {s / 1e6:6.2f} M ticks/s  "
        f"({100 * s / b:.1f} % of bare; target >= 12)"
    )
    if client is not None:
        print(f"dask    safb.sweep on the LocalCluster:    {d / 1e6:6.2f} M ticks/s")
        print(f"dask / local: {d / s:.3f} (target >= 0.85)")

    mb0, _ = rss(0, 1.0, "import")
    print(f"memory  after the imports (safb, numpy, pandas, pyarrow): peak RSS {mb0:7.1f} MB")
    for spec in specs:
        runs_s, dur_s, mode = spec.split(":")
        runs, dur = int(runs_s), float(dur_s)
        mb, wall = rss(runs, dur, mode)
        ticks = runs * (round(dur / 1e-3) + 1)
        what = "sweep_to_file (parquet)" if mode == "file" else "safb.sweep -> DataFrame"
        print(
            f"memory  {what:24s} {runs:>8d} runs of {dur:g} s: peak RSS {mb:7.1f} MB (+{mb - mb0:.1f}), "
            f"{wall:.1f} s ({ticks / wall / 1e6:.2f} M ticks/s)",
            flush=True,
        )
    base_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"(this process, with the cluster and {n}-run frames: peak RSS {base_mb:.0f} MB)")


if __name__ == "__main__":
    main()
