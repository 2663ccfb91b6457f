"""Fig. 3, 4 and 5: normalised performance against states labelled, DAgger vs SHIV, with the
random control matched to SHIV's queries per iteration.

``make_learning_curve`` turns a sweep's results into

- ``<artifact>.csv``: the mean curves, one per method (``random`` when the control ran);
- ``<artifact>_reduction.csv``: the headline reduction first (at the highest normalised
  performance both mean curves reach, capped at 0.95, the level in ``threshold``), then the
  paper's thresholds 0.95, 0.9 and 0.8, each with a bootstrap interval over seeds;
- ``<artifact>_reduction_curve.{csv,png}``: the reduction against the threshold, with band;
- ``<artifact>_random.csv``: SHIV minus the matched random control (normalised performance,
  paired by seed, averaged over the online iterations), with its interval (this comparison's
  alone) and ``largest_open``, the largest difference that interval leaves open either way;
- ``<artifact>_random_per_seed.csv``: the paired difference per seed that row is computed from
  (:func:`~shiv.experiments.measures.paired_differences`), from which the report computes
  the family-wise interval of SHIV against its matched control together with the ablation
  readings' (:mod:`shiv.experiments.report.families`) without the runs;
- ``<artifact>.png``, drawn from the CSVs alone.

:class:`LearningCurveKind` is the kind's strategy: those files, the ``summary.csv`` rows read
from them (headline, its level, the paper's thresholds, SHIV against random), the REPORT
sentences on them and the ablation table's numbers.

The audit's rows (:func:`audit_rows`, from SHIV's runs where a scripted supervisor labelled
every roll-out state for the record): ``<domain>_audit_risky_rate``, the share of SHIV's
roll-out states that are truly risky, and ``<domain>_audit_enrichment_<reason>``, SHIV's mean
precision of one flag reason's flags over that base rate (1: no better than picking states at
random; ``outside_g_s`` is g_s's novelty, ``inside_g_r`` g_r's carve-out, Eq. 5).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from shiv.atomic import save_figure_atomic, write_csv_atomic
from shiv.experiments.artifacts.kind import ArtifactKind
from shiv.experiments.artifacts.outcomes import (
    audit_quantities,
    audit_rows,
    task_quantities,
    task_rows,
    task_sentence,
)
from shiv.experiments.artifacts.style import LOOKS
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    LEVEL_CAP,
    N_BOOT,
    NO_INTERVAL,
    PAPER_THRESHOLDS,
    THRESHOLD_GRID,
    bootstrap_rng,
    can_normalise,
    largest_open,
    learning_curves,
    paired_differences,
    random_control_difference,
    reduction_curve,
    reduction_table,
)
from shiv.experiments.numbers import (
    DIFFERENCE,
    against_paper,
    comparison_words,
    fmt,
    num,
    pct,
    undefined_performance,
)
from shiv.experiments.registry import BY_NAME, NAN, Artifact, Quantity, Unit
from shiv.params import is_finite_number

#: The paper's thresholds, reported besides the headline level.
THRESHOLDS = PAPER_THRESHOLDS
#: The learning curves' methods in the order they are drawn (DAgger first, so a curve lying on
#: its wide line stays visible), each with its row of the style table (random: the control
#: matched to SHIV's queries).
CURVE_LOOKS = {"dagger": "dagger", "shiv": "shiv", "random": "random_control"}


def scale_note(scale: str) -> str:
    """A footer for artifacts below paper scale (they support no claim about the paper)."""
    return (
        f"scale={scale}: a smoke test, too small to compare with the paper"
        if scale != "paper"
        else ""
    )


def plot_learning_curves(
    curves_csv: Path, reduction_csv: Path, png_path: Path, title: str, x: str = "states_labeled"
) -> Path:
    """Mean normalised performance with standard-error bands, one line per method, against
    states labelled (``x="states_labeled"``) or the supervisor's seconds spent labelling
    (``x="supervisor_seconds"``: a person's burden, ``supervisor=human``).

    Where C_base - C_sup is too small to normalise by, the raw cost is drawn instead and the
    title says why. Below paper scale no headline is claimed and a footer names the scale.
    """
    curves = pd.read_csv(curves_csv)
    reduction = pd.read_csv(reduction_csv)
    scale = str(curves["scale"].iloc[0]) if "scale" in curves else "paper"
    first = curves[curves["iteration"] == 0]
    c_base = float(first["cost_mean"].mean())
    c_sup = float(curves["supervisor_cost_mean"].mean())
    normalised = can_normalise(c_base, c_sup) and curves["performance_mean"].notna().any()
    y_col, se_col = (
        ("performance_mean", "performance_se") if normalised else ("cost_mean", "cost_se")
    )
    success = "eval_success_rate_mean" in curves and curves["eval_success_rate_mean"].notna().any()
    fig = Figure(figsize=(11, 4.2) if success else (6, 4.2))
    ax, task_ax = fig.subplots(1, 2) if success else (fig.subplots(), None)
    rank = {m: i for i, m in enumerate(CURVE_LOOKS)}
    n_seeds = int(curves["n_runs"].max())
    evaluated = "cost_measure" in curves and (curves["cost_measure"] == "eval_cost").any()
    for method in sorted(curves["method"].unique(), key=lambda m: (rank.get(m, 99), m)):
        curve = curves[curves["method"] == method].sort_values("iteration")
        xs = curve[f"{x}_mean"]
        y = curve[y_col]
        se = curve[se_col]
        look = LOOKS.get(CURVE_LOOKS.get(str(method), ""))
        colour = look.colour if look else None
        ls = "--" if method == "random" else "-"
        name = (look.legend or look.label) if look else str(method)
        ax.plot(
            xs,
            y,
            marker=look.marker if look else "o",
            ms=4,
            ls=ls,
            lw=look.width if look else 1.5,
            color=colour,
            label=f"{name} (n={curve['n_runs'].max()}{_without_labels(curve)})",
        )
        ax.fill_between(xs, y - se, y + se, color=colour, alpha=0.2, lw=0)
        if task_ax is not None:
            rate, rate_se = curve["eval_success_rate_mean"], curve["eval_success_rate_se"]
            task_ax.plot(
                xs,
                100 * rate,
                marker=look.marker if look else "o",
                ms=4,
                ls=ls,
                lw=look.width if look else 1.5,
                color=colour,
                label=name,
            )
            task_ax.fill_between(
                xs, 100 * (rate - rate_se), 100 * (rate + rate_se), color=colour, alpha=0.2, lw=0
            )
        _mark_trials_without_labels(ax, curve, y_col, colour)
    if normalised:
        ax.axhline(1.0, color="k", ls="--", lw=1, label="supervisor")
        ax.set_ylabel("normalised performance")
    else:
        ax.axhline(c_sup, color="k", ls="--", lw=1, label="supervisor")
        ax.set_ylabel(
            "mean cost over the evaluation episodes (raw)"
            if evaluated
            else "cost of the roll-out (raw)"
        )
    head = reduction.iloc[0]
    if not normalised:
        ax.set_title(
            f"{title}\nraw cost: C_base - C_sup = {c_base - c_sup:.3g} is too small to normalise by"
        )
    elif scale != "paper":
        ax.set_title(f"{title}\n(no headline claimed below paper scale)")
    elif pd.notna(head["reduction"]):
        ax.set_title(f"{title}\n{reduction_words(head['reduction'], head['threshold'])}")
        ax.axhline(head["threshold"], color="0.5", ls=":", lw=1)
    else:
        ax.set_title(f"{title}\n(no level above the D0 policy's that both mean curves reach)")
    ax.set_xlabel(
        "states labelled (online queries)"
        if x == "states_labeled"
        else "supervisor's seconds spent labelling"
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    if task_ax is not None:
        task_ax.set_ylim(-2, 102)
        task_ax.set_xlabel(ax.get_xlabel())
        task_ax.set_ylabel("% of evaluation episodes that succeed")
        task_ax.set_title("the task: success rate of each iteration's policy")
        task_ax.grid(alpha=0.3)
        task_ax.legend(loc="best", fontsize=8)
    footer = f"lines: mean over {n_seeds} seeds; bands: +- one standard error"
    if evaluated:
        footer += "; cost: mean over each policy's evaluation episodes"
    if "n_runs_without_labels" in curves and (k := int(curves["n_runs_without_labels"].max())):
        footer += (
            f"\n{k} of {n_seeds} trials need no labels (the D0 policy already meets the stop "
            "rule; ringed at 0 labels):\nthey stop at iteration 0 and count in every point at "
            "0 labels and their D0 policy's cost"
        )
    if note := scale_note(scale):
        footer += f"\n{note}"
    fig.text(0.01, -0.02, footer, fontsize=7, va="top", ha="left", color="0.3")
    return save_figure_atomic(fig, png_path)


def reduction_words(reduction: float, level: float) -> str:
    """The headline as a title says it: SHIV asks X % fewer labels, or X % more, to reach
    the level (no negative "fewer")."""
    if reduction >= 0:
        return f"SHIV needs {100 * reduction:.0f} % fewer labels to reach {level:.2f}"
    return f"SHIV asks {100 * -reduction:.0f} % more labels to reach {level:.2f}"


def _mark_trials_without_labels(ax: Any, curve: pd.DataFrame, y_col: str, colour: Any) -> None:
    """A ring at 0 labels on the method's first point when some of its trials need no
    labels (they stop at D0 and count there in every later point)."""
    if "n_runs_without_labels" not in curve:
        return
    k = int(curve["n_runs_without_labels"].max())
    first = curve[curve["iteration"] == curve["iteration"].min()]
    if not k or first.empty:
        return
    ax.plot(
        [0.0],
        [float(first[y_col].iloc[0])],
        marker="o",
        ms=11,
        mfc="none",
        mec=colour,
        mew=1.4,
        ls="none",
        zorder=5,
    )


def _without_labels(curve: pd.DataFrame) -> str:
    """The legend's note of a method's trials that needed no labels ('' if none)."""
    if "n_runs_without_labels" not in curve:
        return ""
    k = int(curve["n_runs_without_labels"].max())
    return f"; {k} need no labels" if k else ""


def plot_reduction_curve(curve_csv: Path, reduction_csv: Path, png_path: Path, title: str) -> Path:
    """SHIV's query reduction against the performance threshold, with its 95 % band."""
    curve = pd.read_csv(curve_csv)
    head = pd.read_csv(reduction_csv).iloc[0]
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    x = curve["threshold"]
    ax.plot(x, 100 * curve["reduction"], marker="o", ms=3, color=LOOKS["shiv"].colour)
    ax.fill_between(
        x,
        100 * curve["ci_low"],
        100 * curve["ci_high"],
        color=LOOKS["shiv"].colour,
        alpha=0.2,
        lw=0,
    )
    ax.axhline(0, color="k", lw=1)
    if pd.notna(head["threshold"]):
        ax.axvline(head["threshold"], color="0.5", ls=":", lw=1, label="headline level")
        ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("normalised performance threshold")
    ax.set_ylabel("% fewer labels than DAgger")
    ax.set_title(f"{title}\nquery reduction against the threshold (95 % band over seeds)")
    ax.grid(alpha=0.3)
    return save_figure_atomic(fig, png_path)


def make_learning_curve(
    results_root: str | Path,
    out_dir: str | Path,
    artifact: str,
    title: str,
    n_boot: int = N_BOOT,
    skip_unfinished: bool = False,
) -> pd.DataFrame:
    """Aggregate a DAgger-vs-SHIV(-vs-random) sweep into the artifact's CSVs and PNGs.

    Returns the reduction table (headline first, then the paper's thresholds).
    """
    out = Path(out_dir)
    frame = load_results(results_root, skip_unfinished)
    curves = learning_curves(frame)
    if "scale" in frame:
        curves["scale"] = ",".join(sorted(frame["scale"].astype(str).unique()))
    curves_csv = write_csv_atomic(curves, out / f"{artifact}.csv")
    reduction = reduction_table(
        frame, THRESHOLDS, n_boot=n_boot, rng=bootstrap_rng(f"{artifact}_reduction")
    )
    reduction_csv = write_csv_atomic(reduction, out / f"{artifact}_reduction.csv")
    curve = reduction_curve(
        frame, THRESHOLD_GRID, n_boot=n_boot, rng=bootstrap_rng(f"{artifact}_reduction_curve")
    )
    curve_csv = write_csv_atomic(curve, out / f"{artifact}_reduction_curve.csv")
    difference = random_control_difference(
        frame, n_boot=n_boot, rng=bootstrap_rng(f"{artifact}_random")
    )
    difference["largest_open"] = largest_open(difference["ci_low"], difference["ci_high"])
    random = pd.DataFrame([difference])
    write_csv_atomic(random, out / f"{artifact}_random.csv")
    write_csv_atomic(paired_differences(frame), out / f"{artifact}_random_per_seed.csv")
    plot_learning_curves(curves_csv, reduction_csv, out / f"{artifact}.png", title)
    if "supervisor_seconds_mean" in curves and curves["supervisor_seconds_mean"].gt(0).any():
        plot_learning_curves(
            curves_csv,
            reduction_csv,
            out / f"{artifact}_vs_supervisor_seconds.png",
            title,
            x="supervisor_seconds",
        )
    plot_reduction_curve(curve_csv, reduction_csv, out / f"{artifact}_reduction_curve.png", title)
    return reduction


# --- summary.csv rows ---------------------------------------------------------------------


def _reduction_value(row: pd.Series) -> tuple[float, float, float]:
    """(reduction, ci_low, ci_high); no interval without a point estimate."""
    ours = float(row["reduction"])
    if ours != ours:
        # The mean curves never reach the threshold: an interval from the bootstrap
        # resamples that happen to reach it would describe a quantity we do not report.
        return NAN, NAN, NAN
    return ours, float(row["ci_low"]), float(row["ci_high"])


def reduction_rows(artifact: str, artifact_dir: Path | None) -> list[dict]:
    """The headline reduction of a learning-curve artifact (NaN if it was not produced), its
    level, the reduction at the paper's thresholds, and SHIV against the random control."""
    head_q, level_q, *at_q, random_q = LEARNING_CURVE.headline_quantities(BY_NAME[artifact])
    path = artifact_dir / f"{artifact}_reduction.csv" if artifact_dir is not None else None
    if path is None or not path.is_file():
        return [q.row(artifact, NAN, NAN, NAN) for q in (head_q, level_q, *at_q, random_q)]
    table = pd.read_csv(path)
    head = table.iloc[0]  # the headline level comes first
    rows = [
        head_q.row(artifact, *_reduction_value(head)),
        level_q.row(artifact, float(head["threshold"]), NAN, NAN),
    ]
    rest = table[table["kind"] == "threshold"] if "kind" in table else table.iloc[1:]
    by_threshold = rest.set_index("threshold")
    for t, quantity in zip(PAPER_THRESHOLDS, at_q, strict=True):
        if t in by_threshold.index:
            rows.append(quantity.row(artifact, *_reduction_value(by_threshold.loc[t])))
        else:
            rows.append(quantity.row(artifact, NAN, NAN, NAN))
    random_path = artifact_dir / f"{artifact}_random.csv"
    if random_path.is_file():
        r = pd.read_csv(random_path).iloc[0]
        values = (float(r["difference"]), float(r["ci_low"]), float(r["ci_high"]))
        rows.append(random_q.row(artifact, *values))
    else:
        rows.append(random_q.row(artifact, NAN, NAN, NAN))
    return rows


# --- REPORT sentences ---------------------------------------------------------------------


def undefined_interval(row: pd.Series) -> str:
    """Why a reduction has no interval, when some resamples do not reach its threshold."""
    share = row.get("boot_defined", float("nan"))
    if not is_finite_number(share) or share >= 1:
        return ""
    return (
        f" (no interval: both resampled curves reach it on only {100 * share:.0f} % of resamples)"
    )


def paper_thresholds_sentence(reductions: pd.DataFrame, unit: Unit) -> str:
    """The reduction at each of the paper's thresholds (extra rows of the reduction CSV)."""
    rest = reductions[reductions["kind"] == "threshold"] if "kind" in reductions else None
    if rest is None or rest.empty:
        return ""
    parts = []
    for _, r in rest.iterrows():
        if is_finite_number(r["reduction"]):
            interval = (
                f" [{fmt(r['ci_low'], unit)}, {fmt(r['ci_high'], unit)}]"
                if is_finite_number(r["ci_low"])
                else undefined_interval(r)
            )
            parts.append(f"{r['threshold']:.2f}: {fmt(r['reduction'], unit)}{interval}")
        else:
            parts.append(f"{r['threshold']:.2f}: not reached by both")
    return " At the paper's thresholds, " + "; ".join(parts) + "."


def reduction_sentence(row: pd.Series, reduction_csv: Path, results: pd.DataFrame | None) -> str:
    """Sentences on the headline query reduction of a learning-curve figure: the reduction at
    the highest level both mean curves reach (capped at 0.95), then the paper's thresholds."""
    unit = row["unit"]
    if not reduction_csv.is_file():
        return "The sweep produced no results, so there is nothing to compare."
    reductions = pd.read_csv(reduction_csv)
    head = reductions.iloc[0]
    extra = paper_thresholds_sentence(reductions, unit)
    if not is_finite_number(row["ours"]):
        if (why := undefined_performance(results)) is not None:
            return f"No reduction is measurable because {why} (paper: {fmt(row['paper'], unit)})."
        if not is_finite_number(head["threshold"]):
            return (
                "No reduction is measurable: a mean curve never rises above the D0 policy's "
                f"performance (paper: {fmt(row['paper'], unit)})." + extra
            )
        return (
            f"No reduction is measurable at normalised performance {head['threshold']:.2f}, "
            f"the highest both mean curves reach (paper: {fmt(row['paper'], unit)})." + extra
        )
    cap = " (the cap)" if head["threshold"] >= LEVEL_CAP else ", the highest both mean curves reach"
    interval = (
        f"; 95 % interval {fmt(row['ci_low'], unit)} to {fmt(row['ci_high'], unit)}"
        if is_finite_number(row["ci_low"])
        else ""
    )
    fewer = row["ours"] >= 0
    amount = fmt(row["ours"] if fewer else -row["ours"], unit)
    text = (
        f"Headline: at normalised performance {head['threshold']:.2f}{cap}, SHIV needs "
        f"{amount} {'fewer' if fewer else 'more'} labels than DAgger "
        f"({head['labels_shiv']:.0f} vs {head['labels_dagger']:.0f}{interval}; paper: "
        f"{fmt(row['paper'], unit)} fewer)"
    )
    v = against_paper(row)
    if is_finite_number(row["ci_low"]) and not row["ci_low"] <= row["ours"] <= row["ci_high"]:
        share = head.get("boot_defined", float("nan"))
        defined = f" {100 * share:.0f} %" if is_finite_number(share) else " some"
        extra = (
            " Caution: the point estimate lies outside its interval. The interval chooses the "
            f"level again on every resample (the reduction is defined on{defined} of them), "
            f"and {head['threshold']:.2f} sits where a curve barely reaches it, so resamples "
            "mostly give another level and another reduction: the reduction-against-threshold "
            "figure below is the better guide." + extra
        )
    if v == "paper within our 95 % interval":
        return f"{text}; the paper's value lies within our 95 % interval." + extra
    return f"{text}: {v}." + extra


def random_sentence(artifact: str, out_dir: Path, row: pd.Series | None = None) -> str:
    """SHIV against the random control matched to its queries, with the primary measure: its
    interval alone and, where ``row`` (its ``summary.csv`` row) has one, the family-wise
    interval the verdict rests on."""
    path = out_dir / f"{artifact}_random.csv"
    if not path.is_file():
        return ""
    r = pd.read_csv(path).iloc[0]
    if (
        not is_finite_number(r["difference"])
        and is_finite_number(r["n_seeds"])
        and r["n_seeds"] > 0
    ):
        return (
            f"SHIV is not compared with its random control ({int(r['n_seeds'])} paired seeds): "
            "C_base - C_sup is too small to normalise by, so there is no normalised difference "
            "(the figure shows raw costs)."
        )
    if not is_finite_number(r["difference"]):
        return "The random control did not run, so SHIV is not compared with it."
    unit = DIFFERENCE
    interval = (
        f", 95 % interval of this comparison alone {fmt(r['ci_low'], unit)} to "
        f"{fmt(r['ci_high'], unit)}"
        if is_finite_number(r["ci_low"])
        else ""
    )
    low = row.get("family_ci_low") if row is not None else None
    high = row.get("family_ci_high") if row is not None else None
    if is_finite_number(low) and is_finite_number(high):
        verdict = (
            f"family-wise (with the ablation readings' matched controls) {fmt(low, unit)} to "
            f"{fmt(high, unit)}: {comparison_words(low, high, 'SHIV', unit=unit)}"
        )
    else:
        verdict = comparison_words(r["ci_low"], r["ci_high"], "SHIV", unit=unit)
        if verdict != NO_INTERVAL:
            verdict += " on its own interval alone (no family-wise interval)"
    return (
        "Against the random control, which asks as many states as SHIV at every iteration of "
        "the same seed (measure: SHIV's normalised performance minus random's, paired by seed "
        f"and averaged over the online iterations, {int(r['n_seeds'])} seeds): "
        f"{fmt(r['difference'], unit)}{interval}; {verdict}."
    )


# --- the ablation table -------------------------------------------------------------------


def describe(row: pd.Series) -> str:
    """One variant's headline: the reduction at its level, with interval."""
    if is_finite_number(row.get("reduction")):
        ci = (
            f" [{pct(row['ci_low'])}, {pct(row['ci_high'])}]"
            if is_finite_number(row.get("ci_low"))
            else ""
        )
        return f"{pct(row['reduction'])}{ci} at {num(row['level'])}"
    if is_finite_number(row.get("level")):
        return f"n/a at {num(row['level'])}"
    return "n/a (no level both reach)"


def headline_numbers(frame: pd.DataFrame) -> dict[str, object]:
    """A variant's headline reduction at its level, SHIV's final normalised performance, both
    methods' final labels and SHIV's final |D_r| / |D| (where the runs record it)."""
    nan = float("nan")
    row: dict[str, object] = {"n_seeds": int(frame["seed"].nunique())}
    head = reduction_table(frame, thresholds=()).iloc[0]
    curves = learning_curves(frame)
    last = curves[curves["iteration"] == curves["iteration"].max()].set_index("method")
    row.update(
        {
            "level": head["threshold"],
            "reduction": head["reduction"],
            "ci_low": head["ci_low"],
            "ci_high": head["ci_high"],
            "final_performance": last["performance_mean"].get("shiv", nan),
            "labels_shiv": last["states_labeled_mean"].get("shiv", nan),
            "labels_dagger": last["states_labeled_mean"].get("dagger", nan),
        }
    )
    if "d_r_fraction" in frame:
        shiv = frame[(frame["method"] == "shiv") & frame["d_r_fraction"].notna()]
        if len(shiv):
            final = shiv.loc[shiv.groupby("seed")["iteration"].idxmax(), "d_r_fraction"]
            row["d_r_fraction"] = float(final.mean())
    return row


# --- the kind -----------------------------------------------------------------------------


class LearningCurveKind(ArtifactKind):
    """Fig. 3, 4 and 5: DAgger against SHIV (and SHIV's random control) on one domain."""

    random_control = True

    def aggregate(
        self, entry: Artifact, results_dir: Path, out_dir: Path, skip_unfinished: bool
    ) -> pd.DataFrame:
        # Every learning curve's headline is the reduction at the highest normalised
        # performance both mean curves reach, capped at 0.95 (measures.headline_level); the
        # paper's thresholds are extra rows.
        return make_learning_curve(
            results_dir,
            out_dir,
            artifact=entry.name,
            title=entry.figure_title,
            skip_unfinished=skip_unfinished,
        )

    def quantities(self, entry: Artifact) -> list[Quantity]:
        return self.headline_quantities(entry) + task_quantities(entry) + audit_quantities(entry)

    def headline_quantities(self, entry: Artifact) -> list[Quantity]:
        """The headline, its level, the paper's thresholds and SHIV against random."""
        d = entry.prefix
        return [
            Quantity(f"{d}_query_reduction", "fraction", entry.paper_reduction, "headline"),
            Quantity(f"{d}_headline_level", "normalised performance", measure="level"),
            *(
                Quantity(f"{d}_at_{t:g}_query_reduction", "fraction", NAN, "at", f"{t:g}")
                for t in PAPER_THRESHOLDS
            ),
            Quantity(
                f"{d}_shiv_minus_random",
                "normalised performance difference",
                measure="shiv_minus_random",
            ),
        ]

    def summary_rows(
        self, entry: Artifact, artifact_dir: Path | None, results: pd.DataFrame | None
    ) -> list[dict[str, object]]:
        return (
            reduction_rows(entry.name, artifact_dir)
            + task_rows(entry, results)
            + audit_rows(entry, results)
        )

    def report_text(
        self,
        entry: Artifact,
        rows: pd.DataFrame,
        out_dir: Path,
        results: pd.DataFrame | None,
    ) -> str:
        sentence = reduction_sentence(
            rows.iloc[0], out_dir / f"{entry.name}_reduction.csv", results
        )
        own = rows[rows["quantity"] == f"{entry.prefix}_shiv_minus_random"]
        if text := random_sentence(entry.name, out_dir, own.iloc[0] if len(own) else None):
            sentence += f"\n\n{text}"
        if text := task_sentence(entry, rows, results):
            sentence += f"\n\n{text}"
        return sentence

    def report_closing(self, entry: Artifact, out_dir: Path) -> str:
        curve_png = out_dir / f"{entry.name}_reduction_curve.png"
        if curve_png.is_file():
            return f"![{entry.title}: reduction against the threshold]({curve_png.name})"
        return ""

    def ablation_numbers(self, frame: pd.DataFrame) -> dict[str, object]:
        return headline_numbers(frame)

    def ablation_cells(self, default: pd.Series, ablated: pd.Series) -> str:
        return (
            f"{describe(default)} → {describe(ablated)} | {num(default['final_performance'])} "
            f"→ {num(ablated['final_performance'])} | {num(default['labels_shiv'], 0)} → "
            f"{num(ablated['labels_shiv'], 0)} |"
        )


#: The kind's one instance.
LEARNING_CURVE = LearningCurveKind()

__all__ = [
    "LEARNING_CURVE",
    "LearningCurveKind",
    "make_learning_curve",
    "plot_learning_curves",
    "plot_reduction_curve",
]
