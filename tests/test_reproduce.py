"""``reproduce``: sweep plans, summary.csv, REPORT.md, and that an interrupted run resumes.

The planning, summary and report tests use synthetic results and take well under a second.
``test_killed_reproduction_resumes_without_recomputing`` drives the real pipeline on the
smallest sweep (needle, quick, one seed: two runs, one at a time), kills it and everything it
started with SIGKILL after the first run, resumes it, and checks that the finished run was not
redone and that every artifact equals, byte for byte, that of an uninterrupted run. The slow
variant does the same to a parallel sweep of four runs.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_sigma_procedure import write_procedure_runs

from shiv.app.query_selection import BUDGETS, budget_column
from shiv.app.run_identity import MANIFEST_FILE, write_manifest
from shiv.experiments.artifacts import aggregate
from shiv.experiments.measures import bootstrap_mean
from shiv.experiments.pipeline.driver import main
from shiv.experiments.pipeline.plan import QUICK_SEEDS, plan_all, plan_sweep, progress_dirs
from shiv.experiments.pipeline.stages import CUT
from shiv.experiments.registry import LEARNING_CURVES, NAMES
from shiv.experiments.report.ablations import (
    ABLATIONS,
    BY_NAME,
    ablation_table,
    eps_sentence,
    write_ablation_table,
)
from shiv.experiments.report.ablations import COLUMNS as COLUMNS_ABLATIONS
from shiv.experiments.report.ablations import to_markdown as ablation_markdown
from shiv.experiments.report.document import write_report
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
)
ARTIFACT_FILES = [
    "fig5_needle.csv",
    "fig5_needle.png",
    "fig5_needle_reduction.csv",
    "fig5_needle_reduction_curve.csv",
    "fig5_needle_reduction_curve.png",
    "fig5_needle_random.csv",
    "ablations.csv",
    "summary.csv",
    "REPORT.md",
]


# --- planning -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "paper_runs", "quick_runs"),
    [
        ("fig3_driving", 80, 2 * QUICK_SEEDS),
        ("fig4_grasping", 16, 2 * QUICK_SEEDS),
        ("fig5_needle", 80, 2 * QUICK_SEEDS),
        ("fig6_query_selection", 50, QUICK_SEEDS),
        ("table1_sigma_sensitivity", 360, 9 * QUICK_SEEDS),
        ("sigma_procedure", 3, 3),  # one development trial per domain at every scale
    ],
)
def test_plans_count_the_jobs_of_each_sweep(tmp_path, name, paper_runs, quick_runs):
    paper = plan_sweep(name, "paper", tmp_path, "joblib", None, [])
    quick = plan_sweep(name, "quick", tmp_path, "joblib", None, [])
    assert (paper.n_runs, quick.n_runs) == (paper_runs, quick_runs)
    assert paper.sweep_dir == (tmp_path / "paper" / name).resolve()
    assert quick.sweep_dir == (tmp_path / "quick" / name).resolve()
    assert f"hydra.sweep.dir={quick.sweep_dir}" in quick.overrides
    assert "hydra/launcher=joblib" in quick.overrides
    assert "~hydra.callbacks.aggregate" in quick.overrides
    assert any(o.startswith("hydra.sweep.subdir=") and "seed${seed}" in o for o in quick.overrides)


def test_seed_override_keeps_the_sweeps_first_seed_and_gets_its_own_directory(tmp_path):
    plan = plan_sweep("fig6_query_selection", "quick", tmp_path, "ray", 2, ["a=b"])
    assert "hydra.sweeper.params.seed='range(1000,1002)'" in plan.overrides
    assert plan.sweep_dir.parent.name == "quick-2seeds"
    assert plan.n_runs == 2
    assert plan.overrides[-1] == "a=b"


def test_each_learning_curve_sweep_is_followed_by_its_matched_random_control(tmp_path):
    plans = plan_all(list(NAMES), "quick", tmp_path, "joblib", None, [], ablations=False)
    names = [p.name for p in plans]
    assert names == [
        "fig3_driving",
        "fig3_driving+random",
        "fig4_grasping",
        "fig4_grasping+random",
        "fig5_needle",
        "fig5_needle+random",
        "fig6_query_selection",
        "table1_sigma_sensitivity",
        "sigma_procedure",
        "budget_driving",
        "budget_grasping",
        "budget_needle",
    ]
    for name in LEARNING_CURVES:
        main_plan, random = plans[names.index(name)], plans[names.index(f"{name}+random")]
        assert random.sweep_dir == main_plan.sweep_dir  # lands in random/seed<N> beside them
        assert random.kind == "random" and random.n_runs == QUICK_SEEDS
        assert "hydra.sweeper.params.method='random'" in random.overrides
        assert "method=random" in random.overrides
        assert f"method.match_dir={main_plan.sweep_dir / 'shiv'}" in random.overrides
        assert "hydra.sweeper.params.seed='range(0,3)'" in random.overrides
    dirs = dict(progress_dirs(plans))
    assert dirs[plans[0].sweep_dir] == 3 * QUICK_SEEDS  # DAgger, SHIV and random counted
    assert sum(dirs.values()) == sum(p.n_runs for p in plans)


def test_ablations_run_into_their_own_directories_with_their_overrides(tmp_path):
    quick = plan_all(list(NAMES), "quick", tmp_path, "joblib", None, [])
    ablations = [p for p in quick if p.kind == "ablation"]
    assert [p.name for p in ablations] == [f"ablation:{a.name}" for a in ABLATIONS]
    main_dirs = {p.sweep_dir for p in quick if p.kind == "main"}
    assert not main_dirs & {p.sweep_dir for p in ablations}
    for plan in ablations:
        ablation = BY_NAME[plan.name.removeprefix("ablation:")]
        assert plan.sweep_dir.parent.name == "ablations"
        assert all(o in plan.overrides for o in ablation.overrides)
        assert plan.artifact == ablation.artifact
    by_name = {p.name.removeprefix("ablation:"): p for p in ablations}
    assert "hydra.sweeper.params.method='dagger,shiv'" in (
        by_name["driving_heading_noise_3deg"].overrides
    )
    assert "hydra.sweeper.params.method='shiv'" in by_name["grasping_eps_code_a"].overrides
    table1 = by_name["table1_sigma_r_equals_sigma"]
    assert "method.sigma_r=${method.sigma}" in table1.overrides
    assert table1.n_runs == 9 * QUICK_SEEDS  # quick: the quick seeds, like everything else
    paper = plan_all(["table1_sigma_sensitivity"], "paper", tmp_path, "joblib", None, [])
    (paper_table1,) = [p for p in paper if p.kind == "ablation"]
    assert paper_table1.n_runs == 9 * 10
    assert "hydra.sweeper.params.seed='range(0,10)'" in paper_table1.overrides
    assert paper_table1.sweep_dir.name == "table1_sigma_r_equals_sigma-10seeds"
    only_needle = plan_all(["fig5_needle"], "quick", tmp_path, "joblib", None, [])
    assert {BY_NAME[p.ablation].artifact for p in only_needle[2:]} == {"fig5_needle"}


def test_each_ablation_of_a_learning_curve_is_followed_by_its_own_random_control(tmp_path):
    for scale in ("quick", "paper"):
        plans = plan_all(list(NAMES), scale, tmp_path, "joblib", None, [])
        names = [p.name for p in plans]
        for ablation in ABLATIONS:
            stage = f"ablation:{ablation.name}"
            if ablation.artifact not in LEARNING_CURVES:
                assert f"{stage}+random" not in names  # Table I's row says why it has none
                continue
            own, control = plans[names.index(stage)], plans[names.index(stage) + 1]
            assert control.name == f"{stage}+random" and control.kind == "ablation_random"
            assert control.ablation == ablation.name and control.artifact == ablation.artifact
            assert control.sweep_dir == own.sweep_dir  # lands in random/seed<N> beside them
            assert control.n_runs * len(ablation.methods) == own.n_runs
            assert "method=random" in control.overrides
            assert f"method.match_dir={own.sweep_dir / 'shiv'}" in control.overrides
            seeds = [o for o in own.overrides if o.startswith("hydra.sweeper.params.seed=")]
            assert seeds == [
                o for o in control.overrides if o.startswith("hydra.sweeper.params.seed=")
            ]
            # the domain's overrides go with it, SHIV's own do not
            for override in ablation.overrides:
                assert (override in control.overrides) == (not override.startswith("method."))
    added = [
        p
        for p in plan_all(list(NAMES), "paper", tmp_path, "joblib", None, [])
        if p.kind == "ablation_random"
    ]
    assert sum(p.n_runs for p in added) == 242  # the paper-scale cost of the controls


def test_bad_arguments_fail_with_a_message(capsys):
    assert main(["--scale", "quick", "--only", "fig9"]) == 2
    assert "fig9" in capsys.readouterr().err
    assert main(["--scale", "quick", "--seeds", "0"]) == 2
    with pytest.raises(SystemExit):
        main(["--scale", "huge"])


# --- summary and report on synthetic results --------------------------------------------


def write_run(directory: Path, rows: list[dict], ended_by: str = "iterations") -> None:
    """A finished run: its results.csv and the manifest a real run writes last."""
    directory.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(directory / "results.csv", index=False)
    write_manifest(directory, "synthetic", len(rows), ended_by)


def audit_columns(seed: int, k: int) -> dict[str, float]:
    """SHIV's audit of iteration ``k``: a base rate of 0.1 (0.2 on odd seeds), g_s's flags 3x
    as often truly risky, g_r's at half the base rate, both's never flagging on seed 0."""
    risky = 0.2 if seed % 2 else 0.1
    return {
        "audit_risky_rate": risky,
        "audit_recall": 0.5,
        "audit_precision_outside_g_s": 3 * risky,
        "audit_precision_inside_g_r": risky / 2,
        "audit_precision_both": float("nan") if seed == 0 else risky,
    }


def learning_runs(root: Path, domain: str, seeds: int = 4, methods=("dagger", "shiv", "random")):
    """DAgger, SHIV and SHIV's random control (same labels as SHIV, slower to improve)."""
    per_label = {"dagger": 100, "shiv": 35, "random": 35}
    for method in methods:
        step = per_label[method]
        for s in range(seeds):
            costs = [10.0, 6.0 - 0.2 * s, 2.0, 1.0, 1.0]
            if method == "random":
                costs = [10.0, 8.0 - 0.2 * s, 5.0, 3.0, 2.0]
            rows = [
                {
                    "domain": domain,
                    "method": method,
                    "seed": s,
                    "iteration": k,
                    "states_labeled": k * step,
                    "cost": c + 0.1 * s,
                    "supervisor_cost": 1.0 + 0.1 * s,
                    "horizon": 40,
                    "feature_dim": 16,
                    "d0_size": 80,
                    "wall_time_s": 0.1,
                    **(
                        {
                            "eval_success_rate": min(1.0, 0.2 * k + 0.05 * s),
                            "eval_knocked": 2.0 / (k + 1 + s),
                        }
                        if domain == "grasping"
                        else {}
                    ),
                    **(audit_columns(s, k) if method == "shiv" and k < len(costs) - 1 else {}),
                }
                for k, c in enumerate(costs)
            ]
            write_run(root / method / f"seed{s}", rows)


