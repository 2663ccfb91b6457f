"""Table I: SHIV's sensitivity to the bandwidth sigma (driving, 6 iterations).

:class:`SigmaTableKind` is the kind's strategy: ``<artifact>.{csv,md}``, the ``summary.csv``
rows per swept sigma (final normalised performance and states labelled, with intervals over
tracks), the REPORT sentence and the ablation table's labels per sigma.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from shiv.atomic import write_csv_atomic, write_text_atomic
from shiv.experiments.artifacts.kind import MarkdownTableKind
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    N_BOOT,
    bootstrap_mean,
    bootstrap_rng,
    can_normalise,
    measured_costs,
    pad_runs,
    seed_bootstrap,
    standard_error,
    with_performance,
)
from shiv.experiments.numbers import fmt, num, undefined_performance
from shiv.experiments.registry import BY_NAME, NAN, Artifact, Quantity, swept_values
from shiv.params import is_finite_number

SIGMA = "method.sigma"


def summarise(
    frame: pd.DataFrame,
    paper: Mapping[float, tuple[float, float]] = BY_NAME["table1_sigma_sensitivity"].paper_table,
) -> pd.DataFrame:
    """Per sigma: final normalised performance and states labelled, mean and standard error,
    beside the ``paper``'s (sigma -> (performance, labels)).

    Normalisation constants are shared by every sigma (the same tracks, and iteration 0 does
    not depend on sigma).
    """
    data = with_performance(pad_runs(frame, run_keys=[SIGMA, "seed"]))
    final = data[data["iteration"] == data["iteration"].max()]
    first = data[data["iteration"] == 0]
    rows = []
    for sigma, cell in final.groupby(SIGMA):
        n = len(cell)
        ref = paper.get(float(sigma), (np.nan, np.nan))
        rows.append(
            {
                "sigma": float(sigma),
                "n_tracks": n,
                "performance_mean": cell["performance"].mean(),
                "performance_se": standard_error(cell["performance"]),
                "states_labeled_mean": cell["states_labeled"].mean(),
                "states_labeled_se": standard_error(cell["states_labeled"]),
                "paper_performance": ref[0],
                "paper_states_labeled": ref[1],
                **first_flag_share(first[first[SIGMA] == sigma]),
            }
        )
    return pd.DataFrame(rows).sort_values("sigma").reset_index(drop=True)


def first_flag_share(first: pd.DataFrame) -> dict[str, float]:
    """Mean and standard error over tracks of the share of the first roll-out's states SHIV
    flags (percent): ``query_rate`` of iteration 0, the D0 policy's roll-out, scored by the
    selector fitted on D0 alone (so it shows what sigma does to the flags before any label)."""
    if "query_rate" not in first:
        return {"first_flag_share_mean": np.nan, "first_flag_share_se": np.nan}
    share = 100.0 * first["query_rate"].dropna()
    return {
        "first_flag_share_mean": float(share.mean()) if len(share) else np.nan,
        "first_flag_share_se": standard_error(share),
    }


#: Flag shares within this many percentage points of the largest sigma's are its plateau:
#: the regime where a larger sigma no longer changes which states are flagged.
PLATEAU_POINTS = 2.0


def flag_regimes(summary: pd.DataFrame) -> tuple[list[float], list[float], list[float]]:
    """(sigmas that flag nearly everything, sigmas between, sigmas on the plateau) by the
    first roll-out's flag share. Nearly everything: at least 100 - :data:`PLATEAU_POINTS` %.
    The plateau: the largest sigmas whose shares all lie within :data:`PLATEAU_POINTS` of the
    largest sigma's. Between them sigma changes which states are flagged."""
    table = summary.dropna(subset=["first_flag_share_mean"]).sort_values("sigma")
    if table.empty:
        return [], [], []
    end = float(table["first_flag_share_mean"].iloc[-1])
    plateau: list[float] = []
    for sigma, share in zip(
        table["sigma"][::-1], table["first_flag_share_mean"][::-1], strict=True
    ):
        if abs(share - end) > PLATEAU_POINTS:
            break
        plateau.insert(0, float(sigma))
    rest = table[~table["sigma"].isin(plateau)]
    everything = rest["first_flag_share_mean"] >= 100.0 - PLATEAU_POINTS
    return (
        [float(x) for x in rest.loc[everything, "sigma"]],
        [float(x) for x in rest.loc[~everything, "sigma"]],
        plateau,
    )


