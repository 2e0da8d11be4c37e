"""Shared fixtures. The tests run against the *installed* package (never
the source tree): `pip install .` first, then `pytest python/tests`."""

import numpy as np
import pytest

import safb


@pytest.fixture
def fig2() -> safb.Scenario:
    return safb.Scenario.paper(2)


@pytest.fixture
def x_roll() -> np.ndarray:
    x = np.zeros(12)
    x[0] = 0.1
    return x
