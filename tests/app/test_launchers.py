"""A small sweep on Ray (the reproduction's queue as Ray tasks) and through Hydra's
submitit_local launcher (a plain ``shiv-run -m`` sweep).

The Ray test runs the needle sweep at quick scale with one seed (three jobs: DAgger, SHIV and
SHIV's random control) through ``reproduce(launcher="ray")``, checks the runs and the
artifact, then runs the same with the local pool and checks that no run was recomputed: a
run's identity is its resolved config, whichever launcher ran it. The submitit test runs the
same artifact's sweep through Hydra's submitit_local launcher, checks that it aggregates when
it ends (DAgger and SHIV: a plain sweep has no random control), then runs the sweep again
through the joblib launcher into the same directory and checks that no run was recomputed.
The tests need the ``ray`` and ``slurm`` extras and are skipped without them; they are slow
(CI runs them with ``make test-slow``).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from shiv.experiments.pipeline.driver import reproduce


def results_stats(root: Path) -> dict[Path, tuple[int, int]]:
    return {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in root.rglob("results.csv")}


def check_needle_sweep(
    runs: dict[Path, tuple[int, int]], curves_csv: Path, methods: list[str]
) -> None:
    assert sorted(p.parent.parent.name for p in runs) == methods
    curves = pd.read_csv(curves_csv)
    assert set(curves["method"]) == set(methods)
    assert curves_csv.with_suffix(".png").is_file()


@pytest.mark.slow
def test_sweep_on_local_ray(tmp_path, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    out = tmp_path / "paper"
    args = {
        "scale": "quick",
        "out": out,
        "only": ["fig5_needle"],
        "seeds": 1,
        "progress": False,
        "ablations": False,
        "workers": 2,
    }
    assert reproduce(launcher="ray", **args) == 0
    runs = results_stats(out / "sweeps")
    check_needle_sweep(runs, out / "fig5_needle.csv", ["dagger", "random", "shiv"])
    assert (out / "REPORT.md").is_file()
    assert reproduce(launcher="pool", **args) == 0
    assert results_stats(out / "sweeps") == runs


@pytest.mark.slow
def test_sweep_on_submitit_local(shiv_run, tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher.submitit_launcher")
    sweep = tmp_path / "fig5"
    args = ["-m", "sweep=fig5_needle", "scale=quick", "seed=0", f"hydra.sweep.dir={sweep}"]
    args += ["progress=false", "pictures=false"]
    proc = shiv_run(*args, "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert list(sweep.rglob(".submitit"))
    runs = results_stats(sweep)
    check_needle_sweep(runs, sweep / "fig5_needle.csv", ["dagger", "shiv"])  # no control
    proc = shiv_run(*args, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert results_stats(sweep) == runs