def fig6_runs(root: Path, seeds: int = 4) -> None:
    """Per-track rates. A random selector at query rate q expects to miss 100 - q: here the
    committee and confidence sit at random's level, SHIV and the one-class SVM beat it. At
    equal budgets q, a selector misses 100 - q less its advantage (at least 0)."""
    base = {"confidence": 60, "mmd": 44, "qbc": 41, "novelty": 22, "shiv": 14}
    base |= {"ensemble": 50, "safedagger": 35, "knn": 30}
    for s in range(seeds):
        rows = []
        for name, miss in base.items():
            advantage = 30 if name in ("shiv", "novelty") else 0
            q = 100 - miss - s - advantage
            budgets = {
                budget_column(b): max(0.0, 100.0 - b - advantage + s) if b < 100 else 0.0
                for b in BUDGETS
            }
            flags = (
                {"flag_outside_g_s": q / 2, "flag_inside_g_r": q / 4, "flag_both": q / 4}
                if name == "shiv"
                else {"flag_novel": float(q)}
                if name == "novelty"
                else {}
            )
            rows.append(
                {
                    "selector": name,
                    "seed": 1000 + s,
                    "miss_rate": miss + s,
                    "query_rate": q,
                    "n_truly_risky": 20,
                    "n_states": 60,
                    "horizon": 60,
                    "feature_dim": 27225,
                    "d0_size": 120,
                    **budgets,
                    **flags,
                }
            )
        write_run(root / f"seed{1000 + s}", rows)


