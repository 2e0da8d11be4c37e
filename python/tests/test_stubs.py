"""The hand-written stubs match the extension (mypy's stubtest), when mypy is installed."""

import subprocess
import sys

import pytest


def test_stubs_match_runtime():
    pytest.importorskip("mypy")
    proc = subprocess.run([sys.executable, "-m", "mypy.stubtest", "safb"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
