"""Benchmark of the safb Python package (a benchmark, not a test).

Prints, in one run on this machine:

* ``simulate`` of the paper's figure 2 (10 s at 1 kHz, every array recorded)
  beside the same discrete algorithm as a pure-Python loop and
  ``scipy.integrate.solve_ivp`` on the continuous closed loop, as ratios;
* one ``AdaptiveBackstepping.update`` called from Python with a numpy 12-vector;
* the tracking law's per-call cost from Python (``Tracking.command`` +
  ``adapt``, ``update``, ``command`` alone) with a 2-sample and a 50 001-sample
  ``Samples`` reference, and their ratio (O(1): within 10 %);
* ``simulate_batch``: M runs of 10 s, every 10th tick recorded, for
  M = 1 … 10 000 (wall time, ticks per second, peak memory against the bytes
  recorded, each M in a fresh process), and the thread scaling 1 → 2.

    python benches/python/bench.py            # everything (about a minute)
    python benches/python/bench.py --quick    # M up to 1 000, fewer repeats
    python benches/python/bench.py --calls    # the per-call costs alone

Targets: simulate <= 2 ms, update <= 1 us (the paper law's <= 0.5 us),
Tracking.command + adapt <= 1.5 us, the same with 2 and 50 001 samples, 1 000 runs <= 1 s
(>= 10 M ticks/s), parallel efficiency >= 90 % from 1 to 2 threads, memory
growing only with what is recorded.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

import safb

FIG = 2
STEPS = 10_000
DT = 1e-3


def median_time(fn, repeats: int, inner: int = 1) -> float:
    """Median wall time of one call of fn [s] over `repeats` samples of `inner` calls."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return statistics.median(samples)


# --- the same discrete algorithm in pure Python (MODEL.md §2, §4, §4.1) -----------------

G, M, L, IX, IY, IZ, JR, B, D = 9.81, 0.65, 0.23, 7.5e-3, 7.5e-3, 1.3e-3, 6.5e-5, 3.13e-5, 7.5e-7
A1, A2, A3, A4, A5 = (IY - IZ) / IX, JR / IX, (IZ - IX) / IY, JR / IY, (IX - IY) / IZ
B1, B2, B3 = L / IX, L / IY, 1.0 / IZ
TRUE_PHI = [B1, A2, A1, B2, -A4, A3, B3, A5, G, 1.0 / M]


def derivative(x, u1, u2, u3, u4, wr):
    phi, phd, th, thd, ps, psd = x[0], x[1], x[2], x[3], x[4], x[5]
    sphi, cphi, sth, cth, sps, cps = (
        math.sin(phi),
        math.cos(phi),
        math.sin(th),
        math.cos(th),
        math.sin(ps),
        math.cos(ps),
    )
    ta = u1 / M
    return [
        phd,
        A1 * thd * psd - A2 * thd * wr + B1 * u2,
        thd,
        A3 * phd * psd + A4 * phd * wr + B2 * u3,
        psd,
        A5 * phd * thd + B3 * u4,
        x[7],
        cphi * cth * ta - G,
        x[9],
        (cphi * sth * cps + sphi * sps) * ta,
        x[11],
        (cphi * sth * sps - sphi * cps) * ta,
    ]


