#!/usr/bin/env python3
"""Checks that the C bar computes safb's trajectories.

    python3 benches/c/check.py [--c-bin DIR]

Builds benches/c/tick.c (f64 and f32, gcc -std=c11 -O3, as run.sh does) unless
--c-bin names a directory holding tick_double and tick_float, runs `tick final`
and safb's `cargo run --release -p safb-benches --bin final_state`, and compares
the 23 numbers each prints per run (x1…x12, Ωr, φ̂1…φ̂10) after figure 2
(10 000 ticks) and after the benches' moving scenario (1 000 ticks).

Pass: every |C − safb| ≤ tol · max(1, |safb|), tol = 1e-8 in f64. In f32 the
two differ by design: safb adapts f32 estimates with compensated sums, the C
with plain `+=` (BENCHMARKS.md), and the trajectories part at the ~1e-6 level,
so f32 is held to 1e-4. Exit status 1 on a mismatch.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
TOL = {"f64": 1e-8, "f32": 1e-4}
NAMES = ["phi", "theta", "psi", "phidot", "thetadot", "psidot", "x", "y", "z", "xdot", "ydot", "zdot", "omega_r"] + [
    f"phi_hat{i}" for i in range(1, 11)
]


def build(src: pathlib.Path, out: pathlib.Path) -> None:
    for real in ("double", "float"):
        subprocess.run(
            ["gcc", "-std=c11", "-O3", "-Wall", f"-DREAL={real}", str(src), "-o", str(out / f"tick_{real}"), "-lm"],
            check=True,
        )


def parse(text: str) -> dict:
    runs = {}
    for line in text.splitlines():
        if line.startswith("final/"):
            key, ticks, *values = line.split()
            runs[key] = (int(ticks), [float(v) for v in values])
    return runs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--c-bin", type=pathlib.Path, help="directory with tick_double and tick_float (default: build)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bindir = args.c_bin
        if bindir is None:
            bindir = pathlib.Path(tmp)
            build(HERE / "tick.c", bindir)
        c = {}
        for real in ("double", "float"):
            c.update(
                parse(
                    subprocess.run(
                        [str(bindir / f"tick_{real}"), "final"], check=True, capture_output=True, text=True
                    ).stdout
                )
            )
    env = dict(os.environ)
    rust = parse(
        subprocess.run(
            ["cargo", "run", "--release", "-q", "-p", "safb-benches", "--bin", "final_state"],
            cwd=ROOT,
            env=env,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    ok = True
    print("| run | ticks | max abs(C − safb) | where | tolerance | |")
    print("|---|---|---|---|---|---|")
    for key in sorted(rust):
        if key not in c:
            print(f"| {key} | missing in the C output | | | | FAIL |")
            ok = False
            continue
        (nr, r), (nc, cv) = rust[key], c[key]
        tol = TOL[key.rsplit("/", 1)[1]]
        worst, where, passed = 0.0, "", nr == nc and len(r) == len(cv) == len(NAMES)
        for name, a, b in zip(NAMES, r, cv):
            d = abs(a - b)
            passed &= d <= tol * max(1.0, abs(a))
            if d > worst:
                worst, where = d, name
        ok &= passed
        print(f"| {key} | {nc} / {nr} | {worst:.3g} | {where} | {tol:g} | {'ok' if passed else 'FAIL'} |")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
