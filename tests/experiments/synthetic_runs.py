"""Synthetic finished runs of every paper sweep, written as a sweep would write them
(results.csv and manifest), so the reproduction's aggregation, summary and report can be
tested without running anything."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from shiv.app.query_selection import BUDGETS, budget_column
from shiv.app.run_identity import write_manifest

FIG6 = ("confidence", "mmd", "qbc", "novelty", "shiv", "ensemble", "safedagger", "knn")
BUDGET_SELECTORS = ("novelty", "shiv", "shiv_code_b", "qbc", "confidence", "ensemble")
BUDGET_SELECTORS += ("safedagger", "knn")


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
