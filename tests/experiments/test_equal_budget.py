"""The equal-budget learning curves: the sweeps' jobs, the aggregation's known answers, NaN
(never a crash) where a quantity cannot be measured, and real quick runs end to end."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from shiv.app.run_identity import exact_floats, write_manifest
from shiv.experiments.artifacts import aggregate, kind_of
from shiv.experiments.artifacts.equal_budget import (
    against_random,
    budget_label,
    budget_points,
    quantity_name,
    with_budget_performance,
)
from shiv.experiments.measures import (
    bootstrap_rng,
    can_normalise,
    normalisation_constants,
    paired_difference,
    seed_bootstrap,
)
from shiv.experiments.pipeline.plan import QUICK_SEEDS, plan_all, plan_sweep
from shiv.experiments.registry import ARTIFACTS, BY_NAME, NAMES, compose_sweep, jobs
from shiv.experiments.report.summary import build_summary
from shiv.experiments.report.wording import quantity_table

SELECTORS = ["random", "novelty", "shiv", "shiv_code_b", "qbc", "ensemble", "safedagger", "knn"]
BUDGETS = ["0.05", "0.15", "0.4"]
DOMAIN_SEEDS = {"driving": 20, "grasping": 8, "needle": 20}


# --- the sweeps ---------------------------------------------------------------------------


@pytest.mark.parametrize("domain", sorted(DOMAIN_SEEDS))
def test_each_budget_sweep_runs_every_selector_at_every_budget_on_its_seeds(domain):
    spec = compose_sweep(f"budget_{domain}")
    selectors = SELECTORS[:5] + ["confidence"] + SELECTORS[5:] if domain == "driving" else SELECTORS
    expected = [
        {"method": m, "method.budget": b, "seed": str(s)}
        for m in selectors
        for b in BUDGETS
        for s in range(DOMAIN_SEEDS[domain])
    ]
    assert jobs(spec.params) == expected
    # Every job has a folder of its own.
    folders = {
        spec.subdir.replace("${method.name}", j["method"])
        .replace("${method.budget}", j["method.budget"])
        .replace("${seed}", j["seed"])
        for j in expected
    }
    assert len(folders) == len(expected)
    quick = plan_sweep(f"budget_{domain}", "quick", Path("/tmp/x"), None, [])
    assert quick.n_runs == len(selectors) * len(BUDGETS) * QUICK_SEEDS
    assert {j["seed"] for j in quick.jobs} == {str(s) for s in range(QUICK_SEEDS)}


def test_the_budget_artifacts_follow_the_papers_and_have_no_random_control(tmp_path):
    names = [a.name for a in ARTIFACTS]
    budgets = ["budget_driving", "budget_grasping", "budget_needle", "budget_driving_centre"]
    assert names[-4:] == budgets
    assert all(a.kind != "equal_budget" for a in ARTIFACTS[:6])
    plans = plan_all(list(NAMES), "quick", tmp_path, None, [], ablations=False)
    assert [p.name for p in plans][-4:] == budgets
    assert not any(p.name.startswith("budget_") and "+" in p.name for p in plans)


def test_the_quantities_are_named_by_domain_budget_and_selector():
    entry = BY_NAME["budget_driving"]
    names = [q.name for q in kind_of(entry).quantities(entry)]
    assert len(names) == 3 * 8  # random is the reference, not a row
    assert names[0] == "driving_budget_5_novelty_minus_random"
    assert "driving_budget_40_confidence_minus_random" in names
    assert "driving_budget_15_shiv_code_b_minus_random" in names
    needle = BY_NAME["budget_needle"]
    needle_names = [q.name for q in kind_of(needle).quantities(needle)]
    assert not any("confidence" in n for n in needle_names)
    assert all(
        q.unit == "normalised performance difference" for q in kind_of(needle).quantities(needle)
    )
    assert budget_label(0.15) == "15" and budget_label(0.025) == "2.5"


# --- aggregation on synthetic runs --------------------------------------------------------

#: Per-seed advantage of SHIV over random at every online iteration (cost units).
ADVANTAGE = {0: 1.0, 1: 2.0, 2: 4.0}


def synthetic_frame(budgets=(0.05, 0.4), supervisor_cost=0.0) -> pd.DataFrame:
    """Three seeds, iterations 0-2, cost 10 at iteration 0 (the D0 policy) for all; random's
    cost falls by 2 per iteration, SHIV's by 2 and its seed's :data:`ADVANTAGE` more; the
    supervisor costs ``supervisor_cost`` (0: the span is 10)."""
    rows = []
    for method in ("random", "shiv"):
        for budget in budgets:
            for seed, advantage in ADVANTAGE.items():
                for k in range(3):
                    cost = 10.0 - 2 * k - (advantage if method == "shiv" and k else 0.0)
                    rows.append(
                        {
                            "method": method,
                            "budget": budget,
                            "seed": seed,
                            "iteration": k,
                            "states_labeled": k * round(budget * 100),
                            "cost": cost,
                            "supervisor_cost": supervisor_cost,
                            "ended_by": "iterations",
                        }
                    )
    return pd.DataFrame(rows)


def test_the_paired_difference_is_the_mean_over_online_iterations_of_selector_minus_random():
    data = with_budget_performance(synthetic_frame())
    versus = against_random(data, "driving", n_boot=200)
    assert list(versus["selector"]) == ["shiv", "shiv"]
    assert versus["budget"].tolist() == [0.05, 0.4]
    # Span 10: the advantages 1, 2, 4 are 0.1, 0.2, 0.4 at both online iterations.
    np.testing.assert_allclose(versus["difference"], np.mean([0.1, 0.2, 0.4]))
    assert (versus["n_seeds"] == 3).all()
    assert (versus["ci_low"] <= versus["difference"]).all()
    assert (versus["difference"] <= versus["ci_high"]).all()
    assert (versus["ci_low"] > 0).all()  # every seed favours SHIV
    points = budget_points(data, "x", n_boot=200).set_index(["selector", "budget", "measure"])
    # Random's performance is 0.2 k; its mean over iterations 1 and 2 is 0.3, its final 0.4.
    assert points.loc[("random", 0.05, "online_mean"), "mean"] == pytest.approx(0.3)
    assert points.loc[("random", 0.4, "final"), "mean"] == pytest.approx(0.4)
    assert points.loc[("shiv", 0.4, "online_mean"), "mean"] == pytest.approx(0.3 + 0.7 / 3)
    assert points.loc[("shiv", 0.4, "final"), "labels_mean"] == 80


def test_a_budget_without_random_runs_gives_nan_not_a_crash():
    frame = synthetic_frame(budgets=(0.05, 0.15, 0.4))
    frame = frame[~((frame["method"] == "random") & (frame["budget"] == 0.15))]
    versus = against_random(with_budget_performance(frame), "needle", n_boot=100)
    at = versus.set_index("budget")
    assert math.isnan(at.loc[0.15, "difference"]) and at.loc[0.15, "n_seeds"] == 0
    assert at.loc[0.05, "difference"] == pytest.approx(0.7 / 3)
    # A selector the sweep names but that never ran: NaN too.
    missing = against_random(
        with_budget_performance(frame), "needle", selectors=["random", "knn"], budgets=[0.05]
    )
    assert missing["difference"].isna().all()


def test_nothing_is_normalised_where_the_d0_policy_is_as_good_as_the_supervisor():
    data = with_budget_performance(synthetic_frame(supervisor_cost=9.9))
    assert data["performance"].isna().all()
    assert against_random(data, "needle", n_boot=100)["difference"].isna().all()


def write_runs(root: Path, frame: pd.DataFrame) -> None:
    for (method, budget, seed), run in frame.groupby(["method", "budget", "seed"]):
        directory = root / method / f"budget{budget}" / f"seed{seed}"
        directory.mkdir(parents=True)
        run.drop(columns="ended_by").assign(domain="needle", horizon=40).to_csv(
            directory / "results.csv", index=False
        )
        write_manifest(directory, "synthetic", len(run), "iterations")


def test_the_artifact_summary_and_report_from_saved_runs(tmp_path):
    frame = synthetic_frame(budgets=(0.05, 0.15, 0.4))
    frame = frame[~((frame["method"] == "random") & (frame["budget"] == 0.15))]
    write_runs(tmp_path / "runs", frame)
    out = tmp_path / "out"
    aggregate("budget_needle", tmp_path / "runs", out)
    for suffix in (".csv", "_points.csv", "_vs_random.csv", "_per_seed.csv", ".png"):
        assert (out / f"budget_needle{suffix}").is_file()
    curves = pd.read_csv(out / "budget_needle.csv")
    assert list(curves.columns) == [
        "selector",
        "budget",
        "iteration",
        "mean",
        "ci_low",
        "ci_high",
        "n_seeds",
        "labels_mean",
    ]
    summary = build_summary(out, {"budget_needle": tmp_path / "runs"}, "quick")
    rows = summary[summary["artifact"] == "budget_needle"].set_index("quantity")
    assert rows.loc[quantity_name("needle", 0.05, "shiv"), "ours"] == pytest.approx(0.7 / 3)
    assert math.isnan(rows.loc["needle_budget_15_shiv_minus_random", "ours"])  # no random
    assert math.isnan(rows.loc["needle_budget_5_knn_minus_random", "ours"])  # not run
    assert rows["paper"].isna().all()
    # Three seeds: one resample in nine draws a single seed three times, whose standard error
    # is zero, so the family has no simultaneous interval, and no claim is made.
    assert rows["family_ci_low"].isna().all()
    assert rows.loc["needle_budget_5_shiv_minus_random", "largest_open"] == pytest.approx(
        max(abs(rows.loc["needle_budget_5_shiv_minus_random", c]) for c in ("ci_low", "ci_high"))
    )
    table = quantity_table(rows.reset_index())
    assert "SHIV beats random on its own interval alone (no family-wise interval)" in table
    entry = BY_NAME["budget_needle"]
    results = pd.concat([pd.read_csv(p) for p in (tmp_path / "runs").rglob("results.csv")])
    text = kind_of(entry).report_text(entry, rows.reset_index(), out, results)
    assert "At 5 % of each roll-out, the best against random is SHIV, +0.233" in text
    assert "At 15 % of each roll-out, no selector is compared with random" in text
    assert "Beating random on its own interval alone: SHIV." in text
    assert "Without a family-wise interval no claim is made." in text
    assert kind_of(entry).ablation_numbers(frame) == {}
    assert kind_of(entry).ablation_cells(pd.Series(), pd.Series()) == ""


def test_the_report_says_plainly_where_no_selector_beats_random(tmp_path):
    frame = synthetic_frame()
    shiv = frame["method"] == "shiv"
    online = frame["iteration"] > 0
    random_cost = frame.loc[~shiv, "cost"].to_numpy()
    frame.loc[shiv, "cost"] = random_cost + np.where(online[~shiv], frame.loc[~shiv, "seed"] - 1, 0)
    write_runs(tmp_path / "runs", frame)
    aggregate("budget_needle", tmp_path / "runs", tmp_path)
    entry = BY_NAME["budget_needle"]
    text = kind_of(entry).report_text(entry, pd.DataFrame(), tmp_path, None)
    assert text.count("No selector beats random at this budget, even on its own interval") == 2
    # with a family-wise interval (from the summary's rows), the family-wise words
    rows = pd.DataFrame(
        {
            "quantity": [quantity_name("needle", b, "shiv") for b in (0.05, 0.4)],
            "family_ci_low": [-0.2, -0.3],
            "family_ci_high": [0.25, 0.3],
        }
    )
    text = kind_of(entry).report_text(entry, rows, tmp_path, None)
    assert text.count("Family-wise, no selector beats random at this budget.") == 2
    assert "no difference larger than +0.250 either way" in text
    assert "no difference larger than +0.300 either way" in text


def test_the_per_seed_file_gives_back_every_interval_against_random(tmp_path):
    """``budget_<domain>_per_seed.csv`` holds what the differences against random are
    computed from: on it, the same statistic and generator give the same value and interval
    as ``budget_<domain>_vs_random.csv``, without the runs."""
    frame = synthetic_frame(budgets=(0.05, 0.4))
    rng = np.random.default_rng(7)
    online = frame["iteration"] > 0
    frame.loc[online, "cost"] += rng.normal(0, 0.5, online.sum())
    write_runs(tmp_path / "runs", frame)
    aggregate("budget_needle", tmp_path / "runs", tmp_path)
    # The very floats written (older pandas' default parser can be off in the last bit).
    per_seed = pd.read_csv(tmp_path / "budget_needle_per_seed.csv", **exact_floats())
    versus = pd.read_csv(tmp_path / "budget_needle_vs_random.csv", **exact_floats())
    assert list(per_seed.columns[:3]) == ["selector", "budget", "seed"]
    for _, row in versus.iterrows():
        seeds = per_seed[
            (per_seed["selector"] == row["selector"]) & (per_seed["budget"] == row["budget"])
        ]
        seeds = seeds.reset_index(drop=True)
        assert paired_difference(seeds) == row["difference"]
        assert seeds["difference"].mean() == pytest.approx(row["difference"])
        (low,), (high,), _ = seed_bootstrap(
            lambda picked, seeds=seeds: paired_difference(seeds, picked),
            len(seeds),
            bootstrap_rng(quantity_name("needle", row["budget"], row["selector"])),
        )
        assert (low, high) == (row["ci_low"], row["ci_high"])
        assert row["largest_open"] == max(abs(low), abs(high))


# --- real quick runs ----------------------------------------------------------------------


def test_real_quick_runs_aggregate_into_the_artifact(compose_cfg, tmp_path):
    from shiv.app.run import run

    root = tmp_path / "runs"
    for method in ("random", "novelty"):
        for seed in (0, 1):
            cfg = compose_cfg(
                [
                    "domain=needle",
                    "scale=quick",
                    "iterations=2",
                    "progress=false",
                    "pictures=false",
                    f"method={method}",
                    "method.budget=0.15",
                    f"seed={seed}",
                ]
            )
            results = run(cfg, output_dir=root / method / "budget0.15" / f"seed{seed}")
            asked = results["n_queried"].to_numpy()[:-1]
            # round(0.15 x T) of each roll-out of T <= horizon states
            assert ((asked >= 1) & (asked <= round(0.15 * cfg.horizon))).all()
    versus = aggregate("budget_needle", root, tmp_path / "out").set_index("selector")
    assert versus.loc["novelty", "n_seeds"] == 2
    loaded = pd.concat([pd.read_csv(p) for p in root.rglob("results.csv")])
    normalisable = can_normalise(*normalisation_constants(loaded))
    assert np.isfinite(versus.loc["novelty", "difference"]) == normalisable
    assert (tmp_path / "out" / "budget_needle.png").is_file()
