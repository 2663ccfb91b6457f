"""Ad-hoc sweeps (``shiv-run -m ...``): a folder per method and seed, no two jobs in one
folder, and a table of the swept values when the sweep ends."""

from __future__ import annotations

import itertools

import pandas as pd
import pytest
from omegaconf import OmegaConf

from shiv.app.run_identity import write_manifest
from shiv.atomic import write_csv_atomic
from shiv.experiments.pipeline.callbacks import SWEEP_SUMMARY, summarise_sweep, swept_keys


def job_subdirs(compose_cfg, sweeps: dict[str, list[str]], fixed: list[str]) -> list[str]:
    """The ``hydra.sweep.subdir`` of every job of a sweep, as Hydra resolves it per job."""
    subdirs = []
    for values in itertools.product(*sweeps.values()):
        job = [*fixed, *(f"{k}={v}" for k, v in zip(sweeps, values, strict=True))]
        cfg = compose_cfg(job, hydra_cfg=True)
        subdirs.append(OmegaConf.select(cfg, "hydra.sweep.subdir"))
    return subdirs


@pytest.mark.parametrize(
    ("sweeps", "fixed"),
    [
        ({"method": ["dagger", "shiv"], "seed": ["0", "1"]}, []),
        ({"method": ["dagger", "shiv"], "seed": ["0", "1"]}, ["domain=needle", "scale=quick"]),
        ({"domain": ["needle", "driving"], "method": ["dagger", "shiv"], "seed": ["0"]}, []),
        ({"method.sigma": ["1", "2"], "seed": ["0", "1"]}, ["method=shiv"]),
        ({"scale": ["quick", "paper"], "method.eps": ["median", "0.5"]}, ["method=shiv"]),
    ],
)
def test_every_job_of_a_sweep_has_its_own_folder_named_by_method_and_seed(
    compose_cfg, sweeps, fixed
):
    subdirs = job_subdirs(compose_cfg, sweeps, fixed)
    assert len(set(subdirs)) == len(subdirs), subdirs
    for subdir in subdirs:
        method, seed = subdir.split("/")[:2]
        assert method in ("dagger", "shiv") and seed.startswith("seed")


def test_a_sweep_of_method_and_seed_alone_gets_the_paper_layout(compose_cfg):
    subdirs = job_subdirs(compose_cfg, {"method": ["dagger", "shiv"], "seed": ["3"]}, [])
    assert [s.rstrip("/") for s in subdirs] == ["dagger/seed3", "shiv/seed3"]


def fake_run(run_dir, method: str, seed: int, sigma: float, costs: list[float]) -> None:
    run_dir.mkdir(parents=True)
    frame = pd.DataFrame(
        {
            "method": method,
            "seed": seed,
            "method.sigma": sigma,
            "iteration": range(len(costs)),
            "cost": costs,
            "states_labeled": [10 * i for i in range(len(costs))],
        }
    )
    write_csv_atomic(frame, run_dir / "results.csv")
    write_manifest(run_dir, "f" * 16, len(frame), "iterations")


def test_the_summary_gives_mean_and_standard_error_over_seeds_per_swept_value(tmp_path):
    fake_run(tmp_path / "shiv/seed0/a", "shiv", 0, 1.0, [5.0, 3.0])
    fake_run(tmp_path / "shiv/seed1/a", "shiv", 1, 1.0, [5.0, 1.0])
    fake_run(tmp_path / "shiv/seed0/b", "shiv", 0, 2.0, [5.0, 4.0, 2.0])
    table = summarise_sweep(tmp_path, ["method.sigma"])
    assert list(table["method.sigma"]) == [1.0, 2.0]
    assert list(table["seeds"]) == [2, 1]
    assert list(table["final_cost_mean"]) == [2.0, 2.0]
    assert table["final_cost_se"].iloc[0] == pytest.approx(1.0)  # sd sqrt(2) / sqrt(2)
    assert list(table["states_labeled_mean"]) == [10.0, 20.0]


def test_the_swept_keys_come_from_the_command_line_and_the_sweeper():
    config = OmegaConf.create(
        {
            "hydra": {
                "overrides": {
                    "task": [
                        "domain=needle",
                        "method=dagger,shiv",
                        "seed=range(0,3)",
                        "scale=quick",
                    ]
                },
                "sweeper": {"params": {"method.eps": "median,0.5"}},
            }
        }
    )
    assert swept_keys(config) == ["method", "method.eps"]


@pytest.mark.slow
def test_an_adhoc_sweep_ends_with_its_table(shiv_run, tmp_path):
    proc = shiv_run(
        "-m",
        "domain=needle",
        "method=dagger,shiv",
        "seed=range(0,2)",
        "scale=quick",
        "iterations=1",
        "pictures=false",
        "hydra.sweep.dir=sweep",
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    sweep = tmp_path / "sweep"
    for method, seed in itertools.product(("dagger", "shiv"), (0, 1)):
        found = list((sweep / method / f"seed{seed}").rglob("results.csv"))
        assert len(found) == 1, (method, seed, found)
    table = pd.read_csv(sweep / SWEEP_SUMMARY)
    assert list(table["method"]) == ["dagger", "shiv"]
    assert list(table["seeds"]) == [2, 2]
    assert "sweep summary" in proc.stdout and "±" in proc.stdout
