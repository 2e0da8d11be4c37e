"""The README's and the guides' Python examples, read from the Markdown and run (so they cannot rot).

The Rust blocks of the same pages are doc tests of safb-core (`cargo test -p safb-core --doc`,
through `#[doc = include_str!]` in its lib.rs); the last tests here check that every page with a
Rust block is included there, and that the pages' relative links resolve.
"""

import pathlib
import re

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
DOCS = ROOT / "docs"


def section(path: pathlib.Path, heading: str) -> str:
    """The text of `path` under the heading `heading`, up to the next heading of its level or above
    (a `#` line inside a code block is not a heading)."""
    level = len(heading.split(" ", 1)[0])
    lines, found, fenced = [], False, False
    for line in path.read_text(encoding="utf-8").splitlines(keepends=True):
        if line.startswith("```"):
            fenced = not fenced
        depth = len(line) - len(line.lstrip("#"))
        is_heading = not fenced and 0 < depth <= level and line[depth : depth + 1] == " "
        if found and is_heading:
            break
        if found:
            lines.append(line)
        elif line.rstrip("\n") == heading:
            found = True
    if not found:
        pytest.fail(f"{path.name} has no '{heading}'")
    return "".join(lines)


def python_blocks(path: pathlib.Path, heading: str) -> list:
    return re.findall(r"```python\n(.*?)```", section(path, heading), re.S)


def run(block: str, name: str) -> dict:
    ns: dict = {}
    exec(compile(block, name, "exec"), ns)  # noqa: S102
    return ns


def toml_block_after(path: pathlib.Path, python_block: str) -> str:
    rest = path.read_text(encoding="utf-8").split(python_block, 1)[1]
    match = re.search(r"```toml\n(.*?)```", rest, re.S)
    assert match is not None
    return match.group(1)


def test_readme_example_runs(capsys):
    blocks = python_blocks(README, "## Python")
    assert blocks, "README.md has no ```python block under '## Python'"
    run(blocks[0], "README example")
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(10001,) (10001, 12) (10001, 4) (10001, 10)"
    assert abs(float(out[1]) - 0.05) < 0.001


def test_quick_start_runs(capsys):
    blocks = python_blocks(DOCS / "python.md", "## A first run, a scenario, a batch, your own loop")
    assert blocks, "docs/python.md lost its quick start"
    ns = run(blocks[0], "docs/python.md quick start")
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(10001,) (10001, 12) (10001, 4) (10001, 10)"
    assert abs(float(out[1]) - 0.05) < 0.001
    assert out[2] == "(1000, 501, 12)"
    assert abs(ns["x"][0] - 0.1 * 6 * np.exp(-5.0)) < 1e-5
    assert ns["batch"].saturated.shape == (1000, 501)


def test_scenario_file_loads():
    text = section(DOCS / "python.md", "## Scenario files")
    match = re.search(r"```toml\n(.*?)```", text, re.S)
    assert match is not None, "docs/python.md lost its scenario file"
    import safb

    s = safb.Scenario.from_toml(match.group(1))
    assert s.duration == 5.0


def test_tracking_example_runs(capsys):
    path = DOCS / "python.md"
    blocks = python_blocks(path, "## The tracking law")
    assert blocks, "docs/python.md lost its tracking-law example"
    ns = run(blocks[0], "docs/python.md tracking example")
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(20001, 13) ('d_phi', 'd_theta', 'd_psi') (20001, 3)"
    assert out[1] == "['ref_x', 'ref_y', 'ref_z']"
    assert ns["s"] == ns["safb"].Scenario.from_toml(toml_block_after(path, blocks[0]))


def test_airframes_example_runs(capsys):
    path = DOCS / "airframes.md"
    blocks = python_blocks(path, "# Real airframes (MODEL.md §9)")
    assert blocks, "docs/airframes.md lost its Python example"
    ns = run(blocks[0], "docs/airframes.md example")
    shape, z = capsys.readouterr().out.split(")")
    assert shape + ")" == "(5001, 12)"
    assert abs(float(z) - 1.0) < 0.02
    # The TOML block before it is the same scenario, but for the start and the duration.
    text = path.read_text(encoding="utf-8").split(blocks[0], 1)[0]
    toml = re.findall(r"```toml\n(.*?)```", text, re.S)[-1]
    s = ns["safb"].Scenario.from_toml(toml)
    assert s.replace(initial_state=ns["s"].initial_state, duration=5.0) == ns["s"]


def test_sweep_example_runs():
    pytest.importorskip("pandas")
    blocks = python_blocks(DOCS / "sweeps.md", "# Parameter sweeps and Monte Carlo (`safb.sweep`, `safb sweep`)")
    assert blocks, "docs/sweeps.md lost its example"
    ns = run(blocks[0], "docs/sweeps.md example")
    assert len(ns["df"]) == 2 * 3 * 100


def test_gym_example_runs():
    pytest.importorskip("gymnasium")
    blocks = python_blocks(DOCS / "gym.md", "# Reinforcement learning: `safb.gym`")
    assert blocks, "docs/gym.md lost its example"
    ns = run(blocks[0], "docs/gym.md example")
    try:
        assert ns["envs"].num_envs == 1024
        obs, _ = ns["env"].reset(seed=0)
        assert np.all(np.isfinite(obs))
    finally:
        ns["env"].close()
        ns["envs"].close()


def pages() -> list:
    return [README, *sorted(DOCS.glob("*.md"))]


def test_every_page_with_rust_is_a_doc_test():
    lib = (ROOT / "crates" / "safb-core" / "src" / "lib.rs").read_text(encoding="utf-8")
    included = {
        (ROOT / "crates" / "safb-core" / "src" / p).resolve()
        for p in re.findall(r'#\[doc = include_str!\("([^"]+)"\)\]', lib)
    }
    for page in pages():
        if "```rust" in page.read_text(encoding="utf-8"):
            assert page.resolve() in included, f"{page.relative_to(ROOT)} has Rust blocks no doc test runs"


@pytest.mark.parametrize("page", pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+:", target):
            continue
        assert (page.parent / target).exists(), f"{page.relative_to(ROOT)} links to {target}, which does not exist"
