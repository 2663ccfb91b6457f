"""``shiv.compare``: every selector against random at equal budgets on a task of the user's,
in one call (issue 38, Deliver 1): the example, equal labels where episodes end early, the
same run as ``shiv-run``, determinism, and refusals before any work."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge
from sklearn.svm import LinearSVC

import shiv
from shiv.app.config import METHOD_SCHEMAS
from shiv.app.methods import budget_methods
from shiv.experiments.api.comparison import TABLE_COLUMNS, Comparison

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
INTERVAL = r"[+-]\d\.\d{3} \[[+-]\d\.\d{3}, [+-]\d\.\d{3}\]"


class StopsAtGoal(PointReachEnv):
    """Point reaching whose episode ends once the point is within 0.4 of the goal, as
    CartPole's ends when the pole falls: how long a roll-out lasts depends on the policy."""

    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        return obs, reward, bool(np.linalg.norm(self.goal - self.x) < 0.4), truncated, info


class FlatCost(PointReachEnv):
    """Every episode costs 1: the D0 policy already matches the supervisor."""

    def episode_cost(self):
        return 1.0


def rollout_lengths(runs: pd.DataFrame) -> pd.Series:
    """T of each labelled iteration's roll-out, from results.csv (n_queried / query_rate)."""
    return (runs["n_queried"] / runs["query_rate"]).round().astype(int)


def small(**settings):
    """A compare call of seconds on the point-reaching task (or ``env=...``)."""
    defaults = dict(
        env=PointReachEnv,
        policy=KernelRidge(kernel="rbf"),
        selectors={"shiv": shiv.SHIV(sigma=3.0, sigma_r=1.0), "novelty": shiv.NoveltyOCSVM(3.0)},
        seeds=[0, 1],
        iterations=2,
        horizon=20,
        eval_episodes=1,
        n_boot=50,
    )
    defaults.update(settings)
    return shiv.compare(defaults.pop("env"), defaults.pop("policy"), **defaults)


