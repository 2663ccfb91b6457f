"""The README's driving-supervisor table is the calibration's saved table: every candidate,
with its four measurements, and the choice the criterion gives."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
CSV = ROOT / "studies" / "results" / "driving_supervisor_candidates.csv"


def _calibration_module():
    path = ROOT / "studies" / "driving_supervisor_calibration.py"
    spec = importlib.util.spec_from_file_location("driving_supervisor_calibration", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _readme_rows() -> dict[tuple[float, int], list[str]]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Where each default comes from", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 8 and cells[0][:1].isdigit():
            weight, depth = cells[0].split(" ")[0].rstrip(","), cells[0].split(",")[1].split()[0]
            rows[(float(weight), int(depth))] = cells
    return rows


def test_every_candidate_is_in_the_readme_with_its_measurements():
    table = pd.read_csv(CSV)
    module = _calibration_module()
    assert len(table) == len(module.candidates()) == 12
    rows = _readme_rows()
    assert set(rows) == {
        (float(w), int(d)) for w, d in zip(table.centre_weight, table.depth, strict=True)
    }
    for _, r in table.iterrows():
        cells = rows[(float(r.centre_weight), int(r.depth))]
        assert cells[2] == f"{r.C_base:.2f}" and cells[3] == f"{r.C_sup:.2f}"
        assert cells[4] == f"{r.norm_dagger:.3f}" and cells[5] == f"{r.norm_random3:.3f}"
        assert cells[7] == ("yes" if r.meets else "no")


def test_the_criterion_recomputed_from_the_table_gives_the_stated_choice():
    table = pd.read_csv(CSV)
    module = _calibration_module()
    meets = (table.norm_dagger >= module.DAGGER_MIN) & (
        table.norm_dagger - table.norm_random3 >= module.GAP_MIN
    )
    assert (meets == table.meets).all()
    readme = (ROOT / "README.md").read_text()
    if not meets.any():
        assert not table.chosen.any()
        assert "None meets both" in readme
    else:
        chosen = table[meets].sort_values(["steps", "depth", "centre_weight"]).iloc[0]
        assert table.loc[table.chosen, "candidate"].tolist() == [chosen.candidate]
