"""The claims, their confirmation on fresh seeds and the words of every verdict: what
``claims.csv`` lists, what :func:`confirmation_plan` asks to run, how a fresh comparison is
computed from runs, and the rule by which a claim held. Synthetic frames and runs: fast."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from synthetic_runs import learning_runs, write_run
from test_findings import ablation_frame, summary_frame

from shiv.experiments.io import load_results
from shiv.experiments.measures import NO_INTERVAL
from shiv.experiments.numbers import comparison_words, no_difference
from shiv.experiments.report.claims import (
    CONFIRMATION_COLUMNS,
    CONFIRMATION_SEEDS,
    NOTHING_TO_CHECK,
    claims,
    confirmation_plan,
    confirmation_results,
    held,
    held_on_fresh_seeds,
    plan_runs,
    read_claims,
    statement,
    write_claims,
    write_confirmation,
)
from shiv.experiments.report.document import write_report

# --- the words of every case --------------------------------------------------------------


def test_the_words_of_each_verdict():
    assert comparison_words(0.01, 0.2, "SHIV") == "SHIV beats random"
    assert comparison_words(-0.2, -0.01, "SHIV") == "random beats SHIV"
    assert comparison_words(-0.05, 0.12, "SHIV") == "no difference larger than +0.120 either way"
    assert comparison_words(-0.3, 0.12, "SHIV") == "no difference larger than +0.300 either way"
    assert comparison_words(float("nan"), 0.1, "SHIV") == NO_INTERVAL
    assert no_difference(-4.0, 2.5, "percentage points") == (
        "no difference larger than +4.0 points either way"
    )
    assert statement("beats", "One-class SVM", 0.01, 0.2, "at 40 %") == (
        "One-class SVM beats random at 40 %"
    )
    assert statement("worse", "SHIV", -0.2, -0.01) == "random beats SHIV"
    assert statement("no difference", "SHIV", -0.05, 0.12) == (
        "no difference larger than +0.120 either way"
    )
    assert statement("not measured", "SHIV", float("nan"), float("nan")) == "not measured"


# --- the claims ---------------------------------------------------------------------------


@pytest.fixture
def found() -> pd.DataFrame:
    return claims(summary_frame(), ablation_frame())


def test_claims_are_shiv_at_its_own_budget_everywhere_and_every_family_wise_verdict(found):
    assert list(found["claim"]) == [
        "driving_shiv_minus_random",
        "grasping_shiv_minus_random",
        "needle_shiv_minus_random",
        "needle_budget_5_shiv_code_b_minus_random",
        "ablation_needle_carve_out_code_b_shiv_minus_random",
    ]
    by = found.set_index("claim")
    own = by.loc["needle_shiv_minus_random"]
    assert own["verdict"] == "no difference" and own["largest_open"] == pytest.approx(0.04)
    assert own["statement"] == "no difference larger than +0.040 either way"
    assert own["kind"] == "own_budget" and own["artifact"] == "fig5_needle"
    budget = by.loc["needle_budget_5_shiv_code_b_minus_random"]
    assert (budget["verdict"], budget["selector"], budget["budget"]) == (
        "beats",
        "shiv_code_b",
        0.05,
    )
    assert (budget["ci_low"], budget["family_ci_low"]) == (0.081, 0.05)  # both intervals
    assert math.isnan(budget["largest_open"])
    ablation = by.loc["ablation_needle_carve_out_code_b_shiv_minus_random"]
    assert ablation["ablation"] == "needle_carve_out_code_b" and ablation["verdict"] == "beats"
    # the committee's interval alone excludes zero, its family's does not: no claim
    assert not found["claim"].str.contains("qbc").any()
    assert set(found["held"]) == {"not run"}


def test_without_a_family_wise_interval_shiv_at_its_own_budget_is_still_a_row(found):
    bare = claims(summary_frame(families=False))
    assert list(bare["claim"]) == [
        f"{d}_shiv_minus_random" for d in ("driving", "grasping", "needle")
    ]
    assert set(bare["verdict"]) == {"not measured"}
    assert set(bare["held"]) == {NOTHING_TO_CHECK}


def test_the_plan_runs_each_claim_and_shiv_at_its_own_budget_on_fresh_seeds(found):
    plan = confirmation_plan(found)
    assert [p["claim"] for p in plan] == list(found["claim"])  # every claim here is checked
    by = {p["claim"]: p for p in plan}
    budget = by["needle_budget_5_shiv_code_b_minus_random"]
    assert budget["artifact"] == "budget_needle" and budget["n_seeds"] == 20
    assert budget["runs"] == [
        {"method": "shiv_code_b", "overrides": ["method.budget=0.05"], "matched_to": None},
        {"method": "random", "overrides": ["method.budget=0.05"], "matched_to": None},
    ]
    assert budget["seeds"] is None  # which fresh seeds: the caller's choice
    assert "20 fresh starts" in budget["why"]
    own = by["grasping_shiv_minus_random"]
    assert own["artifact"] == "fig4_grasping" and own["n_seeds"] == CONFIRMATION_SEEDS["grasping"]
    assert own["runs"][1] == {"method": "random", "overrides": [], "matched_to": "shiv"}
    assert "checked whatever its verdict" in own["why"]
    ablation = by["ablation_needle_carve_out_code_b_shiv_minus_random"]
    assert ablation["runs"][0]["overrides"] == ["method.carve_out=last_state"]
    assert ablation["runs"][1]["overrides"] == []  # SHIV's own overrides are not the control's
    # the caller's fresh seeds
    chosen = confirmation_plan(found, seeds={"needle": range(6000, 6016)})
    needle = next(p for p in chosen if p["claim"] == "needle_shiv_minus_random")
    assert needle["n_seeds"] == 16 and needle["seeds"] == list(range(6000, 6016))
    assert needle["why"].startswith("16 fresh starts (the caller's choice; the study's")
    # only decisive claims besides SHIV's own budget
    assert len(confirmation_plan(claims(summary_frame(families=False)))) == 3


def test_the_plan_from_claims_csv_is_the_plan_from_the_frame(tmp_path, found):
    write_claims(found, tmp_path)
    assert str(confirmation_plan(read_claims(tmp_path))) == str(
        confirmation_plan(found)
    )  # NaN budgets


def test_the_plan_says_what_the_size_buys_and_shares_random_runs():
    summary = summary_frame()
    at = summary["quantity"] == "needle_budget_5_shiv_minus_random"
    summary.loc[at, ["family_ci_low", "family_ci_high"]] = (0.004, 0.016)
    found = claims(summary, ablation_frame())
    found["n_seeds"], found["family_critical"] = 20, 3.0
    plan = {p["claim"]: p for p in confirmation_plan(found)}
    why = plan["needle_budget_5_shiv_minus_random"]["why"]
    # se = 0.012 / 6 = 0.002, so 0.01 is 5 se: a fresh interval excludes zero ~ surely
    assert "were the study's estimate (+0.010) the true difference" in why and "100 %" in why
    runs = plan_runs(list(plan.values()))
    random_5 = [r for r in runs if r["method"] == "random" and r["overrides"]]
    assert len(random_5) == 1 and len(random_5[0]["claims"]) == 2  # one random at 5 % for both
    matched = [r for r in runs if r["matched_to"] == "shiv"]
    assert len(matched) == 4  # one matched control per own-budget or ablation claim


# --- held or not ----------------------------------------------------------------------------


def fresh(estimate: float, low: float, high: float, n: int = 20) -> pd.Series:
    return pd.Series({"estimate": estimate, "ci_low": low, "ci_high": high, "n_seeds": n})


@pytest.mark.parametrize(
    ("verdict", "bound", "fresh_values", "expected"),
    [
        ("beats", float("nan"), (0.21, 0.17, 0.25), "held"),
        ("beats", float("nan"), (-0.013, -0.038, 0.009), "not held"),
        ("beats", float("nan"), (0.02, -0.01, 0.05), "not held"),  # same sign, no longer clear
        ("worse", float("nan"), (-0.1, -0.2, -0.01), "held"),
        ("worse", float("nan"), (-0.1, -0.2, 0.01), "not held"),
        ("no difference", 0.04, (0.01, -0.02, 0.05), "held"),
        ("no difference", 0.04, (-0.029, -0.068, 0.003), "held"),
        ("no difference", 0.02, (-0.029, -0.068, 0.003), "not held"),  # estimate beyond +-B
        ("no difference", 0.04, (0.05, 0.01, 0.09), "not held"),  # a difference on fresh seeds
        ("beats", float("nan"), (float("nan"),) * 3, "not measured on fresh seeds"),
        ("not measured", float("nan"), (0.1, 0.0, 0.2), NOTHING_TO_CHECK),
    ],
)
def test_the_rule_by_which_a_claim_held(verdict, bound, fresh_values, expected):
    claim = pd.Series({"verdict": verdict, "largest_open": bound})
    assert held(claim, fresh(*fresh_values)) == expected
    if verdict != "not measured":
        assert held(claim, None) == "not run"


def test_held_on_fresh_seeds_fills_each_claim_and_leaves_the_unchecked_not_run(found):
    results = pd.DataFrame(
        [
            {"claim": "needle_shiv_minus_random", "estimate": 0.01, "ci_low": -0.02},
            {"claim": "needle_budget_5_shiv_code_b_minus_random", "estimate": -0.01},
        ]
    ).assign(ci_high=[0.03, 0.02], n_seeds=[20, 20], boot_defined=1.0)
    results.loc[1, "ci_low"] = -0.04
    out = held_on_fresh_seeds(found, results).set_index("claim")
    assert out.loc["needle_shiv_minus_random", "held"] == "held"
    assert out.loc["needle_shiv_minus_random", "fresh_statement"] == (
        "held: +0.010 [-0.020, +0.030] on 20 fresh seeds"
    )
    assert out.loc["needle_budget_5_shiv_code_b_minus_random", "held"] == "not held"
    assert out.loc["driving_shiv_minus_random", "held"] == "not run"
    assert held_on_fresh_seeds(found, None)["held"].eq("not run").all()


# --- fresh comparisons from runs, and the report that says whether each held ----------------


def budget_runs(root: Path, gain: dict[str, float], seeds: range) -> None:
    """Random and the selectors of ``gain`` at 5 %: a selector's cost is random's less its
    gain (plus noise) at every online iteration."""
    rng = np.random.default_rng(0)
    for method, extra in {"random": 0.0, **gain}.items():
        for s in seeds:
            rows = [
                {
                    "method": method,
                    "budget": 0.05,
                    "seed": s,
                    "iteration": k,
                    "states_labeled": 5 * k,
                    "cost": 10.0 - 2 * k - (extra + rng.normal(0, 0.2) if k else 0.0),
                    "supervisor_cost": 0.0,
                }
                for k in range(3)
            ]
            write_run(root / method / "budget0.05" / f"seed{s}", rows)


def test_fresh_comparisons_are_computed_from_the_runs_and_the_report_says_what_held(
    tmp_path, found
):
    plan = confirmation_plan(found, seeds={"needle": range(6000, 6008)})
    budget_runs(tmp_path / "budget", {"shiv_code_b": 1.5, "novelty": 0.0}, range(6000, 6008))
    learning_runs(tmp_path / "own", "needle", seeds=6)
    runs = {
        "needle_budget_5_shiv_code_b_minus_random": tmp_path / "budget",  # a folder of runs
        "needle_shiv_minus_random": load_results(tmp_path / "own"),  # or a frame
    }
    results = confirmation_results(plan, runs, n_boot=200)
    assert list(results.columns) == CONFIRMATION_COLUMNS
    by = results.set_index("claim")
    code_b = by.loc["needle_budget_5_shiv_code_b_minus_random"]
    # span 10, a gain of 1.5 at both online iterations: +0.15
    assert code_b["estimate"] == pytest.approx(0.15, abs=0.02) and code_b["ci_low"] > 0
    assert code_b["n_seeds"] == 8
    own = by.loc["needle_shiv_minus_random"]
    assert own["estimate"] > 0 and own["n_seeds"] == 6
    again = confirmation_results(plan, runs, n_boot=200)
    pd.testing.assert_frame_equal(results, again)  # its own generator per claim
    # the report reads confirmation.csv and says, per claim, whether it held
    write_confirmation(results, tmp_path)
    summary = summary_frame()
    text = write_report(tmp_path, summary, {}, "paper", ablation_frame()).read_text()
    written = pd.read_csv(tmp_path / "claims.csv").set_index("claim")
    assert written.loc["needle_budget_5_shiv_code_b_minus_random", "held"] == "held"
    # SHIV beat random by +0.22 on the fresh seeds, where the claim was "no difference larger
    # than +0.040": it did not hold
    assert written.loc["needle_shiv_minus_random", "held"] == "not held"
    assert written.loc["driving_shiv_minus_random", "held"] == "not run"
    assert "| held: +0.15" in text and "on 8 fresh seeds |" in text
    assert "Here 2 of the 5 claims were checked on fresh seeds; 1 held." in text
