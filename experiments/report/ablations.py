"""The ablation registry: every departure from the paper or reading of it,
in one place, and the table of the headline numbers each gives beside the default's.

An :class:`Ablation` names the paper sweep it modifies (``artifact``), the Hydra overrides it
adds, and the methods it re-runs; the other methods' runs are reused from the main sweep
(they are identical: e.g. DAgger does not standardise for a kernel, so freezing SHIV's
standardisation leaves DAgger's runs as they are). The reproduction runs each ablation into
``<out>/sweeps/<scale>/ablations/<name>``, never into a main sweep's directory.

Every ablation of a learning-curve artifact also has its own random control: ``method=random``
matched per iteration to the ablation's SHIV runs of the same seed, under the ablation's
overrides that are not SHIV's (:attr:`Ablation.control_overrides`: a domain-changing
ablation changes the roll-outs the control draws from), run into the ablation's directory.
The table gives, per row, SHIV minus its random control (normalised performance, paired by
seed, averaged over the online iterations) with its interval alone, and, for each ablation
reading, its family-wise interval (the domain's matched-control family,
:mod:`shiv.experiments.report.families`) and whether on it the selection beats random; the
per-seed differences go to ``ablations_per_seed.csv`` beside the table. Table I's
ablation has none (:data:`NO_CONTROL`).

At paper scale an ablation may use fewer seeds than its sweep where its cost demands
(``paper_seeds``: the first seeds of the sweep's range); the default's numbers in the table
are then computed on the same seeds, so each row compares like with like. At quick scale
every ablation uses the quick seeds.

To add an ablation, append an entry to :data:`ABLATIONS` (the driving-domain choices the
paper leaves open, the view, the field of view, the HOG geometry and D0's extent, go in
:data:`DRIVING_CHOICES` once the domain exposes them as config keys; docs/domains.md, "Where
each default comes from").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from shiv.atomic import write_csv_atomic
from shiv.experiments.artifacts import kind_of
from shiv.experiments.artifacts.learning_curve import describe
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    N_BOOT,
    PAIRED_COLUMNS,
    bootstrap_rng,
    largest_open,
    paired_differences,
    random_control_difference,
)
from shiv.experiments.numbers import DIFFERENCE, comparison_words, fmt, num
from shiv.experiments.registry import LEARNING_CURVES
from shiv.experiments.report.families import ABLATIONS_PER_SEED, comparison_families
from shiv.params import is_finite_number


@dataclass(frozen=True)
class Ablation:
    """One departure or reading, run as a modified copy of a paper sweep."""

    name: str
    changes: str
    artifact: str
    overrides: tuple[str, ...]
    #: Methods re-run with the overrides; the sweep's other methods are reused.
    methods: tuple[str, ...] = ("shiv",)
    #: Seeds at paper scale (the first of the sweep's range); None: all of the sweep's.
    paper_seeds: int | None = None
    #: Which reading it stands for, e.g. "authors' code (A)"; shown in the report.
    source: str = ""
    #: Whether the paper's scope runs it too (a reading the paper scope's Findings need).
    in_paper_scope: bool = False
    #: Whether its SHIV against its matched control is a claim of the domain whatever its
    #: verdict, beside SHIV's own (a reading of the comparison itself: the supervisor, the
    #: stop rule), and so checked on fresh seeds.
    always_claimed: bool = False

    @property
    def directory(self) -> str:
        return f"ablations/{self.name}"

    @property
    def has_random_control(self) -> bool:
        """Whether the ablation's sweep is followed by its own matched random control (every
        ablation of a learning-curve artifact)."""
        return kind_of(self.artifact).random_control

    @property
    def control_overrides(self) -> tuple[str, ...]:
        """The overrides its random control runs under: all but SHIV's own (``method.*``),
        which the random selector does not take."""
        return tuple(o for o in self.overrides if not _override_key(o).startswith("method."))


def _override_key(override: str) -> str:
    """The key an override sets, without Hydra's ``+``, ``++`` or ``~`` prefix."""
    return override.split("=", 1)[0].lstrip("+~")