def table1_runs(root: Path, seeds: int = 4) -> None:
    for sigma in (1, 5, 10, 25, 50, 150, 200, 250, 350):
        for s in range(seeds):
            rows = [
                {
                    "method": "shiv",
                    "method.sigma": float(sigma),
                    "seed": s,
                    "iteration": k,
                    "states_labeled": k * (400 - sigma),
                    "cost": max(1.0, 10.0 - k * (3 - sigma / 200)) + 0.1 * s,
                    "supervisor_cost": 1.0,
                    "query_rate": min(1.0, 0.6 + 10 / (sigma + 10) + 0.01 * s) if k < 2 else 0.1,
                    "horizon": 60,
                    "feature_dim": 27225,
                    "d0_size": 120,
                }
                for k in range(3)
            ]
            write_run(root / f"sigma{float(sigma)}" / f"seed{s}", rows)


def budget_runs(root: Path, domain: str, seeds: int = 3) -> None:
    """Random and every selector at the three budgets: selector i gains 0.2 i cost units on
    random at every online iteration, more on some seeds than others."""
    selectors = (
        "random",
        *(s for s in BUDGET_SELECTORS if domain == "driving" or s != "confidence"),
    )
    for i, method in enumerate(selectors):
        for budget in (0.05, 0.15, 0.4):
            for s in range(seeds):
                rows = [
                    {
                        "domain": domain,
                        "method": method,
                        "budget": budget,
                        "seed": s,
                        "iteration": k,
                        "states_labeled": k * round(100 * budget),
                        "cost": 10.0 - 2 * k - (0.2 * i * (1 + s) if k else 0.0),
                        "supervisor_cost": 1.0,
                        "horizon": 40,
                    }
                    for k in range(3)
                ]
                write_run(root / method / f"budget{budget}" / f"seed{s}", rows)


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
    assert "Beating random (interval above zero):" in text
    assert "](fig6_query_selection_curves.png)" in text
    assert "At equal budgets" in text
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


