"""``REPORT.md``: every artifact's figure, our numbers beside the paper's, and a verdict.

Everything in the report is generated from ``summary.csv``, the artifacts' CSVs and the
runs' results: the verdict sentences are chosen by comparing our value and its 95 % interval
with the paper's value. The only fixed text is one sentence per artifact stating a fact
about our setup that differs from the paper's (the supervisor, the simulator, the data).
The report holds no timing or date, so an interrupted and resumed reproduction writes the
same file as an uninterrupted one.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from shiv.atomic import write_text_atomic
from shiv.experiments.artifacts import kind_of
from shiv.experiments.io import load_results
from shiv.experiments.measures import MIN_RELATIVE_SPAN, N_BOOT
from shiv.experiments.registry import ARTIFACTS, BY_NAME
from shiv.experiments.report.ablations import eps_sentence
from shiv.experiments.report.ablations import to_markdown as ablation_markdown
from shiv.experiments.report.ablations import with_families as ablations_with_families
from shiv.experiments.report.claims import (
    CLAIMS_FILE,
    CONFIRMATION_FILE,
    claims,
    held_on_fresh_seeds,
    read_confirmation,
    write_claims,
)
from shiv.experiments.report.families import comparison_families, families_paragraph
from shiv.experiments.report.findings import findings_section
from shiv.experiments.report.summary import with_families
from shiv.experiments.report.wording import quantity_table

SCALE_NOTE = {
    "quick": (
        "This report was produced at `scale=quick`: fewer seeds, fewer iterations and shorter "
        "roll-outs than the paper's, so its numbers check the pipeline end to end and are not "
        "a reproduction of the paper's values."
    ),
    "paper": "This report was produced at `scale=paper`, the sizes the paper gives.",
}


def run_facts(results: pd.DataFrame | None) -> dict[str, object]:
    """Sizes of the runs behind an artifact, for the setup sentence."""
    if results is None or results.empty:
        return {"n_seeds": 0, "iterations": None, "feature_dim": "?", "d0_size": "?"}
    facts: dict[str, object] = {"n_seeds": int(results["seed"].nunique())}
    facts["iterations"] = int(results["iteration"].max()) if "iteration" in results else None
    for key in ("feature_dim", "d0_size", "horizon"):
        facts[key] = int(results[key].iloc[0]) if key in results else "?"
    return facts


def artifact_section(
    artifact: str,
    rows: pd.DataFrame,
    out_dir: Path,
    results: pd.DataFrame | None,
    ablations: pd.DataFrame | None = None,
) -> str:
    """The report section of one artifact: its figure or table, numbers and its kind's
    sentences (:meth:`shiv.experiments.artifacts.kind.ArtifactKind.report_text`), then its setup."""
    facts = run_facts(results)
    entry = BY_NAME[artifact]
    kind = kind_of(entry)
    parts = [f"## {entry.title}", "", kind.report_figure(entry, out_dir)]
    parts += ["", quantity_table(rows), ""]
    text = [kind.report_text(entry, rows, out_dir, results)]
    if ablations is not None and (ablation_text := eps_sentence(ablations, artifact)):
        text.append(ablation_text)
    if closing := kind.report_closing(entry, out_dir):
        text.append(closing)
    parts.append("\n\n".join(text))
    if facts["n_seeds"]:
        parts += ["", entry.setup.format(**facts)]
        sizes = [f"{facts['n_seeds']} seeds"]
        if facts["iterations"] is not None:
            sizes.append(f"{facts['iterations']} iterations")
        if facts["horizon"] != "?":
            sizes.append(f"roll-outs of {facts['horizon']} steps")
        parts.append(f"Runs: {', '.join(sizes)}.")
    return "\n".join(parts) + "\n"


def confirmation_paragraph(claims: pd.DataFrame, ran: bool) -> str:
    """REPORT's paragraph on the claims and their check on fresh seeds."""
    n = len(claims)
    checked = claims["held"].isin(["held", "not held"]).sum() if n else 0
    text = (
        f"Claims and their confirmation. The claims (`{CLAIMS_FILE}`, {n} here) are SHIV "
        "against random at its own budget in every domain, whatever its verdict, and every "
        "comparison whose family-wise interval excludes zero. Each is checked on fresh "
        "evaluation seeds, disjoint from the study's, by the same measure; it held where the "
        'fresh comparison\'s own 95 % interval says what the claim says: for "beats", a '
        'lower bound above zero; for "worse", an upper bound below zero; for "no '
        'difference larger than B either way", an interval that includes zero and an '
        "estimate within +-B. "
    )
    if not ran:
        return text + (
            f"The confirmation has not run for this report (no `{CONFIRMATION_FILE}`): every "
            'claim says "not run", or, where the claim itself is not measured (no family-wise '
            "interval), that there is nothing to check."
        )
    held = (claims["held"] == "held").sum()
    return text + f"Here {checked} of the {n} claims were checked on fresh seeds; {held} held."