DRIVING = (
    Ablation(
        "driving_heading_noise_3deg",
        "3 degrees of heading noise per frame (our earlier car; the paper's is noiseless)",
        "fig3_driving",
        ("domain.env.heading_noise_deg=3",),
        methods=("dagger", "shiv"),
        paper_seeds=20,
    ),
)
#: Driving-domain choices left open by the paper (the view, drawing of car
#: and road, field of view, HOG geometry, D0's extent). Each becomes an Ablation of
#: fig3_driving with methods=("dagger", "shiv"), since it changes the domain.
DRIVING_CHOICES: tuple[Ablation, ...] = (
    Ablation(
        "driving_d0_two_laps",
        "D0 of two laps (1,200 frames, the authors' code) instead of the calibrated 300",
        "fig3_driving",
        ("domain.demo_horizon=1200",),
        methods=("dagger", "shiv"),
        paper_seeds=20,
        source="authors' code",
    ),
    Ablation(
        "driving_view_heading_up",
        "frame turned with the car (heading up) instead of north up",
        "fig3_driving",
        ("domain.env.view=car",),
        methods=("dagger", "shiv"),
        paper_seeds=10,
        source="a reading of Fig. 1",
    ),
)
STANDARDISATION = tuple(
    Ablation(
        f"{artifact.split('_', 1)[1]}_standardise_frozen",
        "kernel standardisation fitted on D0 and frozen (our default until 2026-12-15; the "
        "authors' code refits on the current D)",
        artifact,
        ("domain.kernel.standardise=frozen",),
    )
    for artifact in LEARNING_CURVES
)
EPS_RULES = (
    Ablation(
        "grasping_eps_quantile_0.9",
        "eps at the 90th percentile of the training error (text: the median)",
        "fig4_grasping",
        ("method.eps=quantile:0.9",),
        source="a quantile",
    ),
    Ablation(
        "grasping_eps_code_a",
        "eps fixed at 0.45 and sigma = sigma_r = 5",
        "fig4_grasping",
        ("method.eps=0.45", "method.sigma=5", "method.sigma_r=5"),
        source="authors' code (A)",
    ),
    Ablation(
        "grasping_carve_out_code_b",
        "D_r of at most one state, the last of D (the stale loop index)",
        "fig4_grasping",
        ("method.carve_out=last_state",),
        source="authors' code (B)",
    ),
    Ablation(
        "needle_eps_quantile_0.9",
        "eps at the 90th percentile of the training error (text: the median)",
        "fig5_needle",
        ("method.eps=quantile:0.9",),
        source="a quantile",
    ),
    Ablation(
        "needle_carve_out_code_b",
        "D_r of at most one state, as the authors' grasping code (B) ran",
        "fig5_needle",
        ("method.carve_out=last_state",),
        source="authors' code (B)",
    ),
)
#: Readings of a domain's supervisor or stop rule: where labels can matter.
SUPERVISORS = (
    Ablation(
        "driving_supervisor_centre",
        "a supervisor DAgger can match: a centre-line weight of 0.25 and a look-ahead of 3 in "
        "the supervisor's objective (the supervisor calibration's best DAgger, 0.965 at "
        "iteration 6 on development tracks; the default drives the road's edge)",
        "fig3_driving",
        ("domain.env.search_centre_weight=0.25", "domain.env.search_depth=3"),
        methods=("dagger", "shiv"),
        source="the supervisor calibration's best DAgger",
        always_claimed=True,
    ),
    Ablation(
        "grasping_all_iterations",
        "every iteration run (domain.stop_cost=null; the paper stops at the first roll-out of "
        "cost 0, at D0 on 3 of the 8 trials), so SHIV and its random control get the same "
        "iterations",
        "fig4_grasping",
        ("domain.stop_cost=null",),
        methods=("dagger", "shiv"),
        source="the stop rule, measured",
        in_paper_scope=True,
        always_claimed=True,
    ),
)
TABLE1 = (
    Ablation(
        "table1_sigma_r_equals_sigma",
        "sigma_r = sigma for every sigma (our default keeps the fixed sigma_r = 200)",
        "table1_sigma_sensitivity",
        ("method.sigma_r=${method.sigma}",),
        paper_seeds=10,
        source="a reading of Table I",
    ),
)
ABLATIONS: tuple[Ablation, ...] = (
    *DRIVING,
    *DRIVING_CHOICES,
    *SUPERVISORS,
    *STANDARDISATION,
    *EPS_RULES,
    *TABLE1,
)
BY_NAME = {a.name: a for a in ABLATIONS}
COLUMNS = [
    "ablation",
    "artifact",
    "variant",
    "n_seeds",
    "level",
    "reduction",
    "ci_low",
    "ci_high",
    "final_performance",
    "labels_shiv",
    "labels_dagger",
    "d_r_fraction",
    "labels_per_sigma",
    "shiv_minus_random",
    "random_ci_low",
    "random_ci_high",
    "random_n_seeds",
    "random_verdict",
    "random_largest_open",
    "random_family",
    "random_family_size",
    "random_family_ci_low",
    "random_family_ci_high",
    "random_family_largest_open",
    "random_family_verdict",
]
#: The family-wise numbers of an ablation row (:func:`with_families`).
FAMILY_NUMBERS = (
    "random_family_size",
    "random_family_ci_low",
    "random_family_ci_high",
    "random_family_largest_open",
)
#: ``ablations_per_seed.csv``: per ablation, variant and seed, the paired difference of SHIV
#: and its matched random control the row's ``shiv_minus_random`` is computed from.
PER_SEED_COLUMNS = ["ablation", "artifact", "variant", *PAIRED_COLUMNS]
#: The family-wise verdict of a default row: the default's own reading, on all of the main
#: sweep's seeds, is the family member (``<domain>_shiv_minus_random``).
NOT_A_MEMBER = (
    "not a family member: this row is the default on the ablation's seeds; the default's "
    "claim is <domain>_shiv_minus_random on all of the sweep's seeds"
)
#: The random columns' verdict where a row's control did not run (or its runs failed).
NOT_RUN = "not run"
#: Their verdict where the control ran but normalised performance is undefined.
UNDEFINED = "undefined: C_base - C_sup is too small to normalise by"
#: Why an ablation of an artifact without a random control (Table I's) has none.
NO_CONTROL = (
    "none: the row compares SHIV's labels per sigma, not its performance at equal labels, "
    "and Table I's own sweep has no random control either"
)