def ablation_runs(root: Path, seeds: int = 4, control: str | None = None) -> None:
    """SHIV re-run under an ablation: fewer labels than the default's SHIV, same costs; with
    ``control`` its random control too, as many labels and ``better`` (than SHIV), ``equal``
    or ``worse`` costs."""
    shift = {"better": -0.5, "equal": 0.0, "worse": 1.5}
    variants = [("shiv", 0.0)] + ([("random", shift[control])] if control else [])
    for method, extra in variants:
        for s in range(seeds):
            rows = [
                {
                    "domain": "grasping",
                    "method": method,
                    "seed": s,
                    "iteration": k,
                    "states_labeled": k * 20,
                    "cost": c + 0.1 * s + (extra if k else 0.0),
                    "supervisor_cost": 1.0 + 0.1 * s,
                    "d_r_fraction": 0.0 if k < 4 and method == "shiv" else float("nan"),
                }
                for k, c in enumerate([10.0, 6.0 - 0.2 * s, 2.0, 1.0, 1.0])
            ]
            write_run(root / method / f"seed{s}", rows)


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
    again = ablation_markdown(pd.read_csv(written))
    assert again == md


def test_an_ablations_random_control_is_skipped_when_its_runs_failed(tmp_path, monkeypatch, capsys):
    from shiv.experiments.pipeline import driver as rep

    plans = [
        p for p in plan_all(["fig5_needle"], "quick", tmp_path, "joblib", None, []) if p.ablation
    ]
    plans = plans[:2]
    assert [p.kind for p in plans] == ["ablation", "ablation_random"]
    launched = []
    monkeypatch.setattr(rep, "run_sweep", lambda plan, log, env: launched.append(plan.name) or 1)
    code = rep._reproduce_locked(plans, tmp_path / "out", tmp_path, "quick", "joblib", 6, False)
    assert code == 1 and launched == [plans[0].name]
    assert f"{plans[1].name} skipped: the ablation's runs did not finish" in capsys.readouterr().err


def test_bootstrap_mean_is_seeded_and_needs_two_values():
    values = np.arange(10.0)
    rng = np.random.default_rng
    assert bootstrap_mean(values, rng(3)) == bootstrap_mean(values, rng(3))
    low, high = bootstrap_mean(values, rng(3))
    assert low < values.mean() < high
    assert all(math.isnan(v) for v in bootstrap_mean([1.0, float("nan")], rng(3)))


# --- the real pipeline --------------------------------------------------------------------


def artifact_bytes(out: Path) -> dict[str, bytes]:
    return {name: (out / name).read_bytes() for name in ARTIFACT_FILES}


def run_stats(out: Path, finished_only: bool = False) -> dict[Path, tuple[int, int]]:
    """(inode, mtime) of every results.csv below ``out``; with ``finished_only``, only of
    runs that declared themselves finished (``manifest.json``, written last)."""
    return {
        p: (p.stat().st_ino, p.stat().st_mtime_ns)
        for p in out.rglob("results.csv")
        if not finished_only or (p.parent / MANIFEST_FILE).is_file()
    }