def pure_python_fig2(c=(2.0, 0.01, 0.01, 0.01), gamma=0.01, steps=STEPS, dt=DT, wmax2=None):
    """Figure 2 as a plain Python loop, recording every array safb records."""
    c2, c4, c6, c8 = c
    f = list(TRUE_PHI)
    x = [0.1] + [0.0] * 11
    wr = 0.0
    rec_t, rec_x, rec_u, rec_f, rec_w, rec_s = [], [], [], [], [], []
    for k in range(steps + 1):
        phi, phd, th, thd, ps, psd = x[0], x[1], x[2], x[3], x[4], x[5]
        cc = math.cos(phi) * math.cos(th)
        u1 = (f[8] - x[6] - c8 * x[7]) / (f[9] * cc)
        u2 = (f[1] * thd * wr - f[2] * thd * psd - phi - c2 * phd) / f[0]
        u3 = (f[4] * phd * wr - f[5] * phd * psd - th - c4 * thd) / f[3]
        u4 = (-f[7] * phd * thd - ps - c6 * psd) / f[6]
        coll, yaw, roll, pitch = u1 / B * 0.25, u4 / D * 0.25, u2 / B * 0.5, u3 / B * 0.5
        w = [coll - yaw - pitch, coll + yaw - roll, coll - yaw + pitch, coll + yaw + roll]
        sat = False
        for i in range(4):
            wi = w[i]
            ci = 0.0 if (not math.isfinite(wi) or wi < 0.0) else (wmax2 if wmax2 is not None and wi > wmax2 else wi)
            sat |= ci != wi
            w[i] = ci
        a1, a2, a3, a4 = (
            B * (w[0] + w[1] + w[2] + w[3]),
            B * (w[3] - w[1]),
            B * (w[2] - w[0]),
            D * (w[1] + w[3] - w[0] - w[2]),
        )
        new_wr = math.sqrt(w[1]) + math.sqrt(w[3]) - math.sqrt(w[0]) - math.sqrt(w[2])
        rec_t.append(k * dt)
        rec_x.append(list(x))
        rec_u.append((a1, a2, a3, a4))
        rec_f.append(list(f))
        rec_w.append(wr)
        rec_s.append(sat)
        if k == steps:
            break
        zd = x[7]
        f[0] += dt * gamma * phd * a2
        f[1] += dt * -gamma * phd * thd * wr
        f[2] += dt * gamma * phd * thd * psd
        f[3] += dt * gamma * thd * a3
        f[4] += dt * -gamma * phd * thd * wr
        f[5] += dt * gamma * phd * thd * psd
        f[6] += dt * gamma * psd * a4
        f[7] += dt * gamma * phd * thd * psd
        f[8] += dt * -gamma * zd
        f[9] += dt * gamma * zd * cc * a1
        h = dt
        k1 = derivative(x, a1, a2, a3, a4, new_wr)
        k2 = derivative([xi + 0.5 * h * ki for xi, ki in zip(x, k1)], a1, a2, a3, a4, new_wr)
        k3 = derivative([xi + 0.5 * h * ki for xi, ki in zip(x, k2)], a1, a2, a3, a4, new_wr)
        k4 = derivative([xi + h * ki for xi, ki in zip(x, k3)], a1, a2, a3, a4, new_wr)
        x = [xi + h / 6.0 * (p + 2.0 * (q + r) + s) for xi, p, q, r, s in zip(x, k1, k2, k3, k4)]
        wr = new_wr
    return {
        "t": np.array(rec_t),
        "x": np.array(rec_x),
        "u": np.array(rec_u),
        "estimates": np.array(rec_f),
        "omega_r": np.array(rec_w),
        "saturated": np.array(rec_s),
    }


def solve_ivp_fig2(rtol=1e-9, atol=1e-12):
    """The continuous closed loop of figure 2 (22 states: x and φ̂), at 1 kHz output."""
    from scipy.integrate import solve_ivp

    c2, c4, c6, c8, gamma = 2.0, 0.01, 0.01, 0.01, 0.01

    def rhs(_t, y):
        x, f = y[:12], y[12:]
        phi, phd, th, thd, ps, psd = x[0], x[1], x[2], x[3], x[4], x[5]
        cc = math.cos(phi) * math.cos(th)
        u1 = (f[8] - x[6] - c8 * x[7]) / (f[9] * cc)
        # Ωr of the command itself: the continuous loop has no zero-order hold, so
        # U and Ωr are solved together by two fixed-point passes (Ωr enters U2, U3
        # only through θ̇·Ωr and φ̇·Ωr, so the loop contracts at once).
        coll = u1 / B * 0.25
        u4p = (-f[7] * phd * thd - ps - c6 * psd) / f[6]
        yaw = u4p / D * 0.25
        u2p0 = -phi - c2 * phd
        u3p0 = -th - c4 * thd
        wr = 0.0
        for _ in range(2):
            u2 = (f[1] * thd * wr - f[2] * thd * psd + u2p0) / f[0]
            u3 = (f[4] * phd * wr - f[5] * phd * psd + u3p0) / f[3]
            roll, pitch = u2 / B * 0.5, u3 / B * 0.5
            w = [
                max(coll - yaw - pitch, 0.0),
                max(coll + yaw - roll, 0.0),
                max(coll - yaw + pitch, 0.0),
                max(coll + yaw + roll, 0.0),
            ]
            wr = math.sqrt(w[1]) + math.sqrt(w[3]) - math.sqrt(w[0]) - math.sqrt(w[2])
        dx = derivative(x, u1, u2, u3, u4p, wr)
        df = [
            gamma * phd * u2,
            -gamma * phd * thd * wr,
            gamma * phd * thd * psd,
            gamma * thd * u3,
            -gamma * phd * thd * wr,
            gamma * phd * thd * psd,
            gamma * psd * u4p,
            gamma * phd * thd * psd,
            -gamma * x[7],
            gamma * x[7] * cc * u1,
        ]
        return dx + df

    y0 = [0.1] + [0.0] * 11 + TRUE_PHI
    t_eval = np.linspace(0.0, STEPS * DT, STEPS + 1)
    return solve_ivp(rhs, (0.0, STEPS * DT), y0, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol)


# --- the batch runs, each in a fresh process so peak memory is its own -------------------


