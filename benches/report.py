"""Prints the criterion medians of the last `cargo bench` run as a Markdown table.

Usage::

    python3 benches/report.py [TARGET_DIR]     # default: $CARGO_TARGET_DIR or ./target
"""

import json
import os
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("CARGO_TARGET_DIR", "target")) / "criterion"
rows = []
for est in sorted(root.glob("*/*/*/new/estimates.json")):
    bench = json.loads((est.parent / "benchmark.json").read_text())
    m = json.loads(est.read_text())["median"]
    rows.append(
        (
            bench["full_id"],
            m["point_estimate"],
            m["confidence_interval"]["lower_bound"],
            m["confidence_interval"]["upper_bound"],
        )
    )


def fmt(ns: float) -> str:
    return f"{ns / 1e6:.3f} ms" if ns >= 1e5 else f"{ns:.1f} ns"


print("| bench | median | 95 % CI of the median |")
print("|---|---|---|")
for name, m, lo, hi in rows:
    print(f"| `{name}` | {fmt(m)} | {fmt(lo)} – {fmt(hi)} |")
