"""The paper's bandwidth procedure as an artifact: its sweep, its aggregation, its summary
rows with the paper's values, its REPORT sentences, and one quick domain end to end."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from shiv.app.run import run
from shiv.app.run_identity import write_manifest
from shiv.app.tune import GRID_FILE
from shiv.app.validation import validate
from shiv.experiments.artifacts import aggregate, kind_of
from shiv.experiments.artifacts.sigma_procedure import (
    GRID_COLUMNS,
    choices,
    paper_bandwidths,
    procedure_sentences,
    read_grid,
)
from shiv.experiments.numbers import fmt
from shiv.experiments.pipeline.plan import plan_sweep
from shiv.experiments.registry import BY_NAME, NAMES, compose_sweep
from shiv.experiments.report.summary import build_summary
from shiv.experiments.report.wording import verdict
from shiv.tuning import TABLE_COLUMNS, choose

ENTRY = BY_NAME["sigma_procedure"]
PAPER = {"driving": (200.0, 200.0), "grasping": (6.0, 5.0), "needle": (2.0, 1.0)}


# --- the sweep ----------------------------------------------------------------------------


def test_it_follows_the_papers_five_artifacts():
    assert NAMES.index("sigma_procedure") > NAMES.index("table1_sigma_sensitivity")


def test_the_sweep_runs_each_domain_once_on_a_development_seed(tmp_path):
    spec = compose_sweep("sigma_procedure")
    assert spec.params == {"domain": "driving,grasping,needle", "seed": "5000"}
    assert spec.subdir == "${domain.name}/seed${seed}" and spec.aggregates
    for scale in ("quick", "paper"):
        plan = plan_sweep("sigma_procedure", scale, tmp_path, None, [])
        assert plan.jobs == [{"domain": d, "seed": "5000"} for d in PAPER]
        assert plan.sweep_dir == (tmp_path / scale / "sigma_procedure").resolve()


def test_the_sweep_tunes_both_keys_on_the_runs_seed(compose_cfg):
    for domain in PAPER:
        cfg = compose_cfg(["sweep=sigma_procedure", f"domain={domain}", "seed=5000"])
        validate(cfg)
        assert (cfg.method.name, cfg.method.sigma, cfg.method.sigma_r) == ("shiv", "auto", "auto")
        assert 5000 <= cfg.tune.seed <= 5999 and cfg.tune.seed == cfg.seed
        assert cfg.iterations == cfg.tune.iterations == 3  # the run after is one trial long
        assert cfg.eval_episodes == 1 and not cfg.audit
        assert (cfg.domain.sigma, cfg.domain.sigma_r) == PAPER[domain]


def test_the_paper_values_are_the_domain_configs_defaults(compose_cfg):
    for domain, (sigma, sigma_r) in PAPER.items():
        assert paper_bandwidths(domain) == {"sigma": sigma, "sigma_r": sigma_r}
        cfg = compose_cfg([f"domain={domain}"])
        assert (cfg.method.sigma, cfg.method.sigma_r) == (sigma, sigma_r)


# --- aggregation on synthetic runs --------------------------------------------------------


def grid_for(sigmas, sigma_rs, labels_loss) -> pd.DataFrame:
    """A grid table as shiv.tuning writes it: ``labels_loss(sigma, sigma_r)``."""
    rows = []
    for s in sigmas:
        for r in sigma_rs:
            labels, loss = labels_loss(s, r)
            rows.append(
                {
                    "sigma": s,
                    "sigma_r": r,
                    "labels": labels,
                    "loss": loss,
                    "loss_se": 0.01,
                    "n_states": 40,
                    "cost": 1.0,
                }
            )
    return choose(pd.DataFrame(rows), 0.1)[list(TABLE_COLUMNS)]


#: Per domain: a grid whose choice is known. Driving: every loss equal, so the fewest labels
#: win (the largest sigma) and sigma_r, which changes nothing, goes to its smallest by the
#: tie-break; grasping: the largest sigma again, on a grid without the paper's sigma_r;
#: needle: the paper's pair itself, the only point within the tolerance.
GRIDS = {
    "driving": grid_for([50.0, 200.0, 350.0], [10.0, 200.0], lambda s, r: (int(1000 - 2 * s), 0.1)),
    "grasping": grid_for([3.0, 6.0, 12.0], [2.5], lambda s, r: (int(600 - 10 * s), 0.5)),
    "needle": grid_for(
        [1.0, 2.0, 4.0],
        [0.5, 1.0, 2.0],
        lambda s, r: (100, 0.01) if (s, r) == (2.0, 1.0) else (120, 0.011 + s / 100),
    ),
}


def write_procedure_runs(root: Path, grids: dict[str, pd.DataFrame] = GRIDS) -> None:
    """A finished run per domain: its results.csv with the recorded choice, its grid table
    and the manifest a real run writes last."""
    for domain, grid in grids.items():
        pick = grid[grid["chosen"]].iloc[0]
        directory = root / domain / "seed5000"
        directory.mkdir(parents=True, exist_ok=True)
        rows = [
            {
                "domain": domain,
                "method": "shiv",
                "seed": 5000,
                "iteration": k,
                "states_labeled": 10 * k,
                "cost": 1.0,
                "supervisor_cost": 0.5,
                "horizon": 40,
                "feature_dim": 16,
                "d0_size": 80,
                "sigma_chosen": pick["sigma"],
                "sigma_r_chosen": pick["sigma_r"],
                "method.sigma": pick["sigma"],
                "method.sigma_r": pick["sigma_r"],
                "domain.sigma": PAPER[domain][0],
                "domain.sigma_r": PAPER[domain][1],
                "tune.seed": 5000,
                "tune.tolerance": 0.1,
            }
            for k in range(4)
        ]
        pd.DataFrame(rows).to_csv(directory / "results.csv", index=False)
        grid.to_csv(directory / GRID_FILE, index=False)
        write_manifest(directory, "synthetic", len(rows), "iterations")


@pytest.fixture
def aggregated(tmp_path):
    sweep, out = tmp_path / "sweep", tmp_path / "out"
    write_procedure_runs(sweep)
    aggregate("sigma_procedure", sweep, out)
    return sweep, out


def test_aggregation_writes_the_tidy_grid_and_the_choices_beside_the_papers(aggregated):
    _, out = aggregated
    grid = pd.read_csv(out / "sigma_procedure.csv")
    assert list(grid.columns) == list(GRID_COLUMNS)
    assert len(grid) == sum(len(g) for g in GRIDS.values())
    assert grid.groupby("domain")["chosen"].sum().tolist() == [1, 1, 1]
    assert grid.groupby("domain")["at_paper"].sum().to_dict() == {
        "driving": 1,
        "grasping": 0,
        "needle": 1,
    }
    picks = choices(grid_tables_from(out)).set_index("domain")
    assert picks.loc["driving", ["sigma", "sigma_r"]].tolist() == [350.0, 10.0]
    assert picks.loc["needle", ["sigma", "sigma_r", "labels"]].tolist() == [2.0, 1.0, 100]
    assert picks.loc["needle", ["labels_at_paper", "loss_at_paper"]].tolist() == [100, 0.01]
    assert math.isnan(picks.loc["grasping", "labels_at_paper"])  # (6, 5) is not on its grid
    assert picks.loc["driving", ["sigma_edge", "sigma_r_edge"]].tolist() == ["largest", "smallest"]
    assert bool(picks.loc["driving", "sigma_r_flat"]) and not picks.loc["driving", "sigma_flat"]
    assert picks.loc["needle", ["sigma_edge", "sigma_r_edge"]].tolist() == ["", ""]
    markdown = (out / "sigma_procedure.md").read_text()
    assert "| needle | 5000 | 40 | 2 | 2 | 1 | 1 |" in markdown
    assert "**0.01 (100)** †" in markdown  # the needle's choice is the paper's pair


def grid_tables_from(out: Path) -> pd.DataFrame:
    """The artifact's tidy grid as the summary and the report read it."""
    grid = read_grid(out, ENTRY)
    assert grid is not None
    return grid


