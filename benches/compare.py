#!/usr/bin/env python3
"""safb against the C bar, measured in one run, per tick.

    python3 benches/compare.py [--rounds 3] [--old] [--json PATH]

Builds benches/c/tick.c (gcc -std=c11 -O3, f64 and f32; with --old also the
first version, benches/c/tick_old.c, as it was) and the criterion bench
`closed_loop`, then, round after round, times each pair back to back: the C's
`sim_10s` (figure 2, 10 000 ticks from a fresh closed loop) beside criterion's
`closed_loop/sim_10s/{f32,f64}`, and the C's moving-trajectory `tick` beside
`closed_loop/tick/{f32,f64}`. Both sides use the same harness shape: 1 s
warm-up, 50 samples in about 3 s, their median. Pairs alternate which side goes
first from round to round.

It prints, per bench, each side's ns per tick as the best of the rounds (the
round least hit by other tenants' load; on this 2-core machine a busy sibling
moves a figure by up to 1.5x), the ratio safb / C of those bests (< 1: safb
faster; what benches/guard.py checks), and the median of the rounds'
back-to-back ratios as a cross-check, with the load average at each round.
Every sample goes to the JSON (--json; default $CARGO_TARGET_DIR/bench-compare.json).

One round takes about 40 s (80 s with --old). Run nothing else heavy
meanwhile; on the shared machine take at least 3 rounds.
"""

import argparse
import json
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
TICKS = {"sim_10s": 10_000, "tick": 1}  # ticks per C/criterion iteration
BENCHES = [(b, f) for f in ("f64", "f32") for b in ("sim_10s", "tick")]
CFLAGS = ["-std=c11", "-O3", "-Wall"]


def target_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")).resolve()


def loadavg() -> str:
    try:
        return " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def build_c(out: pathlib.Path, old: bool) -> dict:
    """{(variant, f32|f64): executable}."""
    out.mkdir(parents=True, exist_ok=True)
    sources = {"c": [HERE / "c" / "tick.c"]}
    if old:
        sources["c_old"] = [HERE / "c" / "tick_old.c"]  # as it was: its main runs all five benches
    exes = {}
    for variant, srcs in sources.items():
        for real, name in (("double", "f64"), ("float", "f32")):
            exe = out / f"{variant}_{name}"
            subprocess.run(["gcc", *CFLAGS, f"-DREAL={real}", *map(str, srcs), "-o", str(exe), "-lm"], check=True)
            exes[(variant, name)] = exe
    return exes


def build_criterion() -> pathlib.Path:
    cmd = ["cargo", "bench", "--no-run", "-p", "safb-benches", "--bench", "closed_loop", "--message-format=json"]
    res = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    for line in res.stdout.splitlines():
        msg = json.loads(line)
        artifact = msg.get("reason") == "compiler-artifact" and msg.get("executable")
        if artifact and msg["target"]["name"] == "closed_loop":
            return pathlib.Path(msg["executable"])
    sys.exit("compare.py: cargo built no closed_loop bench executable")


def run_c(exe: pathlib.Path, benches: list) -> dict:
    """{bench: ns per tick} of the C's `benches` (none: the binary's default, all five)."""
    out = subprocess.run([str(exe), *benches], check=True, capture_output=True, text=True).stdout
    figures = {}
    for bench in benches or TICKS:
        m = re.search(rf"closed_loop/{bench}/f\d+\s+([0-9.]+) (ns|ms)", out)
        if not m:
            sys.exit(f"compare.py: no {bench} figure in the output of {exe}:\n{out}")
        figures[bench] = float(m.group(1)) * (1e6 if m.group(2) == "ms" else 1.0) / TICKS[bench]
    return figures


