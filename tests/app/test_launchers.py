"""A small sweep through the Ray launcher (local Ray) and through submitit_local.

Each test runs the needle sweep at quick scale with one seed (three jobs: DAgger, SHIV and
SHIV's random control) through ``reproduce`` with the launcher under test, checks the runs
and the artifact, then re-runs the same sweep with the joblib launcher and checks that no
run was recomputed: a run's identity is its resolved config, whichever launcher ran it.
The tests need the ``ray`` and ``slurm`` extras and are skipped without them; they are
slow (CI runs them with ``make test-slow``).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from shiv.experiments.pipeline.driver import reproduce


def results_stats(root: Path) -> dict[Path, tuple[int, int]]:
    return {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in root.rglob("results.csv")}


def sweep_through(launcher: str, out: Path, *overrides: str) -> None:
    args = {
        "scale": "quick",
        "out": out,
        "only": ["fig5_needle"],
        "seeds": 1,
        "progress": False,
        "ablations": False,
    }
    assert reproduce(launcher=launcher, extra=list(overrides), **args) == 0, (
        out / "logs" / "fig5_needle.log"
    ).read_text()[-3000:]
    runs = results_stats(out / "sweeps")
    assert sorted(p.parent.parent.name for p in runs) == ["dagger", "random", "shiv"]
    curves = pd.read_csv(out / "fig5_needle.csv")
    assert set(curves["method"]) == {"dagger", "random", "shiv"}
    assert (out / "fig5_needle.png").is_file() and (out / "REPORT.md").is_file()
    assert reproduce(launcher="joblib", **args) == 0
    assert results_stats(out / "sweeps") == runs


@pytest.mark.slow
def test_sweep_on_local_ray(tmp_path, monkeypatch):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher.ray_launcher")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    sweep_through("ray", tmp_path / "paper", "+hydra.launcher.ray.init.num_cpus=2")


@pytest.mark.slow
def test_sweep_on_submitit_local(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher.submitit_launcher")
    out = tmp_path / "paper"
    sweep_through("submitit_local", out, "hydra.launcher.timeout_min=10")
    assert list((out / "sweeps").rglob(".submitit"))