def batch_child(m: int, every: int, threads: int | None) -> dict:
    scenario = safb.Scenario.paper(FIG)
    rng = np.random.default_rng(0)
    x0 = np.zeros((m, 12))
    x0[:, 0] = rng.uniform(-0.3, 0.3, m)  # φ(0)
    x0[:, 2] = rng.uniform(-0.3, 0.3, m)  # θ(0)
    x0[:, 4] = rng.uniform(-0.3, 0.3, m)  # ψ(0)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    res = safb.simulate_batch(scenario, initial_states=x0, every=every, threads=threads)
    wall = time.perf_counter() - t0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    recorded = sum(getattr(res, a).nbytes for a in ("t", "k", "x", "u", "estimates", "omega_r", "saturated"))
    return {
        "m": m,
        "every": every,
        "threads": threads,
        "wall_s": wall,
        "ticks_per_s": m * scenario.steps / wall,
        "rss_growth_mb": (rss1 - rss0) / 1024.0,
        "recorded_mb": recorded / 1e6,
    }


def batch(m: int, every: int = 10, threads: int | None = None, repeats: int = 1) -> dict:
    """Best of `repeats` fresh-process runs (the machine is shared: the minimum is the least disturbed)."""
    best = None
    for _ in range(repeats):
        out = subprocess.run(
            [sys.executable, __file__, "--child", str(m), str(every), str(threads or 0)],
            check=True,
            capture_output=True,
            text=True,
            # numpy's OpenBLAS pool would otherwise spin on the cores the batch runs on.
            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
        )
        r = json.loads(out.stdout)
        if best is None or r["wall_s"] < best["wall_s"]:
            best = r
    return best


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (else the platform's)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def tracking_calls(reps: int) -> None:
    """Tracking.command + adapt, update and command from Python, per call, against the reference's length."""
    n_calls = 2000
    x = np.zeros(12)
    x[6] = 1.0
    times = [k * DT for k in range(n_calls)]

    def law_with(n: int) -> safb.Tracking:
        t = np.linspace(0.0, 100.0, n)
        position = np.column_stack([np.cos(0.1 * t), np.sin(0.1 * t), np.ones(n)])
        return safb.Tracking(reference=safb.reference.Samples(t=t, position=position))

    def per_call(n: int, body) -> float:
        law = law_with(n)
        t0 = time.perf_counter()
        body(law)
        return (time.perf_counter() - t0) / n_calls

    def compare(body) -> tuple[float, float]:
        """The best of `reps` runs of each, interleaved (a shared machine's load hits both alike)."""
        small, large = [], []
        for _ in range(reps):
            small.append(per_call(2, body))
            large.append(per_call(50_001, body))
        return min(small), min(large)

    def command_adapt(law):
        command, adapt = law.command, law.adapt
        for t in times:
            adapt(command(t, x))

    def update(law):
        upd = law.update
        for t in times:
            upd(t, x)

    def command_only(law):
        command = law.command
        for t in times:
            command(t, x)

    def point_command_adapt(law):
        command, adapt = law.command, law.adapt
        point = {"position": [0.0, 0.0, 1.0], "velocity": [0.1, 0.0, 0.0]}
        for t in times:
            adapt(command(t, x, reference=point))

    print("\n## Tracking from Python, per call (best of interleaved runs), a Samples reference of 2 and 50 001 samples")
    print("                                   2 samples   50 001 samples   ratio   (target: ratio within 10 %)")
    for name, body, target in (
        ("command + adapt", command_adapt, "<= 1500 ns"),
        ("update", update, ""),
        ("command", command_only, ""),
    ):
        small, large = compare(body)
        print(f"  {name:30s} {small * 1e9:8.0f} ns  {large * 1e9:10.0f} ns   {large / small:6.3f}   {target}")
    t_point = min(per_call(2, point_command_adapt) for _ in range(reps))
    print(f"  command(reference=point) + adapt {t_point * 1e9:6.0f} ns   (a dict point each tick)")

    fresh = safb.AdaptiveBackstepping(gains=safb.Gains.paper_pitch_yaw())
    states = [np.ascontiguousarray(row) for row in safb.simulate(safb.Scenario.paper(5)).x[:1000]]

    def paper_updates():
        ctrl = fresh.__copy__()
        upd = ctrl.update
        for xs in states:
            upd(xs)

    t_paper = min(median_time(paper_updates, repeats=1) for _ in range(reps * 2)) / len(states)
    print(f"  AdaptiveBackstepping.update      {t_paper * 1e9:6.0f} ns   (target <= 500 ns)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="M up to 1 000, fewer repeats")
    ap.add_argument("--calls", action="store_true", help="the per-call costs alone")
    ap.add_argument("--child", nargs=3, type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        m, every, threads = args.child
        print(json.dumps(batch_child(m, every, threads or None)))
        return

    reps = 5 if args.quick else 20
    print(
        f"safb {safb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
        f"{platform.machine()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}"
    )
    print(f"CPU: {cpu_model()}")
    if args.calls:
        tracking_calls(reps)
        return

    # 1. simulate, figure 2, all arrays recorded -------------------------------------------
    scenario = safb.Scenario.paper(FIG)
    res = safb.simulate(scenario)
    t_sim = median_time(lambda: safb.simulate(scenario), repeats=reps, inner=5)
    py = pure_python_fig2()
    t_py = median_time(pure_python_fig2, repeats=3 if args.quick else 5)
    dev_py = float(np.max(np.abs(py["x"] - res.x)))
    sol = solve_ivp_fig2()
    t_ivp = median_time(solve_ivp_fig2, repeats=1 if args.quick else 3)
    dev_ivp = abs(float(sol.y[0, -1]) - float(res.x[-1, 0])) / 0.1
    print("\n## simulate, figure 2: 10 s at 1 kHz, every array recorded (median per call)")
    print(f"  safb.simulate                    {t_sim * 1e3:9.3f} ms   (target <= 2 ms)")
    print(
        f"  pure-Python loop, same algorithm {t_py * 1e3:9.3f} ms   = {t_py / t_sim:7.1f} x safb"
        f"   (max |x - safb| = {dev_py:.1e})"
    )
    print(
        f"  scipy solve_ivp RK45, continuous {t_ivp * 1e3:9.3f} ms   = {t_ivp / t_sim:7.1f} x safb"
        f"   (rtol 1e-9; {sol.nfev} evaluations; |phi(10) - safb| = {dev_ivp:.1e} of phi(0))"
    )

    # 2. one controller update from Python ----------------------------------------------------
    states = [np.ascontiguousarray(row) for row in safb.simulate(safb.Scenario.paper(5)).x[:1000]]
    omegas = [float(w) for w in res.omega_r[:1000]]
    fresh = safb.AdaptiveBackstepping(gains=safb.Gains.paper_pitch_yaw())

    def updates():
        ctrl = fresh.__copy__()
        upd = ctrl.update
        for x, w in zip(states, omegas):
            upd(x, omega_r=w)

    def empty_loop():
        f = fresh.__copy__()
        for _x, _w in zip(states, omegas):
            pass
        return f

    t_upd = median_time(updates, repeats=reps * 2) / len(states)
    t_loop = median_time(empty_loop, repeats=reps * 2) / len(states)
    print("\n## AdaptiveBackstepping.update(x, omega_r=w), x a float64 numpy 12-vector (median per call)")
    print(
        f"  update                           {t_upd * 1e9:9.1f} ns   (target <= 1000 ns; the Python "
        f"for-loop itself {t_loop * 1e9:.0f} ns)"
    )

    tracking_calls(reps)

    # 3. batch ----------------------------------------------------------------------------------
    ms = [1, 10, 100, 1000] if args.quick else [1, 10, 100, 1000, 10_000]
    print("\n## simulate_batch: M runs of figure 2 (random initial angles), 10 s at 1 kHz, every 10th tick")
    print("      M    wall [s]   ticks/s     recorded [MB]  peak RSS growth [MB]")
    rows = {}
    for m in ms:
        r = batch(m, repeats=1 if m >= 10_000 else (2 if args.quick else 3))
        rows[m] = r
        print(
            f"  {m:6d}  {r['wall_s']:9.4f}  {r['ticks_per_s'] / 1e6:6.2f} M   {r['recorded_mb']:12.1f}"
            f"  {r['rss_growth_mb']:12.1f}"
        )
    if len(ms) >= 2:
        slope = (rows[ms[-1]]["wall_s"] - rows[ms[-2]]["wall_s"]) / (ms[-1] - ms[-2])
        print(f"  marginal cost per run (M {ms[-2]} -> {ms[-1]}): {slope * 1e3:.3f} ms")
    r = batch(1000, every=10_000, repeats=1)
    print(
        f"  M = 1000, only the final tick recorded: {r['wall_s']:.4f} s, recorded {r['recorded_mb']:.2f} MB,"
        f" peak RSS growth {r['rss_growth_mb']:.1f} MB"
    )

    print("\n## thread scaling, M = 1000, every 10th tick (best of 3)")
    t1 = batch(1000, threads=1, repeats=3)
    t2 = batch(1000, threads=2, repeats=3)
    eff = t1["wall_s"] / (2 * t2["wall_s"])
    print(f"  1 thread  {t1['wall_s']:.4f} s  ({t1['ticks_per_s'] / 1e6:.2f} M ticks/s)")
    print(f"  2 threads {t2['wall_s']:.4f} s  ({t2['ticks_per_s'] / 1e6:.2f} M ticks/s)")
    print(f"  parallel efficiency 1 -> 2 threads: {eff * 100:.0f} %   (target >= 90 %)")


if __name__ == "__main__":
    main()
