"""The reproduction's measures on evaluation episodes, its one normalisation rule, the trials
that need no labels, and Table I's flag share per sigma, on synthetic results frames."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from shiv.experiments.measures import (
    can_normalise,
    has_evaluation,
    learning_curves,
    measured_costs,
    normalisation_constants,
    random_control_difference,
    reduction_table,
    runs_without_labels,
)


def runs(method, seed, costs, evals=None, labels_per_iter=10, sup=1.0, sup_eval=None, **extra):
    """One run's rows: roll-out costs ``costs`` and, if given, evaluation costs ``evals``."""
    rows = []
    for k, cost in enumerate(costs):
        row = {
            "method": method,
            "seed": seed,
            "iteration": k,
            "states_labeled": k * labels_per_iter,
            "cost": cost,
            "supervisor_cost": sup,
            "ended_by": extra.get("ended_by", "iterations"),
        }
        if evals is not None:
            row["eval_cost"] = evals[k]
            row["supervisor_eval_cost"] = sup_eval
        for column, values in extra.items():
            if column != "ended_by":
                row[column] = values[k]
        rows.append(row)
    return rows


def test_evaluation_columns_drive_the_curves_and_the_normalisation():
    """Roll-out costs say nothing (10 throughout, supervisor 10): alone they cannot be
    normalised. The evaluation episodes do: C_base = mean of iteration 0's eval_cost over
    seeds = (8 + 6) / 2 = 7, C_sup = supervisor_eval_cost = 2, so DAgger's final mean
    eval_cost 2 is performance 1 and SHIV's 4.5 is 0.5."""
    frame = pd.DataFrame(
        runs("dagger", 0, [10, 10, 10], [8, 5, 2], sup=10, sup_eval=2.0)
        + runs("dagger", 1, [10, 10, 10], [6, 4, 2], sup=10, sup_eval=2.0)
        + runs("shiv", 0, [10, 10, 10], [8, 6, 5], sup=10, sup_eval=2.0)
        + runs("shiv", 1, [10, 10, 10], [6, 5, 4], sup=10, sup_eval=2.0)
    )
    assert normalisation_constants(frame) == (7.0, 2.0)
    curves = learning_curves(frame)
    last = curves[curves["iteration"] == 2].set_index("method")
    assert last.loc["dagger", "performance_mean"] == pytest.approx(1.0)
    assert last.loc["shiv", "performance_mean"] == pytest.approx(0.5)
    assert (curves["cost_measure"] == "eval_cost").all()
    assert last.loc["shiv", "cost_mean"] == pytest.approx(4.5)
    # The learning roll-out's columns are kept beside them.
    measured = measured_costs(frame)
    assert (measured["rollout_cost"] == 10).all() and measured_costs(measured) is measured
    # Without the evaluation columns: the roll-out's cost, too flat to normalise.
    bare = frame.drop(columns=["eval_cost", "supervisor_eval_cost"])
    assert normalisation_constants(bare) == (10.0, 10.0)
    assert learning_curves(bare)["performance_mean"].isna().all()
    assert (learning_curves(bare)["cost_measure"] == "cost").all()


def test_the_headline_and_the_random_comparison_use_the_evaluation_columns():
    """SHIV's eval costs fall faster than random's, the roll-out costs the other way round:
    the comparison must follow the evaluation episodes. Gap per seed (random - SHIV eval
    costs over iterations 1, 2): seed 0 (1 + 1) / 2 = 1, seed 1 (2 + 2) / 2 = 2; mean 1.5 over
    C_base - C_sup = 9 - 1 = 8: +0.1875."""
    kw = {"sup": 1.0, "sup_eval": 1.0}
    frame = pd.DataFrame(
        runs("shiv", 0, [9, 9, 9], [9, 5, 3], **kw)
        + runs("shiv", 1, [9, 9, 9], [9, 4, 2], **kw)
        + runs("random", 0, [9, 1, 1], [9, 6, 4], **kw)
        + runs("random", 1, [9, 1, 1], [9, 6, 4], **kw)
        + runs("dagger", 0, [9, 9, 9], [9, 3, 1], **kw)
        + runs("dagger", 1, [9, 9, 9], [9, 3, 1], **kw)
    )
    difference = random_control_difference(frame, n_boot=50)
    assert difference["difference"] == pytest.approx(1.5 / 8)
    head = reduction_table(frame, thresholds=(), n_boot=50).iloc[0]
    # SHIV peaks at (9 - 2.5) / 8 = 0.8125 at 20 labels; DAgger (0.75 at 10, 1 at 20) reaches
    # it a quarter of the way, at 12.5. On the roll-out costs SHIV's curve would be flat.
    assert head["threshold"] == pytest.approx(0.8125)
    assert head["labels_shiv"] == pytest.approx(20.0)
    assert head["labels_dagger"] == pytest.approx(12.5)