def test_the_summary_rows_carry_the_choice_and_the_papers_value(aggregated):
    sweep, out = aggregated
    summary = build_summary(out, {"sigma_procedure": sweep}, "paper")
    rows = summary[summary["artifact"] == "sigma_procedure"].set_index("quantity")
    assert list(rows.index) == [
        f"{d}_{k}_procedure"
        for d in ("driving", "grasping", "needle")
        for k in ("sigma", "sigma_r")
    ]
    assert (rows["unit"] == "bandwidth").all()
    assert rows["paper"].tolist() == [200.0, 200.0, 6.0, 5.0, 2.0, 1.0]
    assert rows["ours"].tolist() == [350.0, 10.0, 12.0, 2.5, 2.0, 1.0]
    assert rows[["ci_low", "ci_high"]].isna().all().all()  # a choice, not an estimate
    verdicts = summary.set_index("quantity", drop=False).apply(verdict, axis=1)
    assert verdicts["needle_sigma_procedure"] == "the paper's value"
    assert verdicts["grasping_sigma_procedure"] == "2 × the paper's"
    missing = build_summary(out, {}, "paper")
    assert missing.loc[missing["artifact"] == "sigma_procedure", "ours"].isna().all()


def test_the_report_names_each_pick_beside_the_papers_and_its_grid_edge(aggregated):
    sweep, out = aggregated
    entry = ENTRY
    summary = build_summary(out, {"sigma_procedure": sweep}, "paper")
    rows = summary[summary["artifact"] == "sigma_procedure"]
    text = kind_of(entry).report_text(entry, rows, out, None)
    assert "the paper's procedure on our distances picks sigma = 350 (paper: 200)" in text
    assert "sigma = 12 (paper: 6) and sigma_r = 2.5 (paper: 5)" in text
    assert "sigma = 350 is the grid's largest (50 to 350), the best may lie beyond it" in text
    assert "no sigma_r of the grid changes the labels or the loss" in text
    assert "Needle (development trial 5000, 9 grid points)" in text
    assert "both lie inside the grid" in text
    assert "1 of the 9 points lie within 10 % of the best loss" in text
    assert "the paper's pair is not on the grid" in text  # grasping's sigma_r grid is [2.5]
    assert "nan" not in text.lower()


