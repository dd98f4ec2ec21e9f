"""Shared fixtures of the jointly Python tests."""

from pathlib import Path

import numpy as np
import pytest

import jointly

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def harmony():
    return jointly.load("harmony")


@pytest.fixture(scope="session")
def panda():
    return jointly.load("panda")


@pytest.fixture(scope="session")
def bimanual():
    return jointly.load("harmony-bimanual")


@pytest.fixture(scope="session")
def repo():
    return REPO


def max_abs(d):
    """Largest |value| of a dict of residuals (0 for an empty one)."""
    return max((abs(v) for v in d.values()), default=0.0)


@pytest.fixture
def rng():
    return np.random.default_rng(20261216)
