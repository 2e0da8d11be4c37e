"""One version: the workspace's (root Cargo.toml), which maturin gives the
package metadata and the extension module (env!("CARGO_PKG_VERSION"))."""

import importlib.metadata
import pathlib

import pytest

import safb

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = pytest.importorskip("tomli")

CARGO_TOML = pathlib.Path(__file__).resolve().parents[2] / "Cargo.toml"


def workspace_version() -> str:
    with CARGO_TOML.open("rb") as f:
        return tomllib.load(f)["workspace"]["package"]["version"]


def test_version_is_the_workspace_version():
    assert safb.__version__ == workspace_version()


def test_version_is_the_distribution_version():
    assert importlib.metadata.version("safb") == safb.__version__
