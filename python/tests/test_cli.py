"""The `safb` command end to end, in a temporary directory."""

import csv
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import safb
from safb import cli

HEADER = ["t"] + [f"x{i}" for i in range(1, 13)] + [f"U{i}" for i in range(1, 5)] + [f"phi{i}" for i in range(1, 11)]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _console_script():
    """The `safb` script installed beside this interpreter, else the one on PATH."""
    beside = Path(sys.executable).with_name("safb")
    return str(beside) if beside.is_file() else shutil.which("safb")


def run_safb(*args, cwd, env=None):
    """This interpreter's installed console script, else `python -m safb`."""
    exe = _console_script()
    cmd = [exe, *args] if exe else [sys.executable, "-m", "safb", *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env, check=False)


def test_console_script_and_module_agree(tmp_path):
    commands = [[sys.executable, "-m", "safb", "--version"]]
    if _console_script():
        commands.append([_console_script(), "--version"])
    for cmd in commands:
        out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, check=True)
        assert out.stdout.strip() == f"safb {safb.__version__}"


def test_reproduce(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "figs"
    proc = run_safb("reproduce", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for f in safb.paper_figures():
        csv_path = out / f"fig{f.figure:02d}.csv"
        png_path = out / f"fig{f.figure:02d}.png"
        assert csv_path.is_file() and png_path.is_file()
        with csv_path.open() as fh:
            rows = list(csv.reader(fh))
        assert rows[0] == HEADER
        data = np.array(rows[1:], dtype=float)
        assert data.shape == (10_001, 27)
        np.testing.assert_array_equal(data[:, 0], np.arange(10_001) * 1e-3)
        assert data[0, 1 + f.state_index] == f.initial_angle
        assert abs(data[-1, 1 + f.state_index]) < 1e-3 * f.initial_angle  # regulated to zero
        # the file is exactly what SimulationResult.to_csv writes for the scenario
        assert csv_path.read_text() == safb.simulate(f.scenario()).to_csv()
        blob = png_path.read_bytes()
        assert blob.startswith(PNG_MAGIC)
        import matplotlib.image

        img = matplotlib.image.imread(png_path)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 300
        assert img[..., :3].std() > 0.05  # not a blank canvas
    summary = (out / "summary.md").read_text()
    assert "| figure | initial condition | residual at 10 s [% of initial] | paper's claim [%] |" in summary
    assert summary.count("\n| ") >= 10
    assert "| 2 | φ(0) = 0.1 rad | 0.05" in summary
    assert "| 2 | φ(0) = 0.1 rad |" in proc.stdout and "| 10 | ψ(0) = 0.3 rad |" in proc.stdout


def test_reproduce_without_matplotlib(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib → ImportError
    assert cli.main(["reproduce", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "pip install" in captured.err and "plot" in captured.err
    assert sorted(p.name for p in tmp_path.glob("*.csv")) == [f"fig{i:02d}.csv" for i in range(2, 11)]
    assert not list(tmp_path.glob("*.png"))
    assert (tmp_path / "summary.md").is_file()
    assert "| 5 | θ(0) = 0.1 rad |" in captured.out
    assert cli.main(["simulate", "x.toml", "--plot", str(tmp_path / "p.png")]) == 1
    assert "pip install" in capsys.readouterr().err


def test_simulate_config(tmp_path):
    pytest.importorskip("matplotlib")
    cfg = tmp_path / "hover.toml"
    cfg.write_text("duration = 2.0\n[params]\nmass = 0.7\n[initial_state]\nattitude = [0.1, 0.2, 0.3]\n")
    proc = run_safb("simulate", str(cfg), "--csv", "run.csv", "--plot", "run.png", "--every", "10", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "2000 ticks" in proc.stdout
    assert "position_rms" in proc.stdout and "finite yes" in proc.stdout
    with (tmp_path / "run.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == HEADER and len(rows) == 1 + 201
    assert (tmp_path / "run.png").read_bytes().startswith(PNG_MAGIC)


def test_simulate_bad_config(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[params]\nmas = 0.7\n")
    proc = run_safb("simulate", str(cfg), cwd=tmp_path)
    assert proc.returncode == 1
    assert "unknown key `params.mas`" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_safb("simulate", str(tmp_path / "missing.toml"), cwd=tmp_path)
    assert proc.returncode == 1 and "missing.toml" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_safb("frobnicate", cwd=tmp_path)
    assert proc.returncode == 2


def test_runs_outside_the_repo(tmp_path):
    """`import safb` works from any directory (the installed package)."""
    env = {**os.environ, "PYTHONPATH": ""}
    out = subprocess.run(
        [sys.executable, "-c", "import safb, pathlib; print(pathlib.Path(safb.__file__).parent)"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    assert Path(out.stdout.strip()).joinpath("py.typed").is_file()