def run_criterion(exe: pathlib.Path, home: pathlib.Path, bench: str, real: str) -> float:
    """ns per tick of criterion's closed_loop/`bench`/`real`: the median of its samples."""
    bench_id = f"closed_loop/{bench}/{real}"
    env = dict(os.environ, CRITERION_HOME=str(home))
    subprocess.run(
        [str(exe), "--bench", "--exact", bench_id],
        cwd=ROOT,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    est = json.loads((home / "closed_loop" / bench / real / "new" / "estimates.json").read_text())
    return est["median"]["point_estimate"] / TICKS[bench]


def measure(rounds: int, old: bool) -> dict:
    tdir = target_dir()
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    print(f"building (gcc: {gcc}) ...", flush=True)
    cexes = build_c(tdir / "safb-c", old)
    crit = build_criterion()
    variants = ["c"] + (["c_old"] if old else [])
    samples = {f"{b}/{f}": {"safb": [], **{v: [] for v in variants}} for b, f in BENCHES}
    loads = [loadavg()]
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    home = pathlib.Path(tempfile.mkdtemp(prefix="safb-criterion-"))
    try:
        for r in range(rounds):
            print(f"round {r + 1}/{rounds}, load average {loadavg()}", flush=True)
            for i, (bench, real) in enumerate(BENCHES):
                if old and bench == BENCHES[0][0]:
                    # tick_old.c runs all its benches in one go (~25 s): once per float per round.
                    for b, ns in run_c(cexes[("c_old", real)], []).items():
                        samples[f"{b}/{real}"]["c_old"].append(ns)
                        print(f"  {b + '/' + real:12} c_old {ns:8.2f} ns/tick", flush=True)
                key = f"{bench}/{real}"
                sides = ["safb", "c"]
                if (r + i) % 2:
                    sides.reverse()
                for side in sides:
                    if side == "safb":
                        ns = run_criterion(crit, home, bench, real)
                    else:
                        ns = run_c(cexes[("c", real)], [bench])[bench]
                    samples[key][side].append(ns)
                    print(f"  {key:12} {side:5} {ns:8.2f} ns/tick", flush=True)
            loads.append(loadavg())
    finally:
        shutil.rmtree(home, ignore_errors=True)
    figures = {}
    for key, s in samples.items():
        # Best of the rounds (each a median of 50 samples): the round least hit by other tenants.
        row = {"safb_ns": min(s["safb"]), "safb_median_ns": statistics.median(s["safb"])}
        for v in variants:
            row[f"{v}_ns"] = min(s[v])
            row[f"{v}_median_ns"] = statistics.median(s[v])
            row[f"ratio_{v}"] = min(s["safb"]) / min(s[v])
            row[f"ratio_{v}_paired_median"] = statistics.median(a / b for a, b in zip(s["safb"], s[v]))
        row["samples"] = s
        figures[key] = row
    return {
        "started": started,
        "finished": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "rounds": rounds,
        "load_average": loads,
        "cflags": " ".join(CFLAGS),
        "figures": figures,
    }


def table(result: dict) -> str:
    old = any("c_old_ns" in row for row in result["figures"].values())
    head = "| bench | C ns/tick | safb ns/tick | safb / C | (paired) |"
    rule = "|---|---|---|---|---|"
    if old:
        head += " old C (tick_old.c) ns/tick | safb / old C | C / old C |"
        rule += "---|---|---|"
    lines = [head, rule]
    for key, row in result["figures"].items():
        bench, real = key.split("/")
        name = f"{'figure 2, `sim_10s`' if bench == 'sim_10s' else 'moving, `tick`'} {real}"
        line = (
            f"| {name} | {row['c_ns']:.1f} | {row['safb_ns']:.1f} | **{row['ratio_c']:.3f}** "
            f"| {row['ratio_c_paired_median']:.3f} |"
        )
        if old:
            line += f" {row['c_old_ns']:.1f} | {row['ratio_c_old']:.3f} | {row['c_ns'] / row['c_old_ns']:.3f} |"
        lines.append(line)
    lines.append("")
    lines.append(
        f"{result['rounds']} rounds, {result['started']} – {result['finished']}. ns/tick: the best of the "
        f"rounds (each a median of 50 samples); safb / C: the ratio of the bests; (paired): the median of "
        f"the rounds' back-to-back ratios. Load average (1, 5, 15 min) at the start of each round and at "
        f"the end: {' | '.join(result['load_average'])}"
    )
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="rounds of every pair (default 3)")
    ap.add_argument("--old", action="store_true", help="also time benches/c/tick_old.c, the first C bar")
    ap.add_argument("--json", type=pathlib.Path, default=None, help="where to write the figures")
    args = ap.parse_args()
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    result = measure(args.rounds, args.old)
    path = args.json or target_dir() / "bench-compare.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1) + "\n")
    print()
    print(table(result))
    print(f"\n(figures written to {path})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
