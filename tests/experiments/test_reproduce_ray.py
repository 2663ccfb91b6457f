"""The same queue on Ray tasks (a local Ray instance) gives the pool's results, byte for
byte (slow: Ray's start-up; CI also compares the two on the whole quick paper scope)."""

from __future__ import annotations

import importlib.util

import pytest

from shiv.experiments.compare import compare
from shiv.experiments.pipeline.driver import main

ARGS = ["--scope", "paper", "--scale", "quick", "--only", "fig5_needle", "--seeds", "1"]


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs the ray extra")
def test_ray_tasks_give_the_pools_results(tmp_path, monkeypatch):
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert main([*ARGS, "--out", str(tmp_path / "pool")]) == 0
    assert main([*ARGS, "--launcher", "ray", "--out", str(tmp_path / "ray")]) == 0
    result = compare(tmp_path / "pool", tmp_path / "ray")
    assert result.agree, (result.different, result.only_a, result.only_b)
    assert result.identical
