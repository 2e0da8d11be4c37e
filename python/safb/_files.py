"""Writing the CLI's files safely: each under a temporary name in its own
directory, renamed into place (``os.replace``) only when complete, so an
interrupted run (Ctrl-C, SIGTERM, a full disk) never leaves a cut-short
file under the final name."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable


def check_out_dir(out: Path, option: str = "--out") -> None:
    """`out` must be (or become) a directory: a clear error when a file is in the way."""
    for p in (out, *out.parents):
        if p.exists():
            if not p.is_dir():
                what = "is" if p == out else f"is in the way of {out}:"
                raise ValueError(f"{option} {out}: {p} {what} a file, not a directory")
            return


def temporary_name(path: Path) -> Path:
    """Where `path` is written before it is renamed into place: a hidden
    name in the same directory (so the rename is atomic), same suffix."""
    return path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
    """`write(tmp)`, then rename tmp to `path`; tmp is removed if `write`
    fails or is interrupted (no half-written file under the final name)."""
    path = Path(path)
    tmp = temporary_name(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path: Path, text: str) -> None:
    """`text` (UTF-8) to `path`, atomically."""
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def same_file(a: Path, b: Path) -> bool:
    """Whether `a` and `b` name the same file (an existing one, or the same resolved path)."""
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()
