"""The paper's bandwidth procedure beside the paper's bandwidths, per domain (Sec. VI).

The paper tuned sigma and sigma_r "by performing a grid search over different values on the
surrogate loss for a single trial of SHIV for 3 iterations" and reports only the values it
found, on its own feature spaces. Its sweep runs that procedure (``method.sigma=auto``,
``method.sigma_r=auto``: :mod:`shiv.app.tune`, read as :mod:`shiv.tuning` states) on each
domain's development trial; each run records its choice in ``results.csv`` and its grid
table beside it (:data:`shiv.app.tune.GRID_FILE`).

:class:`SigmaProcedureKind` is the kind's strategy: ``<artifact>.csv`` (tidy: one row per
domain, tuning trial and grid point, the choice marked, the paper's values beside it),
``<artifact>.md`` (per domain the choice beside the paper's pair, and the grid as a matrix of
loss and labels), the ``summary.csv`` rows ``<domain>_sigma_procedure`` and
``<domain>_sigma_r_procedure`` with the paper's values, and the REPORT sentences: which pair
the procedure picks on our distances and whether it sits at the grid's edge.
"""

from __future__ import annotations

import math
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from shiv.app.tune import GRID_FILE
from shiv.atomic import write_csv_atomic, write_text_atomic
from shiv.experiments.artifacts.kind import MarkdownTableKind
from shiv.experiments.io import load_results
from shiv.experiments.registry import BY_NAME, NAN, Artifact, Quantity, swept_values
from shiv.tuning import TABLE_COLUMNS

#: The tuned keys, in the order the artifact reports them.
KEYS = ("sigma", "sigma_r")
#: The columns of the tidy grid file ``<artifact>.csv``.
GRID_COLUMNS = (
    "domain",
    "tune_seed",
    "horizon",
    "tolerance",
    *TABLE_COLUMNS,
    "paper_sigma",
    "paper_sigma_r",
    "at_paper",
)
#: The columns of :func:`choices`, one row per domain and tuning trial.
CHOICE_COLUMNS = (
    "domain",
    "tune_seed",
    "horizon",
    "tolerance",
    "sigma",
    "sigma_r",
    "paper_sigma",
    "paper_sigma_r",
    "labels",
    "loss",
    "labels_at_paper",
    "loss_at_paper",
    "n_grid",
    "n_within_tolerance",
    "sigma_min",
    "sigma_max",
    "sigma_r_min",
    "sigma_r_max",
    "sigma_edge",
    "sigma_r_edge",
    "sigma_flat",
    "sigma_r_flat",
)


@cache
def paper_bandwidths(domain: str) -> dict[str, float]:
    """The paper's sigma and sigma_r of ``domain``: its config's defaults
    (``conf/domain/<domain>.yaml``), read from the file, not composed, so that it may be
    called while a Hydra application runs (the sweep's aggregation callback)."""
    text = resources.files("shiv.conf").joinpath("domain", f"{domain}.yaml").read_text()
    node = OmegaConf.create(text).domain
    return {key: float(node[key]) for key in KEYS}