def test_the_example_prints_the_table_with_intervals_and_writes_figure_and_csv(
    capsys, monkeypatch, tmp_path
):
    script = EXAMPLES / "compare_selectors.py"
    assert len(script.read_text().splitlines()) < 20
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(script), run_name="__main__")
    out = capsys.readouterr().out
    for name in ("SHIV", "One-class SVM"):
        for budget in ("10 %", "30 %"):
            line = re.search(rf"^{re.escape(name)} +{budget} .*$", out, flags=re.M)
            assert line, f"no row for {name} at {budget}:\n{out}"
            assert re.search(INTERVAL, line.group(0)), line.group(0)  # minus random, interval
    assert len(re.findall(r"^Random +\d+ % ", out, flags=re.M)) == 2
    folder = tmp_path / "compare_point_reach"
    files = {p.name for p in folder.iterdir()}
    stem = "budget_PointReachEnv"
    assert files == {
        "results.csv",
        "table.csv",
        f"{stem}.csv",
        f"{stem}_points.csv",
        f"{stem}_vs_random.csv",
        f"{stem}.png",
    }
    runs = pd.read_csv(folder / "results.csv")
    assert len(runs) == 3 * 2 * 3 * 5  # selectors x budgets x seeds x iterations 0..4
    assert set(runs["method"]) == {"random", "shiv", "novelty"}
    table = pd.read_csv(folder / "table.csv")
    assert list(table.columns) == TABLE_COLUMNS and len(table) == 6
    assert (folder / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
    # docs/library.md opens with this example: its code, and the rows it prints.
    guide = (EXAMPLES.parent / "docs" / "library.md").read_text()
    section = guide.split("## Compare every selector with random", 1)[1].split("\n## ", 1)[0]
    code, printed = re.findall(r"```(?:python)?\n(.*?)```", section, flags=re.S)[:2]
    assert code == script.read_text().split('"""\n\n', 1)[1]

    def rows(text):
        return re.findall(r"^(\S.*?%) +(\d+) ", text, flags=re.M)

    assert rows(printed) == rows(out) and len(rows(out)) == 6


def test_budget_labels_gives_every_selector_exactly_n_labels_where_episodes_end_early():
    result = small(env=StopsAtGoal, budget_labels=(3, 6), horizon=40, iterations=3)
    asking = result.runs[result.runs["iteration"] < 3]
    lengths = rollout_lengths(asking)
    assert (lengths < 40).any()  # episodes ended early ...
    assert lengths.groupby([asking["seed"], asking["iteration"]]).nunique().max() > 1  # unequally
    assert (lengths >= 6).all()
    assert (asking["n_queried"] == asking["budget_labels"]).all()  # ... and every run asked n
    assert set(asking["method"]) == {"random", "shiv", "novelty"}
    assert asking["budget"].isna().all()
    table = result.table.set_index(["selector", "budget_labels"])
    for n in (3, 6):
        assert (table.xs(n, level="budget_labels")["labels"] == 3 * n).all()
        assert (table.xs(n, level="budget_labels")["labels_per_iteration"] == n).all()
    assert "3 per iteration" in str(result) and result.budget_axis == "labels"
    # A share of each roll-out, on the same task: the selectors ask different numbers.
    shares = small(env=StopsAtGoal, budgets=0.2, horizon=40, iterations=3).runs
    asked = shares[shares["iteration"] < 3].groupby(["seed", "iteration"])["n_queried"]
    assert asked.nunique().max() > 1


def test_each_run_is_the_run_shiv_run_makes(shiv_run, tmp_path):
    proc = shiv_run(
        "--config-dir",
        str(EXAMPLES),
        "domain=point_reach",
        "scale=quick",
        "method=novelty",
        "method.budget=0.2",
        "seed=1",
        "pictures=false",
        "hydra.run.dir=run",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    cli = pd.read_csv(tmp_path / "run" / "results.csv")
    sizes = dict(seeds=[1], iterations=3, horizon=30)  # point_reach.yaml at scale=quick
    result = small(selectors=["novelty"], sigma=3.0, budgets=0.2, **sizes)
    ours = result.runs[result.runs["method"] == "novelty"].reset_index(drop=True)
    measured = [
        "iteration",
        "states_labeled",
        "d0_size",
        "n_train",
        "cost",
        "supervisor_cost",
        "supervisor_eval_cost",
        "eval_cost",
        "audit_risky_rate",
        "audit_recall",
        "audit_precision_novel",
        "train_error",
        "query_rate",
        "n_queried",
        "budget",
        "flag_novel",
        "flag_budget",
        "method.sigma",
        "method.nu",
    ]
    pd.testing.assert_frame_equal(ours[measured], cli[measured], check_dtype=False)
    measured_part = list(cli.columns[: list(cli.columns).index("config_hash") + 1])
    assert set(measured_part) <= set(ours.columns)  # every column but the CLI's config values


def test_the_same_inputs_give_the_same_outputs_whatever_n_jobs():
    first = small(budgets=(0.1, 0.3))
    again = small(budgets=(0.1, 0.3), n_jobs=2)
    clocks = [c for c in first.runs if c.startswith("time_") or c == "wall_time_s"]
    pd.testing.assert_frame_equal(first.runs.drop(columns=clocks), again.runs.drop(columns=clocks))
    for part in ("table", "curves", "points", "versus"):
        pd.testing.assert_frame_equal(getattr(first, part), getattr(again, part))
    assert str(first) == str(again)


def test_by_default_every_selector_that_fits_the_policy_and_ranks_states():
    result = small(selectors=None, budgets=0.2, iterations=1, horizon=10, audit=False)
    assert set(result.runs["method"]) == set(budget_methods("regressor", METHOD_SCHEMAS).split(","))
    code_b = result.runs[result.runs["method"] == "shiv_code_b"]
    assert (code_b["method.carve_out"] == "last_state").all()  # its YAML, not only its schema
    assert (result.runs.loc[result.runs["method"] == "shiv", "method.sigma"] == 1.0).all()


def test_nothing_to_compare_where_the_d0_policy_matches_the_supervisor(tmp_path):
    result = small(env=FlatCost, budgets=0.3, iterations=1, horizon=10)
    assert isinstance(result, Comparison) and not result.normalisable
    assert "nothing to compare: the D0 policy already matches the supervisor" in str(result)
    assert set(result.table["verdict"]) == {"the reference", "nothing to compare"}
    paths = result.to_csv(tmp_path)
    assert paths["figure"].is_file()


class Unranked:
    def fit(self, X, U, policy):
        return self

    def is_risky(self, X):
        return np.ones(len(X), dtype=bool)


@pytest.mark.parametrize(
    ("settings", "error", "message"),
    [
        (dict(budgets=0.1, budget_labels=5), ValueError, r"^budgets and budget_labels: give one"),
        (dict(budgets=1.5), shiv.params.InvalidParameterError, "budget"),
        (dict(budget_labels=0), shiv.params.InvalidParameterError, "budget_labels"),
        (dict(selectors={"random": shiv.SHIV(1.0, 1.0)}), ValueError, "'random' names the ref"),
        (dict(selectors=["confidence"]), ValueError, r"'confidence' is no method that fits a reg"),
        (dict(selectors={"mine": Unranked()}), TypeError, r"needs a selector with score\(X\)"),
        (dict(selectors={"shiv": shiv.SHIV(sigma=-1.0, sigma_r=1.0)}), ValueError, "sigma"),
        (dict(seeds=[1, 1]), ValueError, "distinct seeds"),
        (dict(policy=LinearSVC()), ValueError, "is a classifier but PointReachEnv has contin"),
    ],
)
def test_bad_arguments_fail_in_one_line_before_any_run(settings, error, message):
    with pytest.raises(error, match=message):
        small(**settings)


def test_the_facade_loads_compare_on_first_use():
    from shiv.experiments.api import comparison

    assert shiv.compare is comparison.compare and shiv.Comparison is comparison.Comparison
    assert "compare" in shiv.__all__ and "compare" in dir(shiv)