def children(pid: int) -> list[int]:
    """Direct children of ``pid`` (Linux /proc)."""
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


def kill_after_first_run(command: list[str], out: Path) -> dict[Path, tuple[int, int]]:
    """Start ``command``; once a run has finished, kill -9 it and every sweep process.

    Returns the runs finished at the kill (a results.csv whose manifest is not yet written
    belongs to a run that did not finish, and is rightly recomputed)."""
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while not list(out.rglob(MANIFEST_FILE)) and time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        time.sleep(0.05)
    sweep_groups = children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    for group in sweep_groups:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(group, signal.SIGKILL)
    time.sleep(0.5)
    return run_stats(out / "sweeps", finished_only=True)


def resume_equals_uninterrupted(tmp_path: Path, args: list[str], n_runs: int) -> None:
    reference = tmp_path / "reference"
    assert main([*args, "--out", str(reference)]) == 0
    out = tmp_path / "interrupted"
    command = [sys.executable, "-m", "shiv.experiments.reproduce", *args, "--out", str(out)]
    survived = kill_after_first_run(command, out)
    assert 1 <= len(survived) < n_runs, "the kill came too late to test anything"
    assert not (out / "summary.csv").exists()

    assert main([*args, "--out", str(out)]) == 0
    after = run_stats(out / "sweeps")
    assert len(after) == n_runs
    assert all(after[p] == stat for p, stat in survived.items()), "a finished run was redone"
    assert artifact_bytes(out) == artifact_bytes(reference)
    summary = pd.read_csv(out / "summary.csv")
    assert (summary["scale"] == "quick").all()
    stages = pd.read_csv(out / "logs" / "stages.csv")
    cut = stages[stages["exit_code"] == CUT]
    assert len(cut) == 1 and cut["wall_s"].iloc[0] > 0, "the killed attempt's time was lost"
    assert stages["exit_code"].notna().all()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_killed_reproduction_resumes_without_recomputing(tmp_path):
    """Needle DAgger, SHIV and SHIV's random control one after the other; kill -9
    everything after the first."""
    args = [
        "--scale",
        "quick",
        "--only",
        "fig5_needle",
        "--seeds",
        "1",
        "--no-ablations",
        "hydra.launcher.n_jobs=1",
    ]
    resume_equals_uninterrupted(tmp_path, args, n_runs=3)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_hard_kill_of_a_parallel_sweep_then_resume(tmp_path):
    """Six needle runs (two seeds of DAgger, SHIV, random) on every core; kill -9 everything
    once the first has finished."""
    resume_equals_uninterrupted(
        tmp_path,
        ["--scale", "quick", "--only", "fig5_needle", "--seeds", "2", "--no-ablations"],
        n_runs=6,
    )


def test_an_unreached_headline_threshold_has_no_interval_in_the_summary(tmp_path):
    from shiv.experiments.artifacts.learning_curve import reduction_rows

    pd.DataFrame(
        {
            "threshold": [0.9, 0.8],
            "labels_shiv": [float("nan"), 314.0],
            "labels_dagger": [float("nan"), 555.0],
            "reduction": [float("nan"), 0.43],
            "ci_low": [0.33, 0.35],
            "ci_high": [0.64, 0.53],
            "n_seeds": [40, 40],
        }
    ).to_csv(tmp_path / "fig5_needle_reduction.csv", index=False)
    row, level, *_ = reduction_rows("fig5_needle", tmp_path)
    assert row["quantity"] == "needle_query_reduction"
    assert level["quantity"] == "needle_headline_level" and level["ours"] == 0.9
    assert all(row[k] != row[k] for k in ("ours", "ci_low", "ci_high"))


def test_progress_counts_only_runs_finished_or_reused_by_this_reproduction(tmp_path):
    import os

    from shiv.app.run_identity import mark_reused
    from shiv.experiments.pipeline.progress import count_finished

    sweep = tmp_path / "sweep"
    stale, reused, fresh = (sweep / name for name in ("stale", "reused", "fresh"))
    for run_dir in (stale, reused, fresh):
        write_run(run_dir, [{"config_hash": "abc"}])
        os.utime(run_dir / "results.csv", (1_000_000, 1_000_000))
    unfinished = sweep / "killed"
    unfinished.mkdir()
    (unfinished / "results.csv").write_text("config_hash\nabc\n")  # no manifest
    (tmp_path / "stamp").write_text("")
    since = (tmp_path / "stamp").stat().st_mtime
    dirs = [(sweep, 4)]
    assert count_finished(dirs) == 3
    assert count_finished(dirs, since) == 0
    mark_reused(reused, "abc")
    write_run(fresh, [{"config_hash": "def"}])
    assert count_finished(dirs, since) == 2
    assert count_finished([(sweep, 1)], since) == 1


