"""The README's Python quick start, read from README.md and run (so it cannot rot)."""

import pathlib
import re

import numpy as np
import pytest

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def quick_start() -> str:
    text = README.read_text(encoding="utf-8")
    section = text.split("## Python", 1)[1]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    if match is None:
        pytest.fail("README.md has no ```python block under '## Python'")
    return match.group(1)


def test_quick_start_runs(capsys):
    ns: dict = {}
    exec(compile(quick_start(), "README quick start", "exec"), ns)  # noqa: S102
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(10001,) (10001, 12) (10001, 4) (10001, 10)"
    assert abs(float(out[1]) - 0.05) < 0.001
    assert out[2] == "(1000, 501, 12)"
    assert abs(ns["x"][0] - 0.1 * 6 * np.exp(-5.0)) < 1e-5
    assert ns["batch"].saturated.shape == (1000, 501)


def python_blocks() -> list:
    section = README.read_text(encoding="utf-8").split("## Python", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_tracking_example_runs(capsys):
    blocks = python_blocks()
    assert len(blocks) >= 2, "README.md lost its tracking-law example"
    ns: dict = {}
    exec(compile(blocks[1], "README tracking example", "exec"), ns)  # noqa: S102
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(20001, 13) ('d_phi', 'd_theta', 'd_psi') (20001, 3)"
    assert out[1] == "['ref_x', 'ref_y', 'ref_z']"
    assert ns["s"] == ns["safb"].Scenario.from_toml(toml_block_after(blocks[1]))


def toml_block_after(python_block: str) -> str:
    text = README.read_text(encoding="utf-8")
    rest = text.split(python_block, 1)[1]
    match = re.search(r"```toml\n(.*?)```", rest, re.S)
    assert match is not None
    return match.group(1)
