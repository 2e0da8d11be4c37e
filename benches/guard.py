#!/usr/bin/env python3
"""The bench-regression guard: safb's ticks as ratios to the C bar, against committed figures.

    python3 benches/guard.py [--check]            measure (benches/compare.py, 5 rounds) and compare
    python3 benches/guard.py --from FILE          compare a measurement compare.py already wrote
    python3 benches/guard.py --update [--from FILE]  rewrite benches/baseline.json from a measurement

A ratio is safb ns/tick ÷ the C's ns/tick (benches/c/tick.c), timed in the same
run, for `closed_loop/sim_10s` and `closed_loop/tick`, f32 and f64: ratios, not
absolute times, so that a slower or busier machine does not trip the guard, and
a faster one does not hide a regression. --check exits 1 when any ratio is more
than --tolerance (default 10 %) worse, i.e. above committed × 1.10 (both the
ratio of each side's best round and the median of the paired ratios: the
shared machine's noise misleads one or the other, rarely both); 0 otherwise
(improvements pass, and are printed: --update to keep them); 2 when the
baseline or the measurement is missing or malformed. Not run in CI (the shared
machine's noise); run it by hand before merging a change to the tick.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
BASELINE = HERE / "baseline.json"
KEYS = ["sim_10s/f64", "tick/f64", "sim_10s/f32", "tick/f32"]


def fail(msg: str) -> "None":
    print(f"guard.py: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path: pathlib.Path, what: str) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as e:
        fail(f"cannot read the {what} {path}: {e}")


def measurement(args) -> dict:
    if args.from_file:
        return load(args.from_file, "measurement")
    sys.path.insert(0, str(HERE))
    import compare  # noqa: E402  (benches/compare.py, beside this file)

    result = compare.measure(args.rounds, old=False)
    path = compare.target_dir() / "bench-compare.json"
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(compare.table(result))
    print(f"\n(measurement written to {path}: --from it to re-check or --update without re-measuring)\n")
    return result


def ratios(result: dict, what: str) -> dict:
    try:
        return {k: float(result["figures"][k]["ratio_c"]) for k in KEYS}
    except (KeyError, TypeError, ValueError) as e:
        fail(f"the {what} lacks a ratio ({e}); it needs figures[{KEYS}].ratio_c")


def git_head() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="compare with the baseline (the default)")
    mode.add_argument("--update", action="store_true", help="rewrite the baseline from the measurement")
    ap.add_argument("--from", dest="from_file", type=pathlib.Path, help="a compare.py JSON instead of measuring")
    ap.add_argument("--baseline", type=pathlib.Path, default=BASELINE, help="default benches/baseline.json")
    ap.add_argument(
        "--rounds", type=int, default=5, help="rounds when measuring (default 5: each side needs one quiet round)"
    )
    ap.add_argument("--tolerance", type=float, default=0.10, help="allowed worsening of a ratio (default 0.10)")
    args = ap.parse_args()

    result = measurement(args)
    fresh = ratios(result, "measurement")

    if args.update:
        figures = result["figures"]
        baseline = {
            "about": "safb ns/tick / C ns/tick (benches/c/tick.c), same run; written by benches/guard.py --update",
            "ratios": {k: round(fresh[k], 4) for k in KEYS},
            "ns_per_tick": {
                k: {"safb": round(figures[k]["safb_ns"], 2), "c": round(figures[k]["c_ns"], 2)} for k in KEYS
            },
            "measured": {
                "started": result.get("started"),
                "finished": result.get("finished"),
                "rounds": result.get("rounds"),
                "load_average": result.get("load_average"),
                "commit": git_head(),
                "written": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
            },
        }
        args.baseline.write_text(json.dumps(baseline, indent=1, ensure_ascii=False) + "\n")
        print(f"wrote {args.baseline}")
        for k in KEYS:
            print(f"  {k:12} {fresh[k]:.3f}")
        return 0

    base = load(args.baseline, "baseline")
    try:
        committed = {k: float(base["ratios"][k]) for k in KEYS}
    except (KeyError, TypeError, ValueError) as e:
        fail(f"the baseline {args.baseline} lacks a ratio ({e})")
    # A ratio counts as worse only if both estimates of it are: the ratio of the bests (each side's
    # quietest round) and the median of the back-to-back ratios. When one side never gets a quiet
    # round, the first misleads and the second does not; when the load is bimodal, the other way round.
    paired = {k: float(result["figures"][k].get("ratio_c_paired_median", fresh[k])) for k in KEYS}
    worse = []
    print(f"| bench | committed safb / C | now: ratio of bests | (paired) | change | limit (+{args.tolerance:.0%}) | |")
    print("|---|---|---|---|---|---|---|")
    for k in KEYS:
        limit = committed[k] * (1 + args.tolerance)
        now = min(fresh[k], paired[k])
        change = now / committed[k] - 1
        verdict = "WORSE" if now > limit else ("better" if change < -args.tolerance else "ok")
        if verdict == "WORSE":
            worse.append(k)
        print(
            f"| {k} | {committed[k]:.3f} | {fresh[k]:.3f} | {paired[k]:.3f} | {change:+.1%} | {limit:.3f} | {verdict} |"
        )
    if worse:
        print(f"\nregression: {', '.join(worse)} more than {args.tolerance:.0%} worse than {args.baseline}")
        return 1
    print(f"\nno ratio more than {args.tolerance:.0%} worse than {args.baseline}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