def write_report(
    out_dir: str | Path,
    summary: pd.DataFrame,
    sweep_dirs: Mapping[str, str | Path],
    scale: str,
    ablations: pd.DataFrame | None = None,
    not_rerun: list[str] | None = None,
) -> Path:
    """Write ``REPORT.md`` into ``out_dir`` (atomically) for the artifacts in ``summary``:
    the title and how to read it (the intervals, the families of comparisons and their
    simultaneous intervals, the claims' confirmation), the Findings
    (:func:`shiv.experiments.report.findings.findings_section`), the summary table, each
    artifact's section, then the ablation table. Also writes ``claims.csv``
    (:mod:`shiv.experiments.report.claims`), each claim held or not where ``out_dir`` has the
    confirmation's ``confirmation.csv`` ("not run" otherwise).

    The family-wise intervals are computed from the per-seed files in ``out_dir``
    (:func:`shiv.experiments.report.families.comparison_families`) and put on ``summary`` and
    ``ablations`` here, so a report can be re-aggregated from the files alone.

    ``not_rerun`` names the sweeps that failed in this reproduction: the report says so at
    the top, and their artifacts and summary rows are those of an earlier reproduction.
    """
    out = Path(out_dir)
    families = comparison_families(out)
    summary = with_families(summary, families)
    if ablations is not None:
        ablations = ablations_with_families(ablations, families)
    confirmation = read_confirmation(out)
    found = held_on_fresh_seeds(claims(summary, ablations, families), confirmation)
    write_claims(found, out)
    sections = [
        "# Reproducing Laskey et al., ICRA 2016 (SHIV)",
        "",
        "Generated by `python -m shiv.experiments.reproduce` from `summary.csv` and the "
        "artifacts beside this file; no number in it is typed by hand. Intervals are 95 % "
        f"percentile bootstrap intervals over seeds (`scipy.stats.bootstrap`, {N_BOOT:,} "
        "resamples, each interval from its own generator derived from a fixed seed, so the "
        "same runs give the same intervals). A resample draws whole seeds, every method's "
        "runs on them, and recomputes the normalisation on them. Costs are each policy's "
        "mean over its evaluation episodes where the runs have them (C_base: iteration 0's, "
        "C_sup: the supervisor's on the same start states), else the learning roll-out's; "
        "normalised performance is reported only where C_base - C_sup exceeds "
        f"{100 * MIN_RELATIVE_SPAN:.0f} % of C_base, in the figures and the numbers alike. "
        "Where a measure is "
        "undefined on a resample (a resampled mean curve never reaches a fixed threshold, or "
        "C_base - C_sup is too small to normalise by), that resample is not dropped, since an "
        "interval over the favourable resamples alone would overstate what the seeds show: it "
        "counts below every value for the lower bound and above every value for the upper one, and "
        "once more than 2.5 % of resamples are undefined there is no interval (the share of "
        "defined resamples is in the artifacts' `boot_defined` column). The headline "
        "reduction chooses its level again on every resample, so it is defined wherever both "
        "resampled curves rise above the D0 policy, and its interval covers the uncertainty "
        "of the level too.",
        "",
        families_paragraph(families),
        "",
        confirmation_paragraph(found, confirmation is not None),
        "",
        SCALE_NOTE.get(scale, f"This report was produced at `scale={scale}`."),
        "",
        *(
            [
                "**Incomplete:** these sweeps failed in this reproduction and were not "
                "re-aggregated (their artifacts and summary rows, if any, are from an earlier "
                "one; see `logs/`): " + ", ".join(f"`{name}`" for name in not_rerun) + ".",
                "",
            ]
            if not_rerun
            else []
        ),
        findings_section(summary, ablations, found),
        "## Summary",
        "",
        quantity_table(summary),
        "",
    ]
    for entry in ARTIFACTS:
        rows = summary[summary["artifact"] == entry.name]
        if entry.name not in sweep_dirs:
            continue
        try:
            results = load_results(sweep_dirs[entry.name])
        except FileNotFoundError:
            results = None
        sections.append(artifact_section(entry.name, rows, out, results, ablations))
    if ablations is not None:
        sections += ["## Ablations: departures and readings", "", ablation_markdown(ablations), ""]
    return write_text_atomic("\n".join(sections), out / "REPORT.md")
