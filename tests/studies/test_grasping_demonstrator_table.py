"""The README's grasping-demonstrator table is the calibration's saved table: every candidate
with its measurements, the criterion's verdict recomputed from the per-trial CSV, and the
grasping domain's default demonstrator is the one the criterion chose."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "studies" / "grasping_demonstrator_calibration.py"


def _calibration_module():
    spec = importlib.util.spec_from_file_location("grasping_demonstrator_calibration", STUDY)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _readme_rows() -> dict[str, list[str]]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Where each default comes from", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 10 and cells[0].startswith("`"):
            rows[cells[0].split("`")[1]] = cells
    return rows


def test_every_candidate_is_in_the_readme_with_its_measurements():
    module = _calibration_module()
    table = pd.read_csv(module.CANDIDATES_CSV)
    assert table.candidate.tolist() == [c.name for c in module.CANDIDATES]
    assert (table.trials == len(module.TRIALS)).all()
    rows = _readme_rows()
    assert set(rows) == set(table.candidate)
    for _, r in table.iterrows():
        cells = rows[r.candidate]
        assert cells[1] == str(int(r.rules_changed))
        assert cells[2] == f"{r.demo_success:.3f}"
        assert cells[3] == f"{r.C_base:.2f}" and cells[4] == f"{r.C_sup:.2f}"
        assert cells[5:8] == [f"{r[f'success_{k}']:.3f}" for k in (0, 5, 10)]
        assert cells[8] == f"{r.labels:,.0f}"
        assert cells[9] == ("yes" if r.meets else "no")


def test_the_criterion_recomputed_from_the_trials_gives_the_table_and_the_default():
    module = _calibration_module()
    table = pd.read_csv(module.CANDIDATES_CSV)
    trials = pd.read_csv(module.TRIALS_CSV)
    assert sorted(set(trials.trial)) == list(module.TRIALS)
    assert not trials.duplicated(["candidate", "trial"]).any()
    means = trials.groupby("candidate").mean(numeric_only=True)
    for _, r in table.iterrows():
        m = means.loc[r.candidate]
        assert abs(m.success_10 - r.success_10) < 1e-12 and abs(m.success_0 - r.success_0) < 1e-12
        recomputed = (
            m.demo_success >= 0.95 and m.success_10 >= 0.85 and m.success_10 - m.success_0 >= 0.3
        )
        assert bool(r.meets) == recomputed
    readme = (ROOT / "README.md").read_text()
    env = module.compose(None, module.TRIALS[0]).domain.env
    if not table.meets.any():
        assert not table.chosen.any()
        assert "No grasping candidate meets the criterion" in readme
        chosen_rules: set[str] = set()
    else:
        best = table[table.meets].sort_values(
            ["rules_changed", "success_10"], ascending=[True, False], kind="stable"
        )
        assert table.loc[table.chosen, "candidate"].tolist() == [best.candidate.iloc[0]]
        chosen = next(c for c in module.CANDIDATES if c.name == best.candidate.iloc[0])
        chosen_rules = set(chosen.rules)
        assert f"`{chosen.name}` is the default" in readme
    for rule, changed in module.RULES.items():
        assert env[rule] == (changed if rule in chosen_rules else module.TODAY[rule]), rule
