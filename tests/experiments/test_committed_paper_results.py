"""The committed paper-scale results (``docs/paper-results/``) are in the form the code writes now.

They come from one run of ``make reproduce-paper`` at paper scale (the paper's scope: Fig. 3-6,
Table I and the sigma procedure), perhaps with some of the study's artifacts added into the same
output, the better part of an hour on 2 cores, so no test regenerates them; these tests catch the
other way they go stale: the code gains a column, a unit or an artifact of the paper's scope and
the committed files still have the old shape.
"""

from __future__ import annotations

import typing
from pathlib import Path

import pandas as pd
import pytest

from shiv.experiments.registry import NAMES, SCOPES, Unit
from shiv.experiments.report.summary import COLUMNS

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "paper-results"


@pytest.fixture(scope="module")
def summary() -> pd.DataFrame:
    return pd.read_csv(RESULTS / "summary.csv", keep_default_na=False, na_values=[""])


def test_summary_has_the_columns_the_code_writes(summary: pd.DataFrame) -> None:
    assert list(summary.columns) == COLUMNS


def test_summary_is_paper_scale(summary: pd.DataFrame) -> None:
    assert set(summary["scale"]) == {"paper"}


def test_summary_covers_every_artifact_of_the_paper_scope(summary: pd.DataFrame) -> None:
    """Every artifact of the paper's scope, and any other in the registry's order."""
    names = list(dict.fromkeys(summary["artifact"]))
    assert set(SCOPES["paper"]) <= set(names)
    assert names == [name for name in NAMES if name in names]


def test_summary_units_are_the_units_the_code_knows(summary: pd.DataFrame) -> None:
    assert set(summary["unit"]) <= set(typing.get_args(Unit))


def test_every_artifact_has_a_measured_value(summary: pd.DataFrame) -> None:
    """No artifact's sweep failed or was skipped: each artifact whose CSV is committed, the
    paper scope's at least, has a measured quantity (summary.csv also lists, unmeasured, the
    quantities of the study's artifacts the run did not include)."""
    measured = summary.dropna(subset=["ours"]).groupby("artifact").size()
    run = {name for name in summary["artifact"] if (RESULTS / f"{name}.csv").is_file()}
    assert set(SCOPES["paper"]) <= run
    assert run <= set(measured.index)


def test_report_opens_with_findings_and_ablations_have_their_controls() -> None:
    report = (RESULTS / "REPORT.md").read_text()
    headings = [line for line in report.splitlines() if line.startswith("## ")]
    assert headings[0] == "## Findings"
    ablations = pd.read_csv(RESULTS / "ablations.csv")
    assert {"shiv_minus_random", "random_ci_low", "random_ci_high", "random_verdict"} <= set(
        ablations.columns
    )
