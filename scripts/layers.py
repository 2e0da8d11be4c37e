#!/usr/bin/env python3
"""safb-core's modules import only downward: fail on an upward import.

The layers, bottom first, are the ones `crates/safb-core/src/lib.rs` states
in its docs (`LAYERS` below is that list, read by this check and by no one
else). A module may name anything in its own layer or below it; a `crate::`
path, a `use crate::{...}` item or a name re-exported at the crate root that
resolves to a module of a higher layer is an upward import. Test modules
(`#[cfg(test)] mod tests`) and comments are not the library's structure and
are skipped.

    python3 scripts/layers.py            # exit 1 and a list on an upward import
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "crates" / "safb-core" / "src"

# Bottom first; a module's layer is its index.
LAYERS: list[tuple[str, set[str]]] = [
    ("math", {"real", "trig", "atan", "rk4", "gaussian"}),
    ("vocabulary", {"state", "params", "error", "channel"}),
    ("plant", {"model", "airframe", "rotor", "motor", "disturbance", "noise", "rigid_body", "kinematics", "mixer"}),
    ("references", {"reference"}),
    ("control", {"control"}),
    ("closed loop and metrics", {"sim", "rigid_loop", "metrics", "csv"}),
    ("scenarios, studies, environments", {"scenario", "study", "env"}),
]


def layer_of(module: str) -> int | None:
    for i, (_, members) in enumerate(LAYERS):
        if module in members:
            return i
    return None


def top_module(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0].removesuffix(".rs")


def strip(text: str) -> str:
    """The code of a file without comments and without its test module."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = "\n".join(line.split("//", 1)[0] for line in text.splitlines())
    cut = re.search(r"^#\[cfg\(test\)\]\s*(#\[[^\]]*\]\s*)*mod \w+", text, flags=re.M)
    return text[: cut.start()] if cut else text


def split_top(group: str) -> list[str]:
    """`a::b, c::{d, e}, F` → ["a::b", "c::{d, e}", "F"]."""
    items, depth, cur = [], 0, ""
    for ch in group:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == "," and depth == 0:
            items.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip():
        items.append(cur.strip())
    return items


def heads(path_text: str) -> list[str]:
    """The first segment of each path a `crate::` path names."""
    path_text = path_text.strip()
    if path_text.startswith("{"):
        inner = path_text[1 : path_text.rindex("}")]
        return [h for item in split_top(inner) for h in heads(item)]
    return [re.split(r"::|\s|\{", path_text, maxsplit=1)[0]]


def root_exports(lib: str) -> dict[str, str]:
    """Names re-exported at the crate root → the module they come from."""
    names: dict[str, str] = {}
    for m in re.finditer(r"pub use (\w+)::([^;]+);", lib):
        module, rest = m.group(1), m.group(2)
        for item in heads(rest) if rest.strip().startswith("{") else [rest.split("::")[-1]]:
            names[item.split(" as ")[-1].strip()] = module
    return names


def main() -> int:
    lib = strip((SRC / "lib.rs").read_text())
    exports = root_exports(lib)
    modules = {top_module(p) for p in SRC.glob("*.rs")} | {p.name for p in SRC.iterdir() if p.is_dir()}
    modules.discard("lib")
    unplaced = sorted(m for m in modules if layer_of(m) is None)
    if unplaced:
        print(f"modules with no layer in scripts/layers.py: {', '.join(unplaced)}")
        return 1
    upward = []
    for path in sorted(SRC.rglob("*.rs")):
        if path.name == "lib.rs":
            continue
        own = top_module(path)
        code = strip(path.read_text())
        for m in re.finditer(r"crate::(\{[^;]*\}|\w+)", code):
            for head in heads(m.group(1)):
                target = head if head in modules else exports.get(head)
                if target is None or target == own:
                    continue
                if (layer_of(target) or 0) > (layer_of(own) or 0):
                    line = code[: m.start()].count("\n") + 1
                    upward.append(
                        f"{path.relative_to(SRC)}:{line}: {own} ({LAYERS[layer_of(own) or 0][0]}) names "
                        f"{head} from {target} ({LAYERS[layer_of(target) or 0][0]})"
                    )
    for u in upward:
        print(u)
    if upward:
        print(f"{len(upward)} upward import(s); the layers are in scripts/layers.py and lib.rs's docs")
        return 1
    print("safb-core imports only downward: " + " → ".join(name for name, _ in LAYERS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