def test_one_normalisation_rule_for_the_figure_the_headline_and_the_random_comparison():
    """C_base - C_sup = 0.2, 2 % of C_base = 10: the figure refuses to normalise, and so must
    every number of the summary (before: a span above 0 was enough for the headline and the
    random comparison)."""
    frame = pd.DataFrame(
        runs("dagger", 0, [10.0, 9.9, 9.8], sup=9.8)
        + runs("dagger", 1, [10.0, 9.9, 9.8], sup=9.8)
        + runs("shiv", 0, [10.0, 9.85, 9.8], sup=9.8)
        + runs("shiv", 1, [10.0, 9.85, 9.8], sup=9.8)
        + runs("random", 0, [10.0, 10.0, 9.95], sup=9.8)
        + runs("random", 1, [10.0, 10.0, 9.95], sup=9.8)
    )
    assert not can_normalise(*normalisation_constants(frame))
    assert learning_curves(frame)["performance_mean"].isna().all()
    assert np.isnan(reduction_table(frame, thresholds=(0.5,), n_boot=50)["reduction"]).all()
    assert np.isnan(random_control_difference(frame, n_boot=50)["difference"])
    # The same curves with a supervisor clearly better are normalised everywhere.
    clear = frame.assign(supervisor_cost=5.0)
    assert np.isfinite(random_control_difference(clear, n_boot=50)["difference"])
    assert learning_curves(clear)["performance_mean"].notna().all()


def test_a_trial_that_needs_no_labels_is_counted_and_kept_in_every_average():
    """Seed 2's D0 policy already succeeds (cost 0, the stop rule): its runs end at
    iteration 0 and are carried forward at 0 labels and cost 0, so DAgger's mean final cost
    is (2 + 0 + 0) / 3 and its mean labels (20 + 20 + 0) / 3."""
    frame = pd.DataFrame(
        runs("dagger", 0, [10, 5, 2], ended_by="iterations")
        + runs("dagger", 1, [10, 3, 0], ended_by="iterations")
        + runs("dagger", 2, [0], ended_by="stop_cost")
        + runs("shiv", 0, [10, 6, 4], ended_by="iterations")
        + runs("shiv", 1, [10, 2, 1], ended_by="iterations")
        + runs("shiv", 2, [0], ended_by="stop_cost")
    )
    assert runs_without_labels(frame).to_dict() == {"dagger": 1, "shiv": 1}
    curves = learning_curves(frame)
    last = curves[curves["iteration"] == 2].set_index("method")
    assert last.loc["dagger", "n_runs"] == 3
    assert last.loc["dagger", "cost_mean"] == pytest.approx(2 / 3)
    assert last.loc["dagger", "states_labeled_mean"] == pytest.approx(40 / 3)
    assert (curves["n_runs_without_labels"] == 1).all()


def test_grasping_reports_success_and_knocked_off_beside_the_cost(tmp_path):
    """Final success rate and knocked-off count per method, mean over trials, with the
    trial that needs no labels counted at its iteration-0 values (success 1, 0 knocked)."""
    from shiv.experiments.artifacts.learning_curve import LEARNING_CURVE
    from shiv.experiments.artifacts.outcomes import task_quantities, task_rows, task_sentence
    from shiv.experiments.registry import BY_NAME

    def grasp(method, seed, evals, success, knocked, ended_by="iterations"):
        return runs(
            method,
            seed,
            evals,
            evals,
            sup=0.0,
            sup_eval=0.0,
            ended_by=ended_by,
            eval_success_rate=success,
            eval_knocked=knocked,
        )

    frame = pd.DataFrame(
        grasp("dagger", 0, [10, 4], [0.0, 0.5], [2.0, 1.0])
        + grasp("dagger", 1, [10, 2], [0.0, 1.0], [3.0, 0.0])
        + grasp("dagger", 2, [0], [1.0], [0.0], ended_by="stop_cost")
        + grasp("shiv", 0, [10, 6], [0.0, 0.25], [2.0, 2.0])
        + grasp("shiv", 1, [10, 2], [0.0, 0.75], [3.0, 1.0])
        + grasp("shiv", 2, [0], [1.0], [0.0], ended_by="stop_cost")
    )
    entry = BY_NAME["fig4_grasping"]
    rows = {r["quantity"]: r for r in task_rows(entry, frame)}
    assert rows["grasping_trials_without_labels"]["ours"] == 1
    assert rows["grasping_final_success_rate_dagger"]["ours"] == pytest.approx(2.5 / 3)
    assert rows["grasping_final_success_rate_shiv"]["ours"] == pytest.approx(2.0 / 3)
    assert rows["grasping_final_knocked_shiv"]["ours"] == pytest.approx(1.0)
    assert np.isnan(rows["grasping_final_success_rate_random"]["ours"])  # no random runs
    names = [q.name for q in LEARNING_CURVE.quantities(entry)]
    assert names[: len(LEARNING_CURVE.headline_quantities(entry))][0] == "grasping_query_reduction"
    n_head = len(LEARNING_CURVE.headline_quantities(entry))
    assert [r["quantity"] for r in task_rows(entry, frame)] == names[n_head : n_head + 7]
    text = task_sentence(entry, pd.DataFrame(list(rows.values())), frame)
    assert "success rate 83.3 %" in text and "1 of 3 trials need no labels" in text
    assert "never left out of an average" in text
    # Without evaluation columns the task is not measured, and the report says so.
    bare = frame.drop(columns=["eval_success_rate", "eval_knocked"])
    bare_rows = pd.DataFrame(task_rows(entry, bare))
    assert bare_rows["ours"].iloc[1:].isna().all()
    assert "not measured" in task_sentence(entry, bare_rows, bare)
    # The other domains have no task rows.
    assert task_quantities(BY_NAME["fig5_needle"]) == []


