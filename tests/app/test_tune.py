"""sigma by the paper's grid search: the choice rule, method.sigma=auto, the cache, shiv-tune."""

from __future__ import annotations

import logging
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from shiv.app import tune as app_tune
from shiv.app.config import ConfigError
from shiv.app.run import run
from shiv.app.tune import GRID_FILE, at_grid_edge, default_grid, resolve_auto_bandwidths
from shiv.app.validation import validate
from shiv.tuning import TABLE_COLUMNS, choose, log_grid, tune_bandwidths

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["domain=needle", "method=shiv", "scale=quick", "progress=false", "pictures=false"]


def table(rows):
    return pd.DataFrame(rows, columns=["sigma", "sigma_r", "labels", "loss"])


def chosen_sigma(frame: pd.DataFrame) -> float:
    (value,) = frame.loc[frame["chosen"], "sigma"]
    return value


def test_the_fewest_labels_within_the_tolerance_of_the_best_loss_win():
    grid = table([[0.5, 1, 300, 0.100], [1, 1, 200, 0.105], [2, 1, 120, 0.109], [4, 1, 50, 0.2]])
    picked = choose(grid, tolerance=0.1)
    assert picked["within_tolerance"].tolist() == [True, True, True, False]
    assert chosen_sigma(picked) == 2
    assert chosen_sigma(choose(grid, tolerance=0.0)) == 0.5
    assert chosen_sigma(choose(grid, tolerance=1.5)) == 4


def test_ties_go_to_the_lower_loss_then_the_smaller_bandwidth_and_nan_is_never_chosen():
    tied = table([[4, 1, 100, 0.10], [2, 1, 100, 0.10], [8, 1, 100, 0.09], [16, 1, 10, np.nan]])
    picked = choose(tied, tolerance=0.5)
    assert chosen_sigma(picked) == 8
    assert not picked["within_tolerance"].iloc[3]
    assert chosen_sigma(choose(tied.iloc[:2], tolerance=0.5)) == 2
    assert picked["chosen"].sum() == 1


@pytest.mark.parametrize("tolerance", [-0.1, float("nan"), "wide"])
def test_a_bad_tolerance_is_refused(tolerance):
    with pytest.raises(ValueError, match="tolerance"):
        choose(table([[1, 1, 10, 0.1]]), tolerance=tolerance)


def test_a_choice_at_the_edge_of_the_grid_is_noted():
    grid = choose(table([[1, 1, 300, 0.1], [2, 1, 100, 0.1], [4, 1, 90, 0.5]]), 0.1)
    assert at_grid_edge(grid, ["sigma"]) == []
    edge = choose(table([[1, 1, 300, 0.1], [2, 1, 100, 0.1], [4, 1, 90, 0.1]]), 0.1)
    (note,) = at_grid_edge(edge, ["sigma"])
    assert "sigma = 4 is the grid's largest" in note and "tune.sigma_grid" in note
    assert at_grid_edge(edge, ["sigma_r"]) == []  # a single value is no grid


def test_a_flat_loss_is_said_not_chosen_silently():
    """Issue 38 (Pendulum): the loss was about 2.0 at every grid point and the search picked
    the point asking fewest labels without a word."""
    from shiv.app.tune import tuning_notes
    from shiv.tuning import flat_loss_note

    flat = choose(table([[1, 1, 300, 2.01], [2, 1, 100, 2.05], [4, 1, 90, 2.00]]), 0.1)
    note = flat_loss_note(flat)
    assert note.startswith("bandwidth grid search: the held-out loss is flat across the grid")
    assert "2 to 2.05 over 3 points" in note and "(sigma=4, sigma_r=1)" in note
    assert note in tuning_notes(flat, ["sigma"])
    steep = choose(table([[1, 1, 300, 0.1], [2, 1, 100, 0.1], [4, 1, 90, 0.5]]), 0.1)
    assert flat_loss_note(steep) is None and flat_loss_note(choose(table([[1, 1, 9, 1]]))) is None


def test_the_library_search_warns_when_its_loss_is_flat(monkeypatch):
    import shiv.tuning
    from shiv import ShivWarning

    monkeypatch.setattr(shiv.tuning, "held_out_loss", lambda *args: np.full(5, 2.0))
    from point_reach import PointReachEnv
    from sklearn.kernel_ridge import KernelRidge

    env = PointReachEnv(trial_seed=5000)
    X0 = np.random.default_rng(0).normal(size=(10, 2))
    with pytest.warns(ShivWarning, match="flat across the grid"):
        result = tune_bandwidths(
            env, KernelRidge(), (X0, X0 * 0.1), [0.5, 5.0], [1.0], horizon=5, iterations=1
        )
    assert result.flat and result.table["within_tolerance"].all()