def regime_sentence(summary: pd.DataFrame, paper: Mapping[float, tuple[float, float]]) -> str:
    """Which regime the paper's sigmas fall in on our distances, from the first roll-out's
    flag share per sigma ('' if the runs do not record it)."""
    everything, between, plateau = flag_regimes(summary)
    if not plateau:
        return ""
    shares = "; ".join(
        f"{r.sigma:g}: {r.first_flag_share_mean:.1f} %"
        for r in summary.sort_values("sigma").itertuples()
        if np.isfinite(r.first_flag_share_mean)
    )

    def names(sigmas: list[float]) -> str:
        ours = [f"{s:g}" for s in paper if s in sigmas]
        return ", ".join(ours) if ours else "none"

    return (
        "Share of the first roll-out's states SHIV flags, per sigma (the D0 policy's roll-out, "
        f"mean over tracks): {shares}. From sigma {plateau[0]:g} on it stays within "
        f"{PLATEAU_POINTS:g} points of its value at sigma {plateau[-1]:g}: there a larger "
        "sigma no longer changes which states are flagged. On our standardised distances the "
        f"paper's sigmas fall as follows: flagging nearly every state (at least "
        f"{100 - PLATEAU_POINTS:g} %): {names(everything)}; where sigma changes the flags: "
        f"{names(between)}; on the plateau: {names(plateau)}."
    )