def _load(directory: Path | None) -> pd.DataFrame | None:
    if directory is None:
        return None
    try:
        return load_results(directory)
    except FileNotFoundError:
        return None


def ablation_frames(
    ablation: Ablation, main_dir: Path, ablation_dir: Path
) -> tuple[pd.DataFrame | None, pd.DataFrame | None]:
    """(default, ablation) runs on the ablation's seeds, or None where runs are missing.

    The default's frame holds the main sweep's runs on those seeds, its random control
    included. The ablation's frame holds its own runs of ``ablation.methods`` and of its own
    random control, and the main sweep's runs of every other method (never the main random
    control: that one is matched to the default's SHIV, not the ablation's).
    """
    main = _load(main_dir)
    own = _load(ablation_dir)
    if main is None or own is None:
        return None, None
    own_runs = own[own["method"] != "random"] if "method" in own else own
    seeds = sorted(own_runs["seed"].unique())
    default = main[main["seed"].isin(seeds)]
    if ablation.artifact in LEARNING_CURVES:
        rerun = (*ablation.methods, "random")
        reused = default[~default["method"].isin(rerun)]
        own = pd.concat([own[own["method"].isin(rerun)], reused], ignore_index=True)
    return default.reset_index(drop=True), own.reset_index(drop=True)