def test_the_domain_grids_surround_the_paper_values():
    assert default_grid("needle", 2.0) == [0.5, 1.0, 2.0, 4.0, 8.0]
    assert default_grid("grasping", 6.0)[0] == 1.5
    driving = default_grid("driving", 200.0)
    assert {50, 150, 200, 250, 350} <= set(driving) and min(driving) == 5
    assert set(default_grid("driving", 200.0, quick=True)) < set(driving)
    assert default_grid("needle", 2.0, quick=True) == [1.0, 2.0, 4.0]  # one octave each side
    assert log_grid(3.0, octaves=1) == [1.5, 3.0, 6.0]


def test_the_library_search_runs_one_trial_per_grid_point_on_a_users_task():
    from point_reach import PointReachEnv
    from sklearn.kernel_ridge import KernelRidge

    from shiv import collect_demonstrations

    env = PointReachEnv(trial_seed=5000)
    X0, U0 = collect_demonstrations(env, 2, 30, 5000)
    result = tune_bandwidths(
        env, KernelRidge(kernel="rbf"), (X0, U0), [0.3, 30.0], [1.0, 2.0], horizon=30
    )
    assert list(result.table.columns) == list(TABLE_COLUMNS)
    assert len(result.table) == 4 and result.table["chosen"].sum() == 1
    assert (result.table["n_states"] == 30).all()
    # A tiny bandwidth calls every state novel: it asks more than a wide one.
    by_sigma = result.table.groupby("sigma")["labels"].mean()
    assert by_sigma[0.3] > by_sigma[30.0]
    row = result.table[result.table["chosen"]].iloc[0]
    assert (result.sigma, result.sigma_r) == (row["sigma"], row["sigma_r"])


def test_auto_composes_and_validates_and_other_strings_are_refused(compose_cfg):
    validate(compose_cfg([*QUICK, "method.sigma=auto", "method.sigma_r=auto"]))
    with pytest.raises(ConfigError, match=r"^method\.sigma='wide' is not allowed: .*'auto'"):
        validate(compose_cfg([*QUICK, "method.sigma=wide"]))
    with pytest.raises(ConfigError, match=r"^method\.sigma_r=-1"):
        validate(compose_cfg([*QUICK, "method.sigma=auto", "method.sigma_r=-1"]))


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("tune.seed=-1", "tune.seed"),
        ("tune.iterations=0", "tune.iterations"),
        ("tune.tolerance=-0.5", "tune.tolerance"),
        ("tune.sigma_grid=[]", "tune.sigma_grid"),
        ("tune.sigma_grid=[1,0]", "tune.sigma_grid"),
    ],
)
def test_bad_tune_values_are_refused_by_key(compose_cfg, override, key):
    with pytest.raises(ConfigError, match=rf"^{re.escape(key)}="):
        validate(compose_cfg([*QUICK, "method.sigma=auto", override]))


def test_sigma_auto_runs_records_the_choice_and_a_sweep_searches_once(
    compose_cfg, tmp_path, monkeypatch, caplog
):
    cache = tmp_path / "cache"
    overrides = [*QUICK, "method.sigma=auto", f"tune.cache_dir={cache}", "tune.sigma_grid=[1,4]"]
    cfg = compose_cfg([*overrides, "seed=1"])
    validate(cfg)
    results = run(cfg, output_dir=tmp_path / "seed1")
    grid = pd.read_csv(tmp_path / "seed1" / GRID_FILE)
    assert grid["sigma"].tolist() == [1.0, 4.0] and grid["chosen"].sum() == 1
    chosen = chosen_sigma(grid)
    assert (results["sigma_chosen"] == chosen).all()
    assert (results["method.sigma"] == chosen).all()
    assert results["sigma_r_chosen"].isna().all()
    assert len(list(cache.glob("needle-*.csv"))) == 1

    def no_search(*_args, **_kwargs):
        raise AssertionError("the grid search ran again instead of reusing its cache")

    monkeypatch.setattr(app_tune, "search", no_search)
    with caplog.at_level(logging.INFO, logger="shiv.app.tune"):
        again, values = resolve_auto_bandwidths(
            compose_cfg([*overrides, "seed=2"]), run_dir=tmp_path / "seed2"
        )
    assert values == {"sigma_chosen": chosen} and again.method.sigma == chosen
    assert "reusing" in caplog.text
    assert (tmp_path / "seed2" / GRID_FILE).is_file()
    # Another grid is another search.
    with pytest.raises(AssertionError, match="ran again"):
        resolve_auto_bandwidths(
            compose_cfg([*QUICK, "method.sigma=auto", f"tune.cache_dir={cache}"])
        )


