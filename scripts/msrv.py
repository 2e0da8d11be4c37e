#!/usr/bin/env python3
"""Checks the stated MSRV (the workspace's `rust-version`) against what it builds on.

Two halves, neither needing a second toolchain:

* every package in the dependency graph (normal, build and dev, as locked)
  declares a `rust-version` no newer than the workspace's, and every
  workspace crate inherits the workspace's;
* clippy's `incompatible_msrv` lint (on by default, so `cargo clippy -D
  warnings` in CI) refuses any std API stabilised after it in our own code.

Exit status 1 names each offender.

    python3 scripts/msrv.py
"""

import json
import subprocess
import sys


def version(text: str) -> tuple[int, int, int]:
    major, minor, patch = (text.split(".") + ["0", "0"])[:3]
    return int(major), int(minor), int(patch)


def main() -> int:
    meta = json.loads(subprocess.check_output(["cargo", "metadata", "--format-version", "1", "--locked"]))
    members = set(meta["workspace_members"])
    workspace = {p["id"]: p for p in meta["packages"] if p["id"] in members}
    stated = {p.get("rust_version") for p in workspace.values()}
    if len(stated) != 1 or None in stated:
        print(f"msrv: the workspace crates state different rust-versions: {sorted(map(str, stated))}", file=sys.stderr)
        return 1
    msrv = stated.pop()
    newer = [
        (p["name"], p["version"], p["rust_version"])
        for p in meta["packages"]
        if p.get("rust_version") and version(p["rust_version"]) > version(msrv)
    ]
    for name, ver, rv in newer:
        print(f"msrv: {name} {ver} needs Rust {rv}, newer than the stated {msrv}", file=sys.stderr)
    if newer:
        return 1
    print(f"msrv: Rust {msrv}; {len(meta['packages'])} packages declare nothing newer")
    return 0


if __name__ == "__main__":
    sys.exit(main())