def to_markdown(summary: pd.DataFrame) -> str:
    """Table I as Markdown, ours beside the paper's."""
    lines = [
        "| sigma | normalised performance (ours) | paper | states labelled (ours) | paper "
        "| first roll-out flagged (ours) |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for row in summary.itertuples():
        flagged = getattr(row, "first_flag_share_mean", np.nan)
        share = (
            f"{flagged:.1f} ± {row.first_flag_share_se:.1f} %" if np.isfinite(flagged) else "n/a"
        )
        paper_perf, paper_labels = num(row.paper_performance), num(row.paper_states_labeled, 0)
        lines.append(
            f"| {row.sigma:g} | {row.performance_mean:.2f} ± {row.performance_se:.2f} "
            f"| {paper_perf} | {row.states_labeled_mean:.0f} ± "
            f"{row.states_labeled_se:.0f} | {paper_labels} | {share} |"
        )
    n = int(summary["n_tracks"].max()) if len(summary) else 0
    lines.append("")
    lines.append(
        f"Mean ± standard error over {n} tracks; final iteration of each run, except the "
        "flagged share: of the first roll-out (iteration 0), before any label."
    )
    return "\n".join(lines) + "\n"


def make_sigma_table(
    results_root: str | Path,
    out_dir: str | Path,
    skip_unfinished: bool = False,
    entry: Artifact = BY_NAME["table1_sigma_sensitivity"],
) -> pd.DataFrame:
    """Aggregate a sigma sweep into ``<entry.name>.{csv,md}`` (Table I's by default)."""
    out = Path(out_dir)
    summary = summarise(load_results(results_root, skip_unfinished), entry.paper_table)
    write_csv_atomic(summary, out / f"{entry.name}.csv")
    write_text_atomic(to_markdown(summary), out / f"{entry.name}.md")
    return summary


# --- summary.csv rows and the REPORT sentence ---------------------------------------------


def bootstrap_final_performance(
    frame: pd.DataFrame, rng: np.random.Generator, n_boot: int = N_BOOT
) -> dict[float, tuple[float, float]]:
    """95 % interval of each sigma's mean final normalised performance, resampling tracks.

    Each resample draws tracks (seeds) and recomputes the normalisation constants C_base and
    C_sup on the drawn tracks, as :func:`shiv.experiments.measures.with_performance` does on
    the full set; the mean performance is linear in the mean cost, so a resample's value is
    (C_base - mean final cost) / (C_base - C_sup), undefined (and the interval NaN, see
    :mod:`shiv.experiments.measures`) where C_base - C_sup is too small to normalise by
    (:func:`~shiv.experiments.measures.can_normalise`).
    """
    data = pad_runs(measured_costs(frame), run_keys=[SIGMA, "seed"])
    last = data["iteration"].max()
    base_by_seed = data[data["iteration"] == 0].groupby("seed")["cost"].mean()
    seeds = base_by_seed.index.to_numpy()
    base = base_by_seed.to_numpy(float)
    sup = data.groupby("seed")["supervisor_cost"].first().reindex(seeds).to_numpy(float)
    final = data[data["iteration"] == last].pivot_table(
        index="seed", columns=SIGMA, values="cost", aggfunc="mean"
    )
    costs = final.reindex(seeds).to_numpy(float)

    def statistic(picked: np.ndarray) -> np.ndarray:
        c_base = base[picked].mean()
        span = c_base - sup[picked].mean()
        with np.errstate(all="ignore"):
            cost = np.nanmean(costs[picked], axis=0)
            normalisable = can_normalise(c_base, c_base - span)
            return (c_base - cost) / span if normalisable else np.full(cost.shape, np.nan)

    lows, highs, _ = seed_bootstrap(statistic, len(seeds), rng, n_boot)
    return {
        float(sigma): (float(low), float(high))
        for sigma, low, high in zip(final.columns, lows, highs, strict=True)
    }


def table1_rows(
    frame: pd.DataFrame | None, entry: Artifact = BY_NAME["table1_sigma_sensitivity"]
) -> list[dict]:
    """Final performance and states labelled per sigma of Table I (the sigmas its sweep runs)."""
    summary = (
        summarise(frame, entry.paper_table)
        if frame is not None
        else pd.DataFrame(columns=["sigma"])
    )
    by_sigma = summary.set_index("sigma")
    perf_ci = (
        bootstrap_final_performance(frame, bootstrap_rng(f"{entry.prefix}_performance"))
        if frame is not None
        else {}
    )
    final_labels = pd.DataFrame()
    if frame is not None:
        padded = pad_runs(frame, run_keys=[SIGMA, "seed"])
        final_labels = padded[padded["iteration"] == padded["iteration"].max()]
    rows = []
    for quantity in SIGMA_TABLE.quantities(entry):
        measure, s = quantity.measure, float(quantity.of)
        have = s in by_sigma.index
        if measure == "performance":
            low, high = perf_ci.get(s, (NAN, NAN))
        elif measure == "flags" and have and "query_rate" in frame:
            first = frame[(frame["iteration"] == 0) & (frame[SIGMA].astype(float) == s)]
            low, high = bootstrap_mean(100.0 * first["query_rate"], bootstrap_rng(quantity.name))
        elif measure == "labels" and have:
            labels = final_labels.loc[final_labels[SIGMA].astype(float) == s, "states_labeled"]
            low, high = bootstrap_mean(labels, bootstrap_rng(quantity.name))
        else:
            low, high = NAN, NAN
        column = {
            "performance": "performance_mean",
            "labels": "states_labeled_mean",
            "flags": "first_flag_share_mean",
        }[measure]
        ours = float(by_sigma.loc[s, column]) if have else NAN
        rows.append(quantity.row(entry.name, ours, low, high))
    return rows


def table1_sentence(rows: pd.DataFrame, results: pd.DataFrame | None) -> str:
    """One sentence on Table I: intervals that hold the paper's values and the sigma trend."""
    perf = rows[rows["quantity"].str.contains("_performance_sigma_")]
    perf = perf[perf["paper"].map(is_finite_number)]
    labels = rows[rows["quantity"].str.contains("_labels_sigma_")]
    labels = labels[labels["paper"].map(is_finite_number)]  # the trend over the paper's sigmas
    if results is None or results.empty:
        return "The sweep produced no results, so there is nothing to compare."
    why = undefined_performance(results)

    def inside(part: pd.DataFrame) -> int:
        return sum(
            1
            for _, r in part.iterrows()
            if is_finite_number(r["ci_low"]) and r["ci_low"] <= r["paper"] <= r["ci_high"]
        )

    first, last = labels.iloc[0], labels.iloc[-1]
    trend = (
        "holds"
        if is_finite_number(first["ours"])
        and is_finite_number(last["ours"])
        and last["ours"] < first["ours"]
        else "does not hold"
    )
    lo, hi = fmt(first["ours"], "states labelled"), fmt(last["ours"], "states labelled")
    s_lo, s_hi = (str(r["quantity"]).rsplit("_sigma_", 1)[1] for r in (first, last))
    performances = (
        f"{why}; " if why is not None else f"{inside(perf)} of {len(perf)} paper performances and "
    )
    return (
        f"{performances}{inside(labels)} of "
        f"{len(labels)} paper label counts lie within our 95 % intervals; the paper's trend of "
        f"fewer states labelled at larger sigma {trend} in ours ({lo} labels at sigma {s_lo}, "
        f"{hi} at sigma {s_hi}; paper: "
        f"{fmt(first['paper'], 'states labelled')} and {fmt(last['paper'], 'states labelled')})."
    )


class SigmaTableKind(MarkdownTableKind):
    """Table I: SHIV's final performance and labels per bandwidth sigma."""

    def aggregate(
        self, entry: Artifact, results_dir: Path, out_dir: Path, skip_unfinished: bool
    ) -> pd.DataFrame:
        return make_sigma_table(results_dir, out_dir, skip_unfinished, entry)

    def quantities(self, entry: Artifact) -> list[Quantity]:
        sigmas = swept_values(entry.name, SIGMA)
        return [
            Quantity(
                f"{entry.prefix}_{measure}_sigma_{sigma}",
                unit,
                entry.paper_table.get(float(sigma), (NAN, NAN))[column],
                measure,
                sigma,
            )
            for measure, unit, column in (
                ("performance", "normalised performance", 0),
                ("labels", "states labelled", 1),
            )
            for sigma in sigmas
        ] + [
            Quantity(
                f"{entry.prefix}_first_flag_share_sigma_{sigma}", "percent", NAN, "flags", sigma
            )
            for sigma in sigmas
        ]

    def summary_rows(
        self, entry: Artifact, artifact_dir: Path | None, results: pd.DataFrame | None
    ) -> list[dict[str, object]]:
        return table1_rows(results, entry)

    def report_text(
        self,
        entry: Artifact,
        rows: pd.DataFrame,
        out_dir: Path,
        results: pd.DataFrame | None,
    ) -> str:
        text = table1_sentence(rows, results)
        summary = summarise(results, entry.paper_table) if results is not None else None
        if summary is not None and (regimes := regime_sentence(summary, entry.paper_table)):
            text += f"\n\n{regimes}"
        return text

    def ablation_numbers(self, frame: pd.DataFrame) -> dict[str, object]:
        summary = summarise(frame)
        return {
            "n_seeds": int(frame["seed"].nunique()),
            "labels_per_sigma": "; ".join(
                f"{s:g}: {n:.0f}"
                for s, n in zip(summary["sigma"], summary["states_labeled_mean"], strict=True)
            ),
            "final_performance": float("nan"),
        }

    def ablation_cells(self, default: pd.Series, ablated: pd.Series) -> str:
        return (
            f"labels per sigma: {default['labels_per_sigma']} → {ablated['labels_per_sigma']} | | |"
        )


#: The kind's one instance.
SIGMA_TABLE = SigmaTableKind()
