"""Data the kernel-engine tests share (tests/library/test_kernels*.py): a brute-force squared
distance to check against, HOG-like features, and a small standardisation case as a fixture
(in conftest.py)."""

from __future__ import annotations

import numpy as np


def brute_sqdist(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    return ((A[:, None, :] - B[None, :, :]) ** 2).sum(axis=2)


def hog_like(seed: int, n: int, d: int) -> np.ndarray:
    """Non-negative, low-rank-plus-noise, clustered features with some dead dimensions."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(4, 8))
    latent = centres[rng.integers(0, 4, n)] + 0.7 * rng.normal(size=(n, 8))
    X = np.maximum(latent @ np.abs(rng.normal(size=(8, d))) + 1.5 * rng.normal(size=(n, d)), 0)
    X[:, :20] = 0.0
    return X
