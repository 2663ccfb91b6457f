"""``summary.csv``, ``REPORT.md``, the artifacts' files and the ablation table, built from
synthetic runs of every sweep (:mod:`synthetic_runs`) in well under a second."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from synthetic_runs import (
    ablation_runs,
    budget_runs,
    fig6_runs,
    learning_runs,
    table1_runs,
)
from test_sigma_procedure import write_procedure_runs

from shiv.app.query_selection import BUDGETS
from shiv.experiments.artifacts import aggregate
from shiv.experiments.measures import bootstrap_mean
from shiv.experiments.registry import NAMES
from shiv.experiments.report.ablations import COLUMNS as COLUMNS_ABLATIONS
from shiv.experiments.report.ablations import (
    ablation_table,
    eps_sentence,
    with_families,
    write_ablation_table,
)
from shiv.experiments.report.ablations import to_markdown as ablation_markdown
from shiv.experiments.report.document import write_report
from shiv.experiments.report.families import comparison_families
from shiv.experiments.report.summary import COLUMNS, build_summary

FIG6 = ("confidence", "mmd", "qbc", "novelty", "shiv", "ensemble", "safedagger", "knn")
BUDGET_SELECTORS = ("novelty", "shiv", "shiv_code_b", "qbc", "confidence", "ensemble")
BUDGET_SELECTORS += ("safedagger", "knn")
QUANTITIES = (
    [
        q
        for d in ("driving", "grasping", "needle")
        for q in (
            f"{d}_query_reduction",
            f"{d}_headline_level",
            f"{d}_at_0.95_query_reduction",
            f"{d}_at_0.9_query_reduction",
            f"{d}_at_0.8_query_reduction",
            f"{d}_shiv_minus_random",
            *(
                [
                    f"{d}_trials_without_labels",
                    *(f"{d}_final_success_rate_{m}" for m in ("dagger", "shiv", "random")),
                    *(f"{d}_final_knocked_{m}" for m in ("dagger", "shiv", "random")),
                ]
                if d == "grasping"
                else []
            ),
            f"{d}_audit_risky_rate",
            *(f"{d}_audit_enrichment_{r}" for r in ("outside_g_s", "inside_g_r", "both")),
        )
    ]
    + [
        f"fig6_{m}_{s}"
        for m in ("miss_rate", "query_rate", "random_miss_rate", "beats_random")
        for s in FIG6
    ]
    + [f"fig6_miss_auc_{s}" for s in (*FIG6, "random")]
    + [f"fig6_equal_budget_{b}_{s}" for b in (5, 10, 20) for s in (*FIG6, "random")]
    + [
        f"table1_{m}_sigma_{s}"
        for m in ("performance", "labels", "first_flag_share")
        for s in (1, 5, 10, 25, 50, 150, 200, 250, 350)
    ]
    + [
        f"{d}_{k}_procedure"
        for d in ("driving", "grasping", "needle")
        for k in ("sigma", "sigma_r")
    ]
    + [
        f"{d}_budget_{b}_{s}_minus_random"
        for d in ("driving", "grasping", "needle")
        for b in (5, 15, 40)
        for s in BUDGET_SELECTORS
        if d == "driving" or s != "confidence"
    ]
    + [f"driving_centre_budget_{b}_{s}_minus_random" for b in (15, 40) for s in ("novelty", "shiv")]
)


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """Sweep directories of all five artifacts with fake runs, aggregated into ``out``
    (once per module: aggregation bootstraps every curve; tests only read it, or rewrite
    the report, which is deterministic)."""
    tmp_path = tmp_path_factory.mktemp("synthetic")
    sweeps = {name: tmp_path / "sweeps" / name for name in NAMES}
    learning_runs(sweeps["fig3_driving"], "driving")
    learning_runs(sweeps["fig4_grasping"], "grasping")
    learning_runs(sweeps["fig5_needle"], "needle")
    fig6_runs(sweeps["fig6_query_selection"])
    table1_runs(sweeps["table1_sigma_sensitivity"])
    write_procedure_runs(sweeps["sigma_procedure"])
    for domain in ("driving", "grasping", "needle"):
        budget_runs(sweeps[f"budget_{domain}"], domain)
    budget_runs(sweeps["budget_driving_centre"], "driving")
    out = tmp_path / "out"
    for name, directory in sweeps.items():
        aggregate(name, directory, out)
    return out, sweeps


def test_summary_has_every_quantity_with_the_paper_value(synthetic):
    out, sweeps = synthetic
    summary = build_summary(out, sweeps, "quick")
    assert list(summary.columns) == COLUMNS
    assert list(summary["quantity"]) == QUANTITIES
    assert (summary["scale"] == "quick").all()
    paper = summary.set_index("quantity")["paper"]
    assert paper["driving_query_reduction"] == 0.71
    assert paper["fig6_miss_rate_shiv"] == 15
    assert paper["table1_labels_sigma_350"] == 521
    assert paper["grasping_sigma_r_procedure"] == 5.0
    assert math.isnan(paper["fig6_query_rate_shiv"])
    levels = summary["quantity"].str.endswith(
        ("_headline_level", "_trials_without_labels", "_procedure")
    )
    # A level and a bandwidth are chosen, a count counted: none has an interval.
    assert summary.loc[levels, "ci_low"].isna().all()
    measured = summary[~levels].dropna(subset=["ours", "ci_low", "ci_high"])
    assert len(measured) == (~levels).sum()
    assert (measured["ci_low"] <= measured["ours"] + 1e-9).all()
    assert (measured["ours"] <= measured["ci_high"] + 1e-9).all()
    ours = summary.set_index("quantity")["ours"]
    assert ours["fig6_miss_rate_shiv"] == pytest.approx(14 + 1.5)
    assert ours["needle_audit_risky_rate"] == pytest.approx(0.15)
    assert ours["needle_audit_enrichment_outside_g_s"] == pytest.approx(3.0)
    assert ours["needle_audit_enrichment_inside_g_r"] == pytest.approx(0.5)
    assert ours["needle_audit_enrichment_both"] == pytest.approx(1.0)
    units = summary.set_index("quantity")["unit"]
    assert units["driving_audit_enrichment_outside_g_s"] == "enrichment"
    assert ours["needle_query_reduction"] > 0.5


def test_summary_and_report_are_reproducible_and_honest_about_missing_sweeps(synthetic):
    out, sweeps = synthetic
    first = build_summary(out, sweeps, "quick")
    pd.testing.assert_frame_equal(first, build_summary(out, sweeps, "quick"))
    partial = {"fig5_needle": sweeps["fig5_needle"]}
    summary = build_summary(out, partial, "paper")
    assert summary.loc[summary["artifact"] != "fig5_needle", "ours"].isna().all()
    assert summary.loc[summary["artifact"] == "fig5_needle", "ours"].notna().all()
    assert (summary["scale"] == "paper").all()


def test_report_embeds_figures_and_compares_every_artifact(synthetic):
    out, sweeps = synthetic
    summary = build_summary(out, sweeps, "quick")
    text = write_report(out, summary, sweeps, "quick").read_text()
    for png in ("fig3_driving", "fig4_grasping", "fig5_needle", "fig6_query_selection"):
        assert f"]({png}.png)" in text
    for domain in ("driving", "grasping", "needle"):
        assert f"](budget_{domain}.png)" in text
        assert f"## Equal-budget learning curves: {domain}" in text
    assert text.index("## Table I") < text.index("## Equal-budget learning curves: driving")
    # three seeds per budget: no family-wise interval, so no claim at equal budgets
    assert "Beating random on its own interval alone:" in text
    assert "Without a family-wise interval no claim is made." in text
    assert "](fig6_query_selection_curves.png)" in text
    assert "Family-wise verdicts." in text and "driving, equal budgets: 24 comparisons" in text
    assert "Claims and their confirmation." in text
    assert (out / "claims.csv").is_file()
    assert "| sigma |" in text
    assert "scale=quick" in text
    assert "within our 95 % interval" in text or "outside our 95 % interval" in text
    assert "of 5 paper miss rates" in text
    assert "of 6 paper performances" in text
    assert "27225-dimensional HOG" not in text  # fig3's runs are the fake needle-sized ones
    assert "16-dimensional HOG" in text
    assert "nan" not in text.lower().replace("n/a", "")
    assert write_report(out, summary, sweeps, "quick").read_text() == text


def test_fig6_csv_has_the_random_control_and_the_flag_split(synthetic):
    out, _ = synthetic
    fig6 = pd.read_csv(out / "fig6_query_selection.csv").set_index("selector")
    shiv = fig6.loc["shiv"]
    assert shiv["random_miss_rate_mean"] == pytest.approx(100 - shiv["query_rate_mean"])
    assert shiv["beats_random_mean"] == pytest.approx(30.0)
    assert shiv["beats_random_ci_low"] <= 30.0 <= shiv["beats_random_ci_high"]
    flags = shiv[["flag_outside_g_s_mean", "flag_inside_g_r_mean", "flag_both_mean"]]
    assert flags.sum() == pytest.approx(shiv["query_rate_mean"])
    assert fig6.loc["qbc", "beats_random_mean"] == pytest.approx(0.0)


def test_fig6_curves_give_every_selector_and_random_at_every_budget(synthetic):
    out, sweeps = synthetic
    curves = pd.read_csv(out / "fig6_query_selection_curves.csv")
    assert (out / "fig6_query_selection_curves.png").is_file()
    assert list(dict.fromkeys(curves["selector"])) == [*FIG6, "random"]
    by = curves.set_index(["selector", "budget"])
    assert by.loc[("shiv", 10), "miss_mean"] == pytest.approx(100 - 10 - 30 + 1.5)
    assert by.loc[("qbc", 100), "miss_mean"] == 0.0
    assert by.loc[("shiv", 10), "n_trials"] == 4
    np.testing.assert_allclose(by.loc["random", "miss_mean"], [100.0 - b for b in BUDGETS])
    ours = build_summary(out, sweeps, "quick").set_index("quantity")["ours"]
    shiv = np.mean(
        [[max(0.0, 70.0 - b + s) if b < 100 else 0.0 for b in BUDGETS] for s in range(4)]
    )
    assert ours["fig6_miss_auc_shiv"] == pytest.approx(shiv)
    assert ours["fig6_miss_auc_random"] == pytest.approx(100 - np.mean(BUDGETS))
    assert ours["fig6_equal_budget_20_knn"] == pytest.approx(100 - 20 + 1.5)
    assert ours["fig6_equal_budget_5_random"] == 95.0


def test_learning_curves_draw_the_random_control_and_the_reduction_curve(synthetic):
    out, _ = synthetic
    curves = pd.read_csv(out / "fig4_grasping.csv")
    assert set(curves["method"]) == {"dagger", "shiv", "random"}
    assert (out / "fig4_grasping_reduction_curve.png").is_file()
    curve = pd.read_csv(out / "fig4_grasping_reduction_curve.csv")
    assert curve["threshold"].is_monotonic_increasing and len(curve) >= 10
    reduction = pd.read_csv(out / "fig4_grasping_reduction.csv")
    assert list(reduction["kind"]) == ["headline", "threshold", "threshold", "threshold"]
    assert list(reduction["threshold"][1:]) == [0.95, 0.9, 0.8]
    random = pd.read_csv(out / "fig4_grasping_random.csv").iloc[0]
    assert random["difference"] > 0 and random["ci_low"] > 0


def test_ablation_table_reuses_the_methods_it_does_not_rerun(synthetic, tmp_path):
    out, sweeps = synthetic
    ablation_dir = tmp_path / "ablations" / "grasping_eps_code_a"
    ablation_runs(ablation_dir)
    table = ablation_table(sweeps, {"grasping_eps_code_a": ablation_dir})
    pd.testing.assert_frame_equal(
        table, ablation_table(sweeps, {"grasping_eps_code_a": ablation_dir})
    )
    assert list(table["variant"]) == ["default", "ablation"]
    default, ablation = table.iloc[0], table.iloc[1]
    assert default["labels_dagger"] == ablation["labels_dagger"]  # DAgger reused
    assert ablation["labels_shiv"] < default["labels_shiv"]
    assert ablation["reduction"] > default["reduction"]
    assert ablation["d_r_fraction"] == 0.0
    md = ablation_markdown(table)
    assert "grasping_eps_code_a" in md and "`method.eps=0.45`" in md
    assert "authors' code (A)" in eps_sentence(table, "fig4_grasping")
    assert eps_sentence(table, "fig3_driving") == ""
    summary = build_summary(out, sweeps, "quick")
    text = write_report(out, summary, sweeps, "quick", table).read_text()
    assert "## Ablations" in text and "Eps, the text against the code" in text
    assert "SHIV beats random" in text
    assert "One-class SVM beats random" in text
    assert "_reduction_curve.png)" in text


def test_every_ablation_row_is_compared_with_its_own_matched_random_control(synthetic, tmp_path):
    out, sweeps = synthetic
    dirs = {}
    for name, control in (
        ("grasping_eps_code_a", "worse"),
        ("grasping_eps_quantile_0.9", "better"),
        ("grasping_carve_out_code_b", None),
    ):
        dirs[name] = tmp_path / "ablations" / name
        ablation_runs(dirs[name], control=control)
    dirs["table1_sigma_r_equals_sigma"] = tmp_path / "ablations" / "table1"
    table1_runs(dirs["table1_sigma_r_equals_sigma"])
    table = ablation_table(sweeps, dirs)
    assert set(COLUMNS_ABLATIONS) <= set(table.columns)
    rows = table.set_index(["ablation", "variant"])
    # the default's control is the main sweep's, on the same seeds: the artifact's numbers
    main = pd.read_csv(out / "fig4_grasping_random.csv").iloc[0]
    default = rows.loc[("grasping_eps_code_a", "default")]
    assert default["shiv_minus_random"] == pytest.approx(main["difference"])
    assert default["random_ci_low"] == pytest.approx(main["ci_low"])
    assert default["random_verdict"] == "SHIV beats random"
    # the ablation's is its own (never the main sweep's, matched to another SHIV)
    worse = rows.loc[("grasping_eps_code_a", "ablation")]
    assert worse["shiv_minus_random"] == pytest.approx(1.5 / (10.0 + 0.15 - 1.15))
    assert worse["random_ci_low"] > 0 and worse["random_verdict"] == "SHIV beats random"
    better = rows.loc[("grasping_eps_quantile_0.9", "ablation")]
    assert better["random_ci_high"] < 0 and better["random_verdict"] == "random beats SHIV"
    missing = rows.loc[("grasping_carve_out_code_b", "ablation")]
    assert math.isnan(missing["shiv_minus_random"]) and missing["random_verdict"] == "not run"
    sigma = rows.loc[("table1_sigma_r_equals_sigma", "ablation")]
    assert sigma["random_verdict"].startswith("none: ")
    md = ablation_markdown(table)
    assert "| SHIV − random (matched) |" in md
    assert "No random control is run" not in md
    line = next(x for x in md.splitlines() if x.startswith("| grasping_eps_code_a |"))
    assert line.endswith(": SHIV beats random |") and line.count("|") == md.splitlines()[0].count(
        "|"
    )
    assert "→ not run |" in next(x for x in md.splitlines() if "grasping_carve_out_code_b" in x)
    assert "| none: " in next(x for x in md.splitlines() if "table1_sigma_r" in x)
    written = tmp_path / "ablations.csv"
    write_ablation_table(table, written)
    # written with the family-wise intervals, from the per-seed differences beside it
    per_seed = pd.read_csv(tmp_path / "ablations_per_seed.csv")
    readings = per_seed[per_seed["variant"] == "ablation"]
    assert set(readings["ablation"]) == {"grasping_eps_code_a", "grasping_eps_quantile_0.9"}
    again = pd.read_csv(written)
    fw = again.set_index(["ablation", "variant"]).loc[("grasping_eps_code_a", "ablation")]
    assert fw["random_family"] == "grasping_matched_control" and fw["random_family_size"] == 2
    assert fw["random_family_verdict"] == "SHIV beats random"
    assert ablation_markdown(again) == ablation_markdown(
        with_families(table, comparison_families(tmp_path))
    )
    line = next(x for x in ablation_markdown(again).splitlines() if "grasping_eps_code_a |" in x)
    assert "; family-wise [+0.167, +0.167]: SHIV beats random |" in line


def test_bootstrap_mean_is_seeded_and_needs_two_values():
    values = np.arange(10.0)
    rng = np.random.default_rng
    assert bootstrap_mean(values, rng(3)) == bootstrap_mean(values, rng(3))
    low, high = bootstrap_mean(values, rng(3))
    assert low < values.mean() < high
    assert all(math.isnan(v) for v in bootstrap_mean([1.0, float("nan")], rng(3)))


# --- the real pipeline --------------------------------------------------------------------