def test_table1_flag_share_of_the_first_roll_out_and_its_regimes():
    """query_rate at iteration 0 per sigma, in percent; the plateau is the sigmas within 2
    points of the largest sigma's share, reached without a break."""
    from shiv.experiments.artifacts.sigma_table import flag_regimes, regime_sentence, summarise

    shares = {1: 0.99, 5: 0.95, 10: 0.85, 50: 0.70, 150: 0.63, 200: 0.625, 350: 0.62}
    rows = []
    for sigma, share in shares.items():
        for seed in (0, 1):
            for k in (0, 1):
                rows.append(
                    {
                        "method.sigma": float(sigma),
                        "method": "shiv",
                        "seed": seed,
                        "iteration": k,
                        "states_labeled": 10 * k,
                        "cost": 5.0 - k,
                        "supervisor_cost": 0.0,
                        "query_rate": share + (0.01 if seed else -0.01) if k == 0 else 0.1,
                    }
                )
    summary = summarise(pd.DataFrame(rows), {1.0: (1.0, 10), 150.0: (1.0, 5), 350.0: (0.5, 1)})
    by = summary.set_index("sigma")
    assert by.loc[10.0, "first_flag_share_mean"] == pytest.approx(85.0)
    assert by.loc[10.0, "first_flag_share_se"] == pytest.approx(1.0)
    everything, between, plateau = flag_regimes(summary)
    assert plateau == [150.0, 200.0, 350.0]
    assert everything == [1.0] and between == [5.0, 10.0, 50.0]  # 5: 95 % < 98 %
    text = regime_sentence(summary, {1.0: (1.0, 10), 150.0: (1.0, 5), 350.0: (0.5, 1)})
    assert "From sigma 150 on" in text
    assert "nearly every state (at least 98 %): 1;" in text
    assert "changes the flags: none; on the plateau: 150, 350." in text


def test_runs_evaluated_only_at_their_ends_still_use_the_evaluation_columns():
    """eval_iterations=ends: iteration 0 (C_base) and the last are evaluated, the others NaN
    by design; the measures still use the evaluation, where it is (Table I reads only those)."""
    nan = float("nan")
    rows = runs("shiv", 0, [10, 10, 10], [8, nan, 2], sup=10, sup_eval=2.0) + runs(
        "shiv", 1, [10, 10, 10], [6, nan, 2], sup=10, sup_eval=2.0
    )
    frame = pd.DataFrame(rows).assign(eval_iterations="ends")
    assert has_evaluation(frame)
    assert normalisation_constants(frame) == (7.0, 2.0)
    curves = learning_curves(frame).set_index("iteration")
    assert curves.loc[2, "performance_mean"] == pytest.approx(1.0)
    assert np.isnan(curves.loc[1, "performance_mean"])
    # A NaN that no setting explains (a run that evaluated all its iterations, or iteration
    # 0) is not taken for one: the roll-out's costs are used, as before.
    assert not has_evaluation(frame.assign(eval_iterations="all"))
    first = frame.copy()
    first.loc[first["iteration"] == 0, "eval_cost"] = nan
    assert not has_evaluation(first)