def random_numbers(
    frame: pd.DataFrame, ablation: Ablation, variant: str, n_boot: int = N_BOOT
) -> dict[str, object]:
    """A row's SHIV minus its matched random control (normalised performance, paired by seed,
    mean over the online iterations, bootstrap interval over seeds), the verdict of that
    interval alone and the largest difference it leaves open.

    The default's interval draws from the main artifact's generator (the same quantity on
    the ablation's seeds, so with every seed it is the main artifact's interval); the
    ablation's from a generator of its own. The family-wise columns are filled where the
    table is written (:func:`with_families`).
    """
    nan = float("nan")
    out: dict[str, object] = {
        "shiv_minus_random": nan,
        "random_ci_low": nan,
        "random_ci_high": nan,
        "random_n_seeds": 0,
        "random_verdict": NOT_RUN,
        "random_largest_open": nan,
    }
    if not ablation.has_random_control:
        out["random_verdict"] = NO_CONTROL
        return out
    if "method" not in frame or "random" not in set(frame["method"]):
        return out
    name = (
        f"{ablation.artifact}_random"
        if variant == "default"
        else f"ablation_{ablation.name}_shiv_minus_random"
    )
    r = random_control_difference(frame, n_boot=n_boot, rng=bootstrap_rng(name))
    out.update(
        {
            "shiv_minus_random": r["difference"],
            "random_ci_low": r["ci_low"],
            "random_ci_high": r["ci_high"],
            "random_n_seeds": r["n_seeds"],
            "random_verdict": NOT_RUN
            if not r["n_seeds"]
            else UNDEFINED
            if not is_finite_number(r["difference"])
            else comparison_words(r["ci_low"], r["ci_high"], "SHIV", unit=DIFFERENCE),
            "random_largest_open": largest_open(r["ci_low"], r["ci_high"]),
        }
    )
    return out


def per_seed_numbers(frame: pd.DataFrame, ablation: Ablation, variant: str) -> pd.DataFrame:
    """The paired differences per seed behind a row's ``shiv_minus_random``
    (:data:`PER_SEED_COLUMNS`; none without a random control)."""
    if not ablation.has_random_control or "random" not in set(frame.get("method", [])):
        return pd.DataFrame(columns=PER_SEED_COLUMNS)
    table = paired_differences(frame)
    table.insert(0, "variant", variant)
    table.insert(0, "artifact", ablation.artifact)
    table.insert(0, "ablation", ablation.name)
    return table[PER_SEED_COLUMNS]


def headline_numbers(frame: pd.DataFrame, artifact: str) -> dict[str, object]:
    """The numbers an ablation row reports for ``frame`` (one variant), as the kind of
    ``artifact`` gives them
    (:meth:`shiv.experiments.artifacts.kind.ArtifactKind.ablation_numbers`)."""
    return kind_of(artifact).ablation_numbers(frame)


def ablation_table(
    main_dirs: Mapping[str, Path], ablation_dirs: Mapping[str, Path]
) -> pd.DataFrame:
    """Two rows (``default``, ``ablation``) per ablation that has runs, in registry order."""
    rows, per_seed = [], []
    for ablation in ABLATIONS:
        if ablation.name not in ablation_dirs or ablation.artifact not in main_dirs:
            continue
        default, own = ablation_frames(
            ablation, Path(main_dirs[ablation.artifact]), Path(ablation_dirs[ablation.name])
        )
        if default is None or own is None or default.empty:
            continue
        for variant, frame in (("default", default), ("ablation", own)):
            without_control = frame[frame["method"] != "random"] if "method" in frame else frame
            rows.append(
                {
                    "ablation": ablation.name,
                    "artifact": ablation.artifact,
                    "variant": variant,
                    **headline_numbers(without_control, ablation.artifact),
                    **random_numbers(frame, ablation, variant),
                }
            )
            per_seed.append(per_seed_numbers(frame, ablation, variant))
    table = pd.DataFrame(rows, columns=COLUMNS)
    table.attrs["per_seed"] = (
        pd.concat(per_seed, ignore_index=True)
        if per_seed
        else pd.DataFrame(columns=PER_SEED_COLUMNS)
    )
    return table