def test_a_run_without_its_grid_table_or_with_another_choice_is_an_error(tmp_path):
    write_procedure_runs(tmp_path / "a")
    (tmp_path / "a" / "needle" / "seed5000" / GRID_FILE).unlink()
    with pytest.raises(FileNotFoundError, match=r"needle/seed5000/sigma_grid\.csv is missing"):
        aggregate("sigma_procedure", tmp_path / "a", tmp_path / "out")
    write_procedure_runs(tmp_path / "b", {"needle": GRIDS["needle"]})
    moved = GRIDS["needle"].assign(chosen=False)
    moved.loc[0, "chosen"] = True  # (1, 0.5), where the run recorded (2, 1)
    moved.to_csv(tmp_path / "b" / "needle" / "seed5000" / GRID_FILE, index=False)
    with pytest.raises(ValueError, match="not the run's recorded choice"):
        aggregate("sigma_procedure", tmp_path / "b", tmp_path / "out")


def test_bandwidths_print_as_given_and_compare_as_a_ratio():
    assert fmt(50.0, "bandwidth") == "50" and fmt(0.25, "bandwidth") == "0.25"
    row = pd.Series(
        {
            "quantity": "driving_sigma_procedure",
            "unit": "bandwidth",
            "paper": 200.0,
            "ours": 50.0,
            "ci_low": float("nan"),
            "ci_high": float("nan"),
            "scale": "paper",
        }
    )
    assert verdict(row) == "0.25 × the paper's"
    assert verdict(pd.Series({**row.to_dict(), "ours": 200.0})) == "the paper's value"
    assert verdict(pd.Series({**row.to_dict(), "scale": "quick"})) == (
        "not comparable at quick scale"
    )


# --- one domain end to end ---------------------------------------------------------------


def test_the_sweeps_config_runs_the_procedure_and_aggregates(compose_cfg, tmp_path):
    cfg = compose_cfg(
        [
            "sweep=sigma_procedure",
            "domain=needle",
            "seed=5000",
            "scale=quick",
            "tune.sigma_grid=[1,2]",
            "tune.sigma_r_grid=[1]",
            f"tune.cache_dir={tmp_path / 'cache'}",
            "progress=false",
        ]
    )
    validate(cfg)
    results = run(cfg, output_dir=tmp_path / "sweep" / "needle" / "seed5000")
    assert results["iteration"].max() == 3 and (results["seed"] == 5000).all()
    assert results["sigma_chosen"].iloc[0] in (1.0, 2.0) and results["sigma_r_chosen"].iloc[0] == 1
    summary = aggregate("sigma_procedure", tmp_path / "sweep", tmp_path / "out")
    assert summary[["domain", "tune_seed", "paper_sigma", "paper_sigma_r"]].values.tolist() == [
        ["needle", 5000, 2.0, 1.0]
    ]
    assert summary["sigma"].iloc[0] == results["sigma_chosen"].iloc[0]
    grid = pd.read_csv(tmp_path / "out" / "sigma_procedure.csv")
    assert grid["sigma"].tolist() == [1.0, 2.0] and grid["at_paper"].tolist() == [False, True]
    sentences = procedure_sentences(grid_tables_from(tmp_path / "out"))
    assert sentences.startswith("Needle (development trial 5000, 2 grid points): the paper")
