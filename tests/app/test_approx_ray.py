"""A sweep of the long driving scenario (shrunken) through the Ray launcher, two workers.

Slow (Ray start-up and two driving runs); needs the ``ray`` extra and is skipped without it.
The approximate kernel path is forced by a tiny ``approx_threshold`` so the sweep exercises
the Nystroem path on every worker, as the full-size scenario does past 8,000 states.
"""

from __future__ import annotations

import pandas as pd
import pytest


@pytest.mark.slow
def test_long_scenario_sweep_on_local_ray_with_two_workers(shiv_run, tmp_path, monkeypatch):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher.ray_launcher")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    proc = shiv_run(
        "-m",
        "domain=driving",
        "scale=long",
        "method=dagger,shiv",
        "iterations=2",
        "horizon=150",
        "demo_horizon=300",
        "domain.kernel.approx_threshold=350",
        "domain.kernel.n_components=64",
        "pictures=false",
        "progress=false",
        "seed=5000",
        "hydra/launcher=ray",
        "+hydra.launcher.ray.init.num_cpus=2",
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = sorted((tmp_path / "sweep").rglob("results.csv"))
    assert len(runs) == 2
    for path in runs:
        results = pd.read_csv(path)
        assert len(results) == 3 and results["cost"].notna().all()