def with_families(table: pd.DataFrame, families: pd.DataFrame) -> pd.DataFrame:
    """``table`` with each ablation row's family-wise interval, from ``families``
    (:func:`shiv.experiments.report.families.comparison_families`): the matched-control
    family of its domain, ``random_family_verdict`` the verdict the report states. A default
    row is not a family member (:data:`NOT_A_MEMBER`). A row ``families`` does not hold keeps
    the family columns it has (``ablations.csv`` re-read without its per-seed file); one
    without any says why it has no family-wise verdict."""
    out = table.copy()
    out.attrs = dict(table.attrs)
    for column in ("random_family", "random_family_verdict"):
        out[column] = [v if isinstance(v, str) else "" for v in out.get(column, [""] * len(out))]
    for column in FAMILY_NUMBERS:
        out[column] = out[column].astype(float) if column in out else float("nan")
    by_name = families.set_index("comparison") if len(families) else None
    for i, row in out.iterrows():
        name = f"ablation_{row['ablation']}_shiv_minus_random"
        if row["variant"] == "default":
            out.loc[i, "random_family_verdict"] = NOT_A_MEMBER
        elif by_name is not None and name in by_name.index:
            f = by_name.loc[name]
            out.loc[i, "random_family"] = f["family"]
            out.loc[i, "random_family_size"] = f["family_size"]
            out.loc[i, "random_family_ci_low"] = f["family_ci_low"]
            out.loc[i, "random_family_ci_high"] = f["family_ci_high"]
            out.loc[i, "random_family_largest_open"] = f["family_largest_open"]
            out.loc[i, "random_family_verdict"] = comparison_words(
                f["family_ci_low"], f["family_ci_high"], "SHIV"
            )
        elif not out.loc[i, "random_family_verdict"]:
            out.loc[i, "random_family_verdict"] = (
                "no family-wise interval (no per-seed differences saved)"
                if is_finite_number(row["shiv_minus_random"])
                else str(row["random_verdict"])
            )
    return out


def write_ablation_table(table: pd.DataFrame, path: Path) -> Path:
    """``ablations.csv``, atomically, with each ablation row's family-wise interval; the
    per-seed differences behind its rows (``table.attrs["per_seed"]``, as
    :func:`ablation_table` leaves them) go to ``ablations_per_seed.csv`` beside it first, and
    the matched-control families are computed from those and the learning-curve artifacts'
    ``<fig>_random_per_seed.csv`` in the same folder."""
    path = Path(path)
    per_seed = table.attrs.get("per_seed")
    if per_seed is not None:
        write_csv_atomic(per_seed, path.parent / ABLATIONS_PER_SEED)
    families = comparison_families(path.parent)
    return write_csv_atomic(with_families(table, families)[COLUMNS], path)


def to_markdown(table: pd.DataFrame) -> str:
    """The REPORT's ablation table: each ablation's numbers beside the default's."""
    if table.empty:
        return "No ablation was run (`--no-ablations`, or its sweeps failed)."
    lines = [
        "| ablation | what it changes | overrides | seeds | reduction at level "
        "(default → ablation) | final normalised performance | SHIV labels "
        "| SHIV − random (matched) |",
        "|---|---|---|---:|---|---|---|---|",
    ]
    for name, pair in table.groupby("ablation", sort=False):
        ablation = BY_NAME[name]
        d = pair[pair["variant"] == "default"].iloc[0]
        a = pair[pair["variant"] == "ablation"].iloc[0]
        overrides = " ".join(f"`{o}`" for o in ablation.overrides)
        what = f"{ablation.changes} ({ablation.source})" if ablation.source else ablation.changes
        cells = kind_of(ablation.artifact).ablation_cells(d, a)
        lines.append(
            f"| {name} | {what} | {overrides} | {int(a['n_seeds'])} | {cells} {random_cell(d, a)} |"
        )
    lines += [
        "",
        "Reduction: 1 - L_SHIV / L_DAgger at the highest normalised performance both mean "
        "curves reach (capped at 0.95), 95 % bootstrap interval over seeds; the default is "
        "computed on the ablation's seeds. Methods an ablation does not re-run are reused from "
        "the main sweep. SHIV − random (matched): SHIV's normalised performance minus that of "
        "a random control asking as many states as that SHIV at every iteration of the same "
        "seed, paired by seed and averaged over the online iterations, with each "
        "comparison's 95 % bootstrap interval over seeds alone (default → ablation), then the "
        "ablation's family-wise interval (simultaneous over its domain's matched-control "
        "family: SHIV's own budget and every ablation reading) and whether, on it, the "
        "ablation's selection beats random. The default's control is the main sweep's; the "
        "ablation's is run under the ablation's overrides except SHIV's own (`method.*`), so "
        "a reading that changes the domain is compared with random on the same roll-outs.",
    ]
    return "\n".join(lines)