def grid_tables(results: pd.DataFrame) -> pd.DataFrame:
    """Every run's grid table (:data:`GRID_FILE` in its ``run_dir``), tidy: one row per
    domain, tuning trial and grid point, with the trial's roll-out length and loss
    tolerance, the paper's values (the run's ``domain.sigma`` and ``domain.sigma_r``) and
    ``at_paper`` marking the paper's pair.

    A run with no grid table, or whose recorded choice (``sigma_chosen``,
    ``sigma_r_chosen``) is not its table's chosen row, is an error naming its directory.
    """
    frames = []
    for run_dir, run in results.groupby("run_dir", sort=True):
        path = Path(str(run_dir)) / GRID_FILE
        if not path.is_file():
            raise FileNotFoundError(
                f"{path} is missing: the run did not tune (method.sigma=auto and "
                "method.sigma_r=auto); re-run the sweep sigma_procedure"
            )
        table = pd.read_csv(path)
        first = run.iloc[0]
        chosen = table[table["chosen"].astype(bool)]
        recorded = [float(first[f"{key}_chosen"]) for key in KEYS]
        if len(chosen) != 1 or [float(chosen.iloc[0][k]) for k in KEYS] != recorded:
            raise ValueError(
                f"{path}: its chosen row is not the run's recorded choice (sigma_chosen, "
                f"sigma_r_chosen = {recorded}); re-run the sweep sigma_procedure"
            )
        table.insert(0, "tolerance", float(first["tune.tolerance"]))
        table.insert(0, "horizon", int(first["horizon"]))
        table.insert(0, "tune_seed", int(first["tune.seed"]))
        table.insert(0, "domain", str(first["domain"]))
        table["paper_sigma"] = float(first["domain.sigma"])
        table["paper_sigma_r"] = float(first["domain.sigma_r"])
        table["at_paper"] = (table["sigma"] == table["paper_sigma"]) & (
            table["sigma_r"] == table["paper_sigma_r"]
        )
        frames.append(table)
    grid = pd.concat(frames, ignore_index=True)
    for column in ("within_tolerance", "chosen"):
        grid[column] = grid[column].astype(bool)
    return grid[list(GRID_COLUMNS)].sort_values(
        ["domain", "tune_seed", "sigma", "sigma_r"], ignore_index=True
    )


def edge(value: float, values: pd.Series) -> str:
    """``smallest`` or ``largest`` if ``value`` is that end of a grid of several
    ``values``, else ``''`` (inside the grid, or a single value: no grid)."""
    if values.nunique() < 2:
        return ""
    if value == values.min():
        return "smallest"
    return "largest" if value == values.max() else ""


def flat(table: pd.DataFrame, key: str, pick: pd.Series) -> bool:
    """Whether ``key`` changes nothing at the choice: holding the other key at its chosen
    value, every value of ``key`` on the grid gives the same labels and loss (the choice
    of ``key`` is then the tie-break's, the smaller bandwidth, not the loss's)."""
    (other,) = [k for k in KEYS if k != key]
    line = table[table[other] == pick[other]]
    return line[key].nunique() > 1 and len(line[["labels", "loss"]].drop_duplicates()) == 1


def choices(grid: pd.DataFrame) -> pd.DataFrame:
    """Per domain and tuning trial (:data:`CHOICE_COLUMNS`): the chosen pair beside the
    paper's, the labels and loss of each, the grid's extent, where the choice lies in it and
    whether a key changes nothing at the choice (:func:`flat`). The paper's pair's labels
    and loss are NaN where it is not on the grid."""
    rows = []
    for (domain, seed), table in grid.groupby(["domain", "tune_seed"], sort=True):
        pick = table[table["chosen"]].iloc[0]
        paper = table[table["at_paper"]]
        row: dict[str, object] = {
            "domain": domain,
            "tune_seed": int(seed),
            "horizon": int(pick["horizon"]),
            "tolerance": float(pick["tolerance"]),
            "sigma": float(pick["sigma"]),
            "sigma_r": float(pick["sigma_r"]),
            "paper_sigma": float(pick["paper_sigma"]),
            "paper_sigma_r": float(pick["paper_sigma_r"]),
            "labels": int(pick["labels"]),
            "loss": float(pick["loss"]),
            "labels_at_paper": float(paper["labels"].iloc[0]) if len(paper) else NAN,
            "loss_at_paper": float(paper["loss"].iloc[0]) if len(paper) else NAN,
            "n_grid": len(table),
            "n_within_tolerance": int(table["within_tolerance"].sum()),
        }
        for key in KEYS:
            row[f"{key}_min"] = float(table[key].min())
            row[f"{key}_max"] = float(table[key].max())
            row[f"{key}_edge"] = edge(float(pick[key]), table[key])
            row[f"{key}_flat"] = flat(table, key, pick)
        rows.append(row)
    return pd.DataFrame(rows, columns=list(CHOICE_COLUMNS))