def test_reusing_a_finished_run_leaves_its_results_untouched_and_marks_it(tmp_path):
    from hydra import compose, initialize_config_module

    from shiv.app.config import register_configs
    from shiv.app.run import run
    from shiv.app.run_identity import REUSED_FILE

    register_configs()
    with initialize_config_module(config_module="shiv.conf", version_base=None):
        cfg = compose("config", overrides=["scale=quick", "iterations=1", "progress=false"])
    first = run(cfg, output_dir=tmp_path)
    stat = (tmp_path / "results.csv").stat()
    assert not (tmp_path / REUSED_FILE).exists()
    again = run(cfg, output_dir=tmp_path)
    after = (tmp_path / "results.csv").stat()
    assert (after.st_ino, after.st_mtime_ns) == (stat.st_ino, stat.st_mtime_ns)
    assert (tmp_path / REUSED_FILE).is_file()
    pd.testing.assert_frame_equal(again, pd.read_csv(tmp_path / "results.csv"))
    assert again["cost"].tolist() == first["cost"].tolist()


def test_a_resumed_reproduction_keeps_the_stage_times_of_earlier_invocations(tmp_path, monkeypatch):
    """An interrupted stage records the time it ran, and the next invocation adds its rows to
    the earlier ones, so the time table counts every attempt (``logs/stages.csv``)."""
    from shiv.experiments.pipeline import driver as rep
    from shiv.experiments.pipeline.stages import STAGES_FILE

    plans = [
        p for p in plan_all(["fig5_needle"], "quick", tmp_path, "joblib", None, []) if p.ablation
    ][:2]
    out = tmp_path / "out"

    def interrupted(plan, log, env):
        raise KeyboardInterrupt

    monkeypatch.setattr(rep, "run_sweep", interrupted)
    assert rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 6, False) == 130
    first = pd.read_csv(out / "logs" / STAGES_FILE)
    assert list(first["stage"]) == [plans[0].name] and list(first["exit_code"]) == [130]
    monkeypatch.setattr(rep, "run_sweep", lambda plan, log, env: 1)
    rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 6, False)
    both = pd.read_csv(out / "logs" / STAGES_FILE)
    assert list(both["stage"]) == [plans[0].name, plans[0].name]
    assert list(both["exit_code"]) == [130, 1]


def test_a_stage_cut_without_a_word_is_timed_from_its_log_on_resuming(tmp_path, monkeypatch):
    """A stage's line is written open before it launches; if its process dies unrecorded
    (kill -9, the machine stops), the next invocation closes that line with the wall time of
    the stage's log (its attempt's start line to its last write) and exit code CUT."""
    import os
    from datetime import datetime

    from shiv.experiments.pipeline import driver as rep
    from shiv.experiments.pipeline.stages import STAGES_FILE
    from shiv.experiments.pipeline.timing import timing_table

    plans = [
        p for p in plan_all(["fig5_needle"], "quick", tmp_path, "joblib", None, []) if p.ablation
    ][:1]
    out = tmp_path / "out"
    started = datetime(2026, 12, 24, 10, 0, 0)

    class Killed(BaseException):
        """Stands for the end of the process: nothing after it runs."""

    def killed(plan, log, env):
        open_line = pd.read_csv(out / "logs" / STAGES_FILE)
        assert list(open_line["stage"]) == [plan.name] and open_line["exit_code"].isna().all()
        log.write_text(f"=== attempt started {started:%Y-%m-%d %H:%M:%S} (reproduction pid 1)\n")
        os.utime(log, (started.timestamp() + 42, started.timestamp() + 42))
        raise Killed

    monkeypatch.setattr(rep, "run_sweep", killed)
    with pytest.raises(Killed):
        rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 3, False)
    monkeypatch.setattr(rep, "run_sweep", lambda plan, log, env: 1)
    rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 3, False)
    rows = pd.read_csv(out / "logs" / STAGES_FILE)
    assert list(rows["stage"]) == [plans[0].name] * 2
    assert list(rows["exit_code"]) == [CUT, 1]
    assert rows["wall_s"].iloc[0] == 42.0
    stage = timing_table(out).query("stage == @plans[0].name")
    assert float(stage["wall_s"].iloc[0]) == pytest.approx(42.0 + rows["wall_s"].iloc[1])
