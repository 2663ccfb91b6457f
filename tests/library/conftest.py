"""Fixtures the library's tests share."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def small() -> np.ndarray:
    """120 states of 6 features at different scales, one of them constant (the kernel tests'
    standardisation case)."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 6)) * np.array([1.0, 5.0, 0.1, 2.0, 1.0, 3.0])
    X[:, 4] = 7.0
    return X
