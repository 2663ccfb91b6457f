"""Normalised performance, learning curves and the query reduction at matched performance."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from shiv.experiments.measures import (
    headline_level,
    labels_at,
    learning_curves,
    normalisation_constants,
    pad_runs,
    random_control_difference,
    reduction_curve,
    reduction_table,
    verdict_against,
    with_performance,
)


def make_runs(method: str, labels_per_iter: int, costs: list[float], seeds=(0, 1)) -> list[dict]:
    return [
        {
            "method": method,
            "seed": s,
            "iteration": k,
            "states_labeled": k * labels_per_iter,
            "cost": c + 0.1 * s,
            "supervisor_cost": 1.0,
        }
        for s in seeds
        for k, c in enumerate(costs)
    ]


@pytest.fixture
def frame() -> pd.DataFrame:
    dagger = make_runs("dagger", 100, [10.0, 6.0, 2.0, 1.0])
    shiv = make_runs("shiv", 30, [10.0, 5.0, 1.0, 1.0])
    return pd.DataFrame(dagger + shiv)


def test_normalisation_uses_iteration_zero_and_supervisor(frame):
    c_base, c_sup = normalisation_constants(frame)
    assert c_base == pytest.approx(10.05) and c_sup == 1.0
    perf = with_performance(frame)
    base = perf[perf["iteration"] == 0]["performance"]
    assert base.mean() == pytest.approx(0.0)


def test_curves_have_mean_and_standard_error(frame):
    curves = learning_curves(frame)
    row = curves[(curves["method"] == "dagger") & (curves["iteration"] == 1)].iloc[0]
    assert row["n_runs"] == 2
    assert row["states_labeled_mean"] == 100
    assert row["cost_mean"] == pytest.approx(6.05)
    assert row["cost_se"] == pytest.approx(np.std([6.0, 6.1], ddof=1) / np.sqrt(2))


def test_labels_at_interpolates():
    labels, perf = np.array([0.0, 100.0, 200.0]), np.array([0.0, 0.5, 1.0])
    assert labels_at(labels, perf, 0.75) == pytest.approx(150)
    assert labels_at(labels, perf, 0.0) == 0
    assert np.isnan(labels_at(labels, perf, 1.1))


def test_query_reduction(frame):
    """Worked by hand: C_base = 10.05, C_sup = 1, so performance = (10.05 - cost) / 9.05.

    DAgger's mean costs 6.05, 2.05, 1.05 at 100, 200, 300 labels give performance 4/9.05,
    8/9.05, 9/9.05: 0.9 is reached 0.9 * 9.05 - 8 = 0.145 of the way from 200 to 300, at
    214.5 labels. SHIV's 5.05, 1.05 at 30, 60 labels give 5/9.05, 9/9.05: 0.9 is reached
    (8.145 - 5) / 4 = 0.78625 of the way from 30 to 60, at 53.5875 labels. The reduction is
    1 - 53.5875 / 214.5 = 0.750175. Checked on :func:`reduction_table`, the function the
    reproduction's learning-curve artifacts and summary rows come from.
    """
    table = reduction_table(frame, thresholds=(0.9,), n_boot=50)
    result = table[table["kind"] == "threshold"].iloc[0]
    assert result["threshold"] == 0.9
    assert result["labels_dagger"] == pytest.approx(214.5)
    assert result["labels_shiv"] == pytest.approx(53.5875)
    assert result["reduction"] == pytest.approx(0.750175, abs=1e-6)


def test_runs_that_stop_early_are_carried_forward():
    frame = pd.DataFrame(
        make_runs("shiv", 10, [5.0, 0.0], seeds=(0,))
        + make_runs("dagger", 10, [5.0, 3.0, 0.0], seeds=(0,))
    )
    padded = pad_runs(frame)
    shiv = padded[padded["method"] == "shiv"].sort_values("iteration")
    assert list(shiv["iteration"]) == [0, 1, 2]
    assert list(shiv["states_labeled"]) == [0, 10, 10]
    assert list(shiv["cost"]) == [5.0, 0.0, 0.0]


# --- headline reduction, reduction curve and the random control --------------------------


def curve_runs(method: str, step: int, perf: list[float], seeds=range(4), jitter=0.02):
    """Runs whose mean normalised performance follows ``perf`` (C_base 10, C_sup 0); seeds
    scatter symmetrically around it."""
    seeds = list(seeds)
    centre = (len(seeds) - 1) / 2
    return [
        {
            "method": method,
            "seed": s,
            "iteration": k,
            "states_labeled": k * step,
            "cost": 10.0 * (1 - p) + (jitter * (i - centre) if k else 0.0),
            "supervisor_cost": 0.0,
        }
        for i, s in enumerate(seeds)
        for k, p in enumerate(perf)
    ]


def plateau_frame(seeds=range(4)) -> pd.DataFrame:
    """The needle's case: SHIV plateaus at 0.92, below the paper's 0.95 threshold."""
    return pd.DataFrame(
        curve_runs("dagger", 100, [0.0, 0.5, 0.8, 0.9, 0.93, 0.93], seeds)
        + curve_runs("shiv", 40, [0.0, 0.6, 0.85, 0.92, 0.92, 0.92], seeds)
        + curve_runs("random", 40, [0.0, 0.3, 0.5, 0.6, 0.65, 0.7], seeds)
    )


def test_headline_level_is_the_highest_both_curves_reach_capped_at_095():
    up = np.array([0.0, 0.5, 1.0])
    assert headline_level({"shiv": (up, up), "dagger": (up, up)}) == 0.95
    low = np.array([0.0, 0.4, 0.92])
    assert headline_level({"shiv": (up, low), "dagger": (up, up)}) == pytest.approx(0.92)
    assert np.isnan(headline_level({"shiv": (up, up)}))
    assert np.isnan(headline_level({"shiv": (up, -up), "dagger": (up, up)}))


def test_headline_reduction_is_defined_where_a_fixed_threshold_is_not():
    frame = plateau_frame()
    table = reduction_table(frame, thresholds=(0.95, 0.9, 0.8))
    assert list(table["kind"]) == ["headline", "threshold", "threshold", "threshold"]
    head = table.iloc[0]
    assert head["threshold"] == pytest.approx(0.92, abs=0.01)
    assert 0 < head["reduction"] < 1
    assert head["ci_low"] <= head["reduction"] <= head["ci_high"]
    assert np.isnan(table.iloc[1]["reduction"])  # 0.95: SHIV never gets there
    assert table.iloc[3]["reduction"] > 0
    pd.testing.assert_frame_equal(table, reduction_table(frame, thresholds=(0.95, 0.9, 0.8)))


def test_headline_does_not_flip_with_the_seed_count():
    few = reduction_table(plateau_frame(range(4)), thresholds=()).iloc[0]
    many = reduction_table(plateau_frame(range(40)), thresholds=()).iloc[0]
    assert np.isfinite(few["reduction"]) and np.isfinite(many["reduction"])
    assert many["threshold"] == pytest.approx(few["threshold"], abs=0.01)
    assert many["reduction"] == pytest.approx(few["reduction"], abs=0.03)
    assert many["n_seeds"] == 40


def test_reduction_curve_has_a_band_over_thresholds():
    curve = reduction_curve(plateau_frame(), thresholds=(0.2, 0.5, 0.8, 0.95))
    assert list(curve["threshold"]) == [0.2, 0.5, 0.8, 0.95]
    reached = curve.dropna(subset=["reduction"])
    assert len(reached) == 3
    assert (reached["ci_low"] <= reached["reduction"] + 1e-9).all()
    assert (reached["reduction"] <= reached["ci_high"] + 1e-9).all()


def test_random_control_difference_is_paired_by_seed_and_signed():
    frame = plateau_frame()
    result = random_control_difference(frame)
    # SHIV minus random over iterations 1..5: mean of (0.3, 0.35, 0.32, 0.27, 0.22)
    assert result["difference"] == pytest.approx(np.mean([0.3, 0.35, 0.32, 0.27, 0.22]))
    assert result["ci_low"] <= result["difference"] <= result["ci_high"]
    assert result["n_seeds"] == 4
    assert verdict_against(result["ci_low"], result["ci_high"], "SHIV", "random") == (
        "SHIV beats random"
    )
    swapped = frame.replace({"method": {"shiv": "random", "random": "shiv"}})
    assert random_control_difference(swapped)["difference"] < 0
    assert np.isnan(random_control_difference(frame[frame["method"] != "random"])["difference"])
    assert "no difference" in verdict_against(-0.1, 0.2, "SHIV", "random")


def test_no_interval_where_the_full_sample_gives_no_reduction():
    table = reduction_table(plateau_frame(), thresholds=(0.95,))
    row = table.iloc[1]
    assert np.isnan(row["reduction"]) and np.isnan(row["ci_low"]) and np.isnan(row["ci_high"])


def test_per_seed_grids_are_the_inputs_of_the_mean_curves():
    """The bootstrap resamples per-seed grids (SeedGrids); with every seed drawn once they
    must give the mean curves the CSV holds (learning_curves), and each grid row must be
    that seed's padded run. Hand values: seed 1's SHIV stops by the stop rule at iteration 1
    (cost 0), so it is carried forward at 0 cost and 20 labels."""
    from shiv.experiments.measures import SeedGrids

    rows = [
        ("dagger", 0, [0, 50, 100], [8.0, 4.0, 2.0]),
        ("dagger", 1, [0, 50, 100], [10.0, 6.0, 0.0]),
        ("shiv", 0, [0, 10, 30], [8.0, 5.0, 1.0]),
        ("shiv", 1, [0, 20], [10.0, 0.0]),
    ]
    frame = pd.DataFrame(
        [
            {
                "method": m,
                "seed": s,
                "iteration": k,
                "states_labeled": labels[k],
                "cost": costs[k],
                "supervisor_cost": 0.0,
                "ended_by": "stop_cost" if (m, s) == ("shiv", 1) else "iterations",
            }
            for m, s, labels, costs in rows
            for k in range(len(costs))
        ]
    )
    grids = SeedGrids(frame, ["shiv", "dagger"])
    np.testing.assert_array_equal(grids.cost["shiv"], [[8.0, 5.0, 1.0], [10.0, 0.0, 0.0]])
    np.testing.assert_array_equal(grids.labels["shiv"], [[0, 10, 30], [0, 20, 20]])
    np.testing.assert_array_equal(grids.base, [8.0, 10.0])
    # C_base = 9, C_sup = 0: SHIV's mean costs 9, 2.5, 0.5 give 0, 6.5/9, 8.5/9.
    labels, perf = grids.curves()["shiv"]
    np.testing.assert_allclose(labels, [0, 15, 25])
    np.testing.assert_allclose(perf, [0, 6.5 / 9, 8.5 / 9])
    curves = learning_curves(frame).sort_values(["method", "iteration"])
    for method in ("shiv", "dagger"):
        mean = curves[curves["method"] == method]
        labels, perf = grids.curves()[method]
        np.testing.assert_allclose(mean["states_labeled_mean"], labels)
        np.testing.assert_allclose(mean["performance_mean"], perf)
    # Drawing seed 1 twice is the curve of seed 1 alone (C_base = 10 on that draw).
    labels, perf = grids.curves(np.array([1, 1]))["dagger"]
    np.testing.assert_allclose(perf, [0, 0.4, 1.0])


def test_fig6_rows_on_hand_built_roll_outs():
    """Three tracks' roll-outs of one selector, by hand. Track 0: 10 states, truly risky
    {0, 1, 2, 3}, flagged {0, 1, 2, 8, 9}: misses 1 of 4 (25 %) flagging 50 %. Track 1: 20
    states, 5 truly risky, 2 flagged both risky: misses 3 of 5 (60 %) flagging 10 %. Track 2:
    no truly risky state, 3 of 10 flagged: no miss rate (left out of its mean), query rate
    30 %. Miss rate 42.5; query rate 30; random misses 100 - q in expectation, so the
    selector beats it by (50 - 25) and (90 - 60) points on tracks 0 and 1: 27.5."""
    from shiv.experiments.artifacts.query_selection import fig6_rows

    tracks = [(10, 4, 5, 1), (20, 5, 2, 3), (10, 0, 3, 0)]
    frame = pd.DataFrame(
        [
            {
                "seed": seed,
                "selector": "shiv",
                "n_states": n,
                "n_truly_risky": risky,
                "n_flagged": flagged,
                "miss_rate": 100.0 * missed / risky if risky else float("nan"),
                "query_rate": 100.0 * flagged / n,
            }
            for seed, (n, risky, flagged, missed) in enumerate(tracks)
        ]
    )
    rows = {r["quantity"]: r for r in fig6_rows(frame)}
    assert rows["fig6_miss_rate_shiv"]["ours"] == pytest.approx(42.5)
    assert rows["fig6_miss_rate_shiv"]["paper"] == 15
    assert rows["fig6_query_rate_shiv"]["ours"] == pytest.approx(30.0)
    assert rows["fig6_beats_random_shiv"]["ours"] == pytest.approx(27.5)
    assert np.isnan(rows["fig6_miss_rate_novelty"]["ours"])  # no track of it


def test_fig6_equal_budget_rows_on_hand_built_roll_outs():
    """Two tracks of SHIV's miss rates at the budgets: track 0 misses 100 - q, track 1
    nothing at any budget; a third track has no truly risky state (NaN at every budget) and
    counts neither for SHIV nor for random. Runs from before the budget columns give NaN."""
    from shiv.app.query_selection import BUDGETS, budget_column
    from shiv.experiments.artifacts.query_selection import fig6_rows

    misses = [[100.0 - q for q in BUDGETS], [0.0] * len(BUDGETS), [np.nan] * len(BUDGETS)]
    frame = pd.DataFrame(
        [
            {
                "seed": seed,
                "selector": "shiv",
                "miss_rate": track[0],
                "query_rate": 10.0,
                **{budget_column(q): m for q, m in zip(BUDGETS, track, strict=True)},
            }
            for seed, track in enumerate(misses)
        ]
    )
    rows = {r["quantity"]: r for r in fig6_rows(frame)}
    random_auc = 100.0 - np.mean(BUDGETS)
    assert rows["fig6_miss_auc_shiv"]["ours"] == pytest.approx(random_auc / 2)
    assert rows["fig6_miss_auc_random"]["ours"] == pytest.approx(random_auc)
    assert rows["fig6_miss_auc_random"]["ci_low"] == pytest.approx(random_auc)
    assert rows["fig6_equal_budget_10_shiv"]["ours"] == pytest.approx(45.0)
    assert rows["fig6_equal_budget_20_random"]["ours"] == pytest.approx(80.0)
    assert np.isnan(rows["fig6_miss_auc_knn"]["ours"])  # no track of it
    before = {r["quantity"]: r for r in fig6_rows(frame.drop(columns=budget_column(5)))}
    assert np.isnan(before["fig6_equal_budget_5_shiv"]["ours"])
    assert np.isnan(before["fig6_miss_auc_shiv"]["ours"])