def grid_matrix(table: pd.DataFrame) -> list[str]:
    """One domain's grid as Markdown: sigma down, sigma_r across, each cell the loss and
    (the labels); the chosen cell in bold, the paper's pair marked with a dagger."""
    sigma_rs = sorted(table["sigma_r"].unique())
    lines = [
        "| sigma \\ sigma_r | " + " | ".join(f"{r:g}" for r in sigma_rs) + " |",
        "|---:|" + "---:|" * len(sigma_rs),
    ]
    for sigma, cells in table.groupby("sigma", sort=True):
        by_r = cells.set_index("sigma_r")
        shown = []
        for r in sigma_rs:
            if r not in by_r.index:
                shown.append("")
                continue
            cell = by_r.loc[r]
            text = f"{cell['loss']:.3g} ({int(cell['labels'])})"
            if cell["chosen"]:
                text = f"**{text}**"
            shown.append(text + (" †" if cell["at_paper"] else ""))
        lines.append(f"| {sigma:g} | " + " | ".join(shown) + " |")
    return lines


def to_markdown(grid: pd.DataFrame) -> str:
    """The procedure's choice beside the paper's pair per domain, then each domain's grid."""
    picks = choices(grid)
    lines = [
        "| domain | trial | steps | sigma (procedure) | paper | sigma_r (procedure) | paper "
        "| labels, loss (procedure) | labels, loss (paper's pair) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in picks.itertuples():
        at_paper = (
            f"{r.labels_at_paper:.0f}, {r.loss_at_paper:.3g}"
            if math.isfinite(r.labels_at_paper)
            else "not on the grid"
        )
        lines.append(
            f"| {r.domain} | {r.tune_seed} | {r.horizon} | {r.sigma:g} | {r.paper_sigma:g} "
            f"| {r.sigma_r:g} "
            f"| {r.paper_sigma_r:g} | {r.labels}, {r.loss:.3g} | {at_paper} |"
        )
    lines += [
        "",
        "Steps: per roll-out of the trial; labels: states the trial's supervisor labelled in "
        "its iterations; loss: the final policy's mean surrogate loss on a held-out roll-out "
        "(the procedure's criterion). Chosen: the fewest labels among the grid points whose "
        "loss is within the tolerance (relative) of the best.",
    ]
    for (domain, seed), table in grid.groupby(["domain", "tune_seed"], sort=True):
        lines += [
            "",
            f"{domain}, trial {seed}: loss (labels) per grid point; bold: the procedure's "
            "choice, †: the paper's pair.",
            "",
            *grid_matrix(table),
        ]
    return "\n".join(lines) + "\n"


def make_sigma_procedure(
    results_root: str | Path,
    out_dir: str | Path,
    skip_unfinished: bool = False,
    entry: Artifact = BY_NAME["sigma_procedure"],
) -> pd.DataFrame:
    """Aggregate the procedure's sweep into ``<entry.name>.{csv,md}``; the choices."""
    out = Path(out_dir)
    grid = grid_tables(load_results(results_root, skip_unfinished))
    write_csv_atomic(grid, out / f"{entry.name}.csv")
    write_text_atomic(to_markdown(grid), out / f"{entry.name}.md")
    return choices(grid)


# --- summary.csv rows and the REPORT sentences --------------------------------------------


def read_grid(artifact_dir: Path | None, entry: Artifact) -> pd.DataFrame | None:
    """The artifact's tidy grid file, or None where the sweep did not run or wrote none."""
    if artifact_dir is None:
        return None
    path = artifact_dir / f"{entry.name}.csv"
    if not path.is_file():
        return None
    grid = pd.read_csv(path)
    for column in ("within_tolerance", "chosen", "at_paper"):
        grid[column] = grid[column].astype(bool)
    return grid


def procedure_rows(grid: pd.DataFrame | None, entry: Artifact) -> list[dict[str, object]]:
    """The chosen sigma and sigma_r per domain (the median over tuning trials if the sweep
    ran several), NaN where not measured; a choice has no interval."""
    picks = choices(grid) if grid is not None else pd.DataFrame(columns=list(CHOICE_COLUMNS))
    rows = []
    for quantity in SIGMA_PROCEDURE.quantities(entry):
        values = picks.loc[picks["domain"] == quantity.of, quantity.measure]
        ours = float(np.median(values.astype(float))) if len(values) else NAN
        rows.append(quantity.row(entry.name, ours, NAN, NAN))
    return rows


def edge_clause(r: object) -> str:
    """Where the choice lies in its grid, for the REPORT sentence: each key at the grid's
    edge (where the best may lie beyond it, unless the key changes nothing there)."""
    ends = []
    for key in KEYS:
        end = getattr(r, f"{key}_edge")
        if not end:
            continue
        (other,) = [k for k in KEYS if k != key]
        span = f"{getattr(r, f'{key}_min'):g} to {getattr(r, f'{key}_max'):g}"
        why = (
            f"but at {other} = {getattr(r, other):g} no {key} of the grid changes the labels "
            "or the loss, and the tie goes to the smaller bandwidth"
            if getattr(r, f"{key}_flat")
            else "the best may lie beyond it"
        )
        ends.append(f"{key} = {getattr(r, key):g} is the grid's {end} ({span}), {why}")
    return "; ".join(ends) if ends else "both lie inside the grid"


def procedure_sentences(grid: pd.DataFrame) -> str:
    """Per domain and tuning trial: the pair the procedure picks on our distances beside the
    paper's, whether it sits at the grid's edge, and the labels and loss of both pairs."""
    sentences = []
    for r in choices(grid).itertuples():
        paper = (
            f"the paper's pair asked {r.labels_at_paper:.0f} labels at loss {r.loss_at_paper:.3g}"
            if math.isfinite(r.labels_at_paper)
            else "the paper's pair is not on the grid"
        )
        sentences.append(
            f"{r.domain.capitalize()} (development trial {r.tune_seed}, {r.n_grid} grid "
            f"points): the paper's procedure on our distances picks sigma = {r.sigma:g} "
            f"(paper: {r.paper_sigma:g}) and sigma_r = {r.sigma_r:g} (paper: "
            f"{r.paper_sigma_r:g}); {edge_clause(r)}. It asked {r.labels} labels at loss "
            f"{r.loss:.3g}; {paper}; {r.n_within_tolerance} of the {r.n_grid} points lie "
            f"within {100 * r.tolerance:g} % of the best loss."
        )
    return "\n\n".join(sentences)


class SigmaProcedureKind(MarkdownTableKind):
    """The paper's grid search for sigma and sigma_r, per domain, beside the paper's values."""

    def aggregate(
        self, entry: Artifact, results_dir: Path, out_dir: Path, skip_unfinished: bool
    ) -> pd.DataFrame:
        return make_sigma_procedure(results_dir, out_dir, skip_unfinished, entry)

    def quantities(self, entry: Artifact) -> list[Quantity]:
        return [
            Quantity(
                f"{domain}_{key}_procedure", "bandwidth", paper_bandwidths(domain)[key], key, domain
            )
            for domain in swept_values(entry.name, "domain")
            for key in KEYS
        ]

    def summary_rows(
        self, entry: Artifact, artifact_dir: Path | None, results: pd.DataFrame | None
    ) -> list[dict[str, object]]:
        return procedure_rows(read_grid(artifact_dir, entry), entry)

    def report_text(
        self,
        entry: Artifact,
        rows: pd.DataFrame,
        out_dir: Path,
        results: pd.DataFrame | None,
    ) -> str:
        grid = read_grid(out_dir, entry)
        text = (
            procedure_sentences(grid)
            if grid is not None and len(grid)
            else "The sweep produced no grid table, so there is nothing to compare."
        )
        return text

    def ablation_numbers(self, frame: pd.DataFrame) -> dict[str, object]:
        first = frame.drop_duplicates("run_dir") if "run_dir" in frame else frame
        return {
            "n_seeds": int(frame["seed"].nunique()),
            "choices": "; ".join(
                f"{r.domain}: {r.sigma_chosen:g}, {r.sigma_r_chosen:g}"
                for r in first.sort_values("domain").itertuples()
            ),
            "final_performance": NAN,
        }

    def ablation_cells(self, default: pd.Series, ablated: pd.Series) -> str:
        return f"sigma, sigma_r chosen: {default['choices']} → {ablated['choices']} | | |"


#: The kind's one instance.
SIGMA_PROCEDURE = SigmaProcedureKind()