def _difference(row: pd.Series) -> str:
    """One variant's SHIV minus random with its interval, or why there is none."""
    unit = "normalised performance difference"
    if not is_finite_number(row.get("shiv_minus_random")):
        return str(row.get("random_verdict") or NOT_RUN)
    interval = (
        f" [{fmt(row['random_ci_low'], unit)}, {fmt(row['random_ci_high'], unit)}]"
        if is_finite_number(row.get("random_ci_low"))
        else ""
    )
    return f"{fmt(row['shiv_minus_random'], unit)}{interval}"


def _text(row: pd.Series, key: str) -> str:
    """A text cell of ``row`` ('' where absent or empty)."""
    value = row.get(key)
    return value if isinstance(value, str) else ""


def random_cell(default: pd.Series, ablated: pd.Series) -> str:
    """The table's "SHIV − random (matched)" cell: default → ablation (each interval alone),
    then the ablation's family-wise interval and its verdict; Table I's row says why it has
    no control."""
    verdict = _text(ablated, "random_family_verdict") or _text(ablated, "random_verdict")
    verdict = verdict or NOT_RUN
    if verdict == NO_CONTROL:
        return verdict
    if not is_finite_number(ablated.get("shiv_minus_random")):
        if _difference(default) == verdict:
            return f"{verdict} (both)"
        return f"{_difference(default)} → {verdict}"
    low, high = ablated.get("random_family_ci_low"), ablated.get("random_family_ci_high")
    family = (
        f"; family-wise [{fmt(low, DIFFERENCE)}, {fmt(high, DIFFERENCE)}]"
        if is_finite_number(low) and is_finite_number(high)
        else ""
    )
    return f"{_difference(default)} → {_difference(ablated)}{family}: {verdict}"


def eps_sentence(table: pd.DataFrame, artifact: str) -> str:
    """The text's eps rule beside the authors' code's behaviour, for ``artifact``'s section."""
    rows = table[
        (table["artifact"] == artifact) & table["ablation"].isin([a.name for a in EPS_RULES])
    ]
    if rows.empty:
        return ""
    default = rows[rows["variant"] == "default"].iloc[0]

    def dr(row: pd.Series) -> str:
        frac = row.get("d_r_fraction")
        text = (
            f", final normalised performance {num(row.get('final_performance'))} with "
            f"{num(row.get('labels_shiv'), 0)} labels"
        )
        return text + (f", |D_r| / |D| = {num(frac)}" if is_finite_number(frac) else "")

    parts = [
        f"the text's rule (eps = median training error) gives {describe(default)}{dr(default)}"
    ]
    for name, pair in rows.groupby("ablation", sort=False):
        ablation = BY_NAME[name]
        a = pair[pair["variant"] == "ablation"].iloc[0]
        parts.append(f"{ablation.source}, {ablation.changes}, gives {describe(a)}{dr(a)}")
    return (
        "Eps, the text against the code: "
        + "; ".join(parts)
        + " (query reduction against DAgger at its level; from the ablation table)."
    )