def test_without_auto_the_config_is_untouched_and_nothing_is_chosen(compose_cfg):
    cfg = compose_cfg(QUICK)
    same, chosen = resolve_auto_bandwidths(cfg)
    assert chosen == {} and OmegaConf.to_container(same) == OmegaConf.to_container(cfg)


def test_a_run_without_auto_records_nan_choices(compose_cfg, tmp_path):
    results = run(compose_cfg([*QUICK, "iterations=1"]), output_dir=tmp_path / "run")
    assert results["sigma_chosen"].isna().all() and results["sigma_r_chosen"].isna().all()
    assert not (tmp_path / "run" / GRID_FILE).exists()


def shiv_tune_command() -> list[str]:
    script = Path(sys.executable).parent / "shiv-tune"
    return [str(script)] if script.exists() else [sys.executable, "-m", "shiv.app.tune"]


def test_shiv_tune_prints_the_table_and_the_chosen_sigma(tmp_path):
    done = subprocess.run(
        [*shiv_tune_command(), "domain=needle", "scale=quick", f"tune.cache_dir={tmp_path}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    header = next(line for line in done.stdout.splitlines() if line.lstrip().startswith("sigma"))
    assert {"sigma", "sigma_r", "labels", "loss"} <= set(header.split())
    rows = [line for line in done.stdout.splitlines() if re.match(r"^\s*\d", line)]
    assert len(rows) == len(default_grid("needle", 2.0, quick=True))
    assert sum("<- chosen" in r for r in rows) == 1
    (value,) = re.findall(r"^chosen: sigma = ([\d.e+-]+) \(paper: 2\)", done.stdout, flags=re.M)
    assert float(value) in default_grid("needle", 2.0)


def test_shiv_tune_refuses_a_method_without_bandwidths(tmp_path):
    done = subprocess.run(
        [*shiv_tune_command(), "domain=needle", "method=dagger"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].startswith("shiv-tune: method=dagger")


def test_the_tuning_doc_example_runs(capsys, monkeypatch):
    text = (ROOT / "docs" / "tuning.md").read_text()
    section = text.split("## From the library, on your own task", 1)[1]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    monkeypatch.chdir(ROOT / "examples")
    exec(compile(code, "docs/tuning.md", "exec"), {"__name__": "tuning_example"})
    out = capsys.readouterr().out
    (sigma,) = re.findall(r"^chosen sigma: ([\d.]+)$", out, flags=re.M)
    assert float(sigma) in log_grid(3.0)
    labels, cost = re.findall(r"^labels: (\d+) final cost: ([\d.]+)$", out, flags=re.M)[0]
    assert int(labels) > 0 and math.isfinite(float(cost))


def test_grid_points_measured_alone_give_the_whole_searchs_table(
    compose_cfg, tmp_path, monkeypatch
):
    """A reproduction measures a search's grid points as jobs of their own, in any order; the
    run that tunes then reads them: its table equals the one the search measures in one go."""
    import shiv.tuning
    from shiv.app.tune import auto_keys, grid_points, measure_grid_point, search, tuned_table

    overrides = [*QUICK, "method.sigma=auto", "tune.sigma_grid=[1,4]", "tune.iterations=2"]
    whole = search(compose_cfg([*overrides, "tune.cache_dir=null"]), ["sigma"])
    cfg = compose_cfg([*overrides, f"tune.cache_dir={tmp_path / 'cache'}"])
    points = grid_points(cfg)
    assert points == [(1.0, 1.0), (4.0, 1.0)]
    for sigma, sigma_r in reversed(points):
        measure_grid_point(cfg, sigma, sigma_r)

    def measured_again(*_args, **_kwargs):
        raise AssertionError("a grid point measured alone was measured again")

    monkeypatch.setattr(shiv.tuning, "grid_point", measured_again)
    table, cached = tuned_table(cfg, auto_keys(cfg.method))
    assert not cached
    pd.testing.assert_frame_equal(table, whole)
