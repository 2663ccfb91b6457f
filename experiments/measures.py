"""The paper's measures, computed from tidy results (paper Sec. VI;
docs/reproduction.md).

- normalised performance (C_base - C) / (C_base - C_sup): C_base is the mean cost of the
  policies trained on D0 alone (iteration 0), C_sup the supervisor's mean cost, both over the
  same seeds; 1 means the policy matches the supervisor. Where the runs have evaluation
  episodes, every cost is the mean over them (``eval_cost``, C_sup ``supervisor_eval_cost``;
  :func:`measured_costs`), else the learning roll-out's (``cost``, ``supervisor_cost``); it
  is normalised only where C_base - C_sup exceeds 5 % of C_base (:func:`can_normalise`);
- learning curves: per method and iteration, mean and standard error over seeds;
- query reduction at matched performance: 1 - L_SHIV / L_DAgger, where L is the number of
  states labelled when a method's mean curve first reaches a performance threshold
  (linearly interpolated between iterations);
- headline reduction: the reduction at the highest normalised
  performance both mean curves reach, capped at 0.95 (:func:`headline_level`), with the level
  stated beside it; and the reduction as a function of the threshold
  (:func:`reduction_table`), so no single threshold carries the claim;
- SHIV against the random control matched to its queries per iteration
  (:func:`random_control_difference`): the paired-by-seed difference of normalised
  performance averaged over the online iterations.

Intervals (:func:`seed_bootstrap`, :func:`bootstrap_mean`) are 95 % percentile intervals of
``scipy.stats.bootstrap`` with :data:`N_BOOT` resamples. Each interval draws from its own
``numpy.random.Generator``, derived from the reproduction's seed :data:`BOOTSTRAP_SEED` and the
quantity's name (:func:`bootstrap_rng`), so the same runs give the same intervals whatever
else is aggregated and in whatever order. A resample draws whole seeds (every method's run on
a drawn seed comes with it: the methods are paired by seed) and recomputes C_base, C_sup and
the mean curves on the drawn seeds.

Undefined resamples. A curve measure may be undefined on a resample: at a fixed threshold, a
resampled mean curve may never reach it; a normalised measure is undefined where the
resampled C_base - C_sup is too small to normalise by (:func:`can_normalise`: not above
5 % of C_base, the rule the figures use too). Such a resample gives NaN, and is not dropped: an
interval over only the resamples that happen to be defined would describe the measure
conditioned on the data being favourable. Instead each bound takes the undefined resamples
at their least favourable: the lower bound is scipy's percentile with every undefined
resample counted below all values (-inf), the upper bound with every one counted above
(+inf). The interval is thus never narrower than any filling-in of the undefined values
would give; it equals ``scipy.stats.bootstrap``'s when every resample is defined, and there
is none (NaN) once more than 2.5 % of the resamples are undefined. The share of defined
resamples stands beside every curve interval (``boot_defined``). The headline reduction
avoids most of this by construction: its statistic is the whole headline procedure, so on
each resample the level is chosen again (the highest normalised performance both resampled
mean curves reach, capped at 0.95) and the reduction taken there; it is defined wherever
both resampled curves rise above the D0 policy, and its interval covers the variation of the
level as well as of the labels. A quantity whose full-sample value is undefined gets no
interval.

Families of comparisons. A comparison with random is computed from a per-seed table
(:func:`paired_differences`: each seed's cost gap, C_base and C_sup), which the artifacts save
beside their CSVs. Many such comparisons made at once (every selector x budget of a domain)
form a family, and :func:`simultaneous_intervals` gives the family's simultaneous 95 %
intervals from one seed bootstrap of all of them: the studentised maximum over the family
(a bootstrap-t), undefined resamples counted against every bound as above. A "no difference"
states the largest difference its interval leaves open (:func:`largest_open`).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from shiv.experiments.registry import PAPER_THRESHOLDS
from shiv.normalise import MIN_RELATIVE_SPAN as MIN_RELATIVE_SPAN
from shiv.normalise import can_normalise as can_normalise
from shiv.seeding import derive_rng

RUN_KEYS = ["method", "seed"]
#: Bootstrap resamples of every interval in the reproduction.
N_BOOT = 1000
#: The reproduction's seed: every bootstrap's generator is derived from it (:func:`bootstrap_rng`).
BOOTSTRAP_SEED = 0
#: What the report says where an interval is missing: either cause is possible.
NO_INTERVAL = "no interval: too few seeds, or undefined on more than 2.5 % of resamples"
#: The headline level is the highest normalised performance both mean curves reach, at most this.
LEVEL_CAP = 0.95
#: Thresholds of the reduction-against-threshold curve.
THRESHOLD_GRID = tuple(round(0.05 * i, 2) for i in range(1, 20))


def pad_runs(frame: pd.DataFrame, run_keys: list[str] = RUN_KEYS) -> pd.DataFrame:
    """Extend runs that stopped early (cost reached the goal) to the longest run's length.

    A run that stops keeps its last policy, so its cost and labels stay where they were.
    Where the frame says why each run ended (``ended_by``, from its manifest), only a run
    that the stop rule ended is padded: any other short run is an error naming it, since
    padding it would silently draw a different curve.
    """
    last = int(frame["iteration"].max())
    padded = []
    for key, run in frame.groupby(run_keys, sort=False):
        run = run.sort_values("iteration")
        missing = range(int(run["iteration"].max()) + 1, last + 1)
        if len(missing) and "ended_by" in run and (run["ended_by"] != "stop_cost").any():
            where = run["run_dir"].iloc[0] if "run_dir" in run else key
            raise ValueError(
                f"run {where} has {len(run)} iterations where others have {last + 1}, but it "
                f"did not stop by the stop rule (ended_by={run['ended_by'].iloc[0]}): "
                "results of different lengths cannot be averaged"
            )
        if len(missing):
            tail = pd.concat([run.iloc[[-1]]] * len(missing), ignore_index=True)
            tail["iteration"] = list(missing)
            run = pd.concat([run, tail], ignore_index=True)
        padded.append(run)
    return pd.concat(padded, ignore_index=True)


#: The evaluation columns (mean cost of pi_k over evaluation episodes apart from the learning
#: roll-out, and the supervisor's over the same start states) and the roll-out's columns they
#: replace where a run has them.
EVAL_COLUMNS = {"cost": "eval_cost", "supervisor_cost": "supervisor_eval_cost"}


def has_evaluation(frame: pd.DataFrame) -> bool:
    """Whether every row of ``frame`` carries the evaluation columns (:data:`EVAL_COLUMNS`),
    but the iterations a run evaluated by design only at its ends left out
    (``eval_iterations=ends``: iteration 0 and the last one evaluated, the others NaN; what
    reads them, Table I, reads only those)."""
    columns = list(EVAL_COLUMNS.values())
    if not all(c in frame for c in columns):
        return False
    measured = frame[columns].notna().all(axis=1)
    if "eval_iterations" in frame:
        skipped = (
            (frame["eval_iterations"] == "ends")
            & (frame["iteration"] > 0)
            & frame["eval_cost"].isna()
            & frame["supervisor_eval_cost"].notna()
        )
        measured |= skipped
    return bool(measured.all())


def measured_costs(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with ``cost`` and ``supervisor_cost`` the costs every measure is computed on.

    Where the runs have evaluation episodes (:func:`has_evaluation`), a policy's cost is its
    mean over them (``eval_cost``) and C_sup the supervisor's (``supervisor_eval_cost``), so
    C_base is iteration 0's ``eval_cost`` per seed; the learning roll-out's own columns are
    kept as ``rollout_cost`` and ``rollout_supervisor_cost``. Otherwise ``frame`` is returned
    as it is (the learning roll-out's cost). ``frame.attrs["cost_measure"]`` names the column
    used. Applying it twice changes nothing.
    """
    if frame.attrs.get("cost_measure") is not None:
        return frame
    if not has_evaluation(frame):
        out = frame.copy()
        out.attrs["cost_measure"] = "cost"
        return out
    out = frame.copy()
    for column, evaluated in EVAL_COLUMNS.items():
        out[f"rollout_{column}"] = out[column]
        out[column] = out[evaluated]
    out.attrs["cost_measure"] = "eval_cost"
    return out


def normalisation_constants(frame: pd.DataFrame) -> tuple[float, float]:
    """(C_base, C_sup) over the seeds in ``frame``, on :func:`measured_costs`' columns."""
    frame = measured_costs(frame)
    c_base = float(frame.loc[frame["iteration"] == 0, "cost"].mean())
    c_sup = float(frame.groupby("seed")["supervisor_cost"].first().mean())
    return c_base, c_sup


def with_performance(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` (on :func:`measured_costs`' columns) with a ``performance`` column, the
    normalised performance of each row; NaN when C_base - C_sup is too small to normalise by
    (:func:`can_normalise`)."""
    out = measured_costs(frame).copy()
    c_base, c_sup = normalisation_constants(out)
    span = c_base - c_sup
    out["performance"] = (c_base - out["cost"]) / span if can_normalise(c_base, c_sup) else np.nan
    return out


def standard_error(values: pd.Series) -> float:
    """Standard error of the mean (pandas' ``sem``, ddof=1); 0 for fewer than two values."""
    return float(values.sem()) if len(values) > 1 else 0.0


def learning_curves(frame: pd.DataFrame, group: str = "method") -> pd.DataFrame:
    """Per ``group`` value and iteration: mean and standard error of labels, cost, performance."""
    data = with_performance(pad_runs(measured_costs(frame)))
    no_labels = runs_without_labels(frame, group)
    task = [c for c in TASK_COLUMNS if c in data and data[c].notna().any()]
    rows = []
    for (key, iteration), cell in data.groupby([group, "iteration"]):
        rows.append(
            {
                group: key,
                "iteration": int(iteration),
                "n_runs": len(cell),
                "states_labeled_mean": cell["states_labeled"].mean(),
                "states_labeled_se": standard_error(cell["states_labeled"]),
                **(
                    {
                        "supervisor_seconds_mean": cell["time_labelling_cum_s"].mean(),
                        "supervisor_seconds_se": standard_error(cell["time_labelling_cum_s"]),
                    }
                    if "time_labelling_cum_s" in cell
                    else {}
                ),
                "cost_mean": cell["cost"].mean(),
                "cost_se": standard_error(cell["cost"]),
                "performance_mean": cell["performance"].mean(),
                "performance_se": standard_error(cell["performance"]),
                "supervisor_cost_mean": cell["supervisor_cost"].mean(),
                **{
                    f"{c}_{stat}": f(cell[c])
                    for c in task
                    for stat, f in (("mean", pd.Series.mean), ("se", standard_error))
                },
                "n_runs_without_labels": int(no_labels.get(key, 0)),
                "cost_measure": data.attrs["cost_measure"],
            }
        )
    return pd.DataFrame(rows)


#: Columns of a task's outcome besides its cost (grasping's evaluation episodes: the share
#: that succeed and the mean number of objects knocked off), averaged like the cost.
TASK_COLUMNS = ("eval_success_rate", "eval_knocked")


def runs_without_labels(frame: pd.DataFrame, group: str = "method") -> pd.Series:
    """Per ``group`` value: how many runs needed no label, because the D0 policy already
    reached the stop rule's cost (the run ended by ``stop_cost`` at iteration 0).

    Such a run is kept in every average: padded (:func:`pad_runs`) at its iteration-0 values,
    0 labels and the D0 policy's cost, for every later iteration.
    """
    if "ended_by" not in frame:
        return pd.Series(dtype=int)
    last = frame.groupby([group, "seed"]).agg(
        last=("iteration", "max"), ended_by=("ended_by", "first")
    )
    none = last[(last["last"] == 0) & (last["ended_by"] == "stop_cost")]
    return none.groupby(level=0).size()


def labels_at(labels: np.ndarray, perf: np.ndarray, threshold: float) -> float:
    """States labelled where a mean curve (``labels`` and ``perf`` in iteration order) first
    reaches ``threshold``, linearly interpolated between iterations (NaN if it never does)."""
    for i, value in enumerate(perf):
        if value >= threshold:
            if i == 0:
                return float(labels[0])
            frac = (threshold - perf[i - 1]) / (value - perf[i - 1])
            return float(labels[i - 1] + frac * (labels[i] - labels[i - 1]))
    return float("nan")


def _seed_grid(data: pd.DataFrame, column: str, seeds: np.ndarray) -> np.ndarray:
    """``column`` as a (seed, iteration) array for one method's padded runs; NaN if absent."""
    grid = data.pivot_table(index="seed", columns="iteration", values=column, aggfunc="mean")
    return grid.reindex(seeds).to_numpy(float)


def bootstrap_rng(quantity: str) -> np.random.Generator:
    """The generator of ``quantity``'s interval (its ``summary.csv`` name, or a name of the
    same kind): a stream of :data:`BOOTSTRAP_SEED` of its own (:func:`shiv.seeding.derive_rng`),
    so no interval depends on which others were drawn before it."""
    return derive_rng(BOOTSTRAP_SEED, f"bootstrap:{quantity}")


def seed_bootstrap(
    statistic: Callable[[np.ndarray], np.ndarray | float],
    n_seeds: int,
    rng: np.random.Generator,
    n_boot: int = N_BOOT,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """95 % percentile intervals of ``statistic(picked)`` over resamples of the seeds.

    ``statistic`` maps the indices of the drawn seeds (``n_seeds`` of them, with repetition)
    to a value or a vector of values, NaN where undefined; ``scipy.stats.bootstrap`` draws
    the resamples from ``rng``. Returns (low, high, share of resamples on which each value is
    defined), each of the statistic's shape as a 1-D array. An undefined resample counts
    below every value for the lower bound and above every value for the upper bound (see the
    module docstring); fewer than two seeds give no interval.
    """
    size = np.atleast_1d(np.asarray(statistic(np.arange(n_seeds)), float)).size
    if n_seeds < 2:
        return np.full(size, np.nan), np.full(size, np.nan), np.full(size, np.nan)

    def resampled(picked: np.ndarray) -> np.ndarray:
        return np.asarray(statistic(picked.astype(int)), float)

    def percentile_interval(result: Any = None) -> Any:
        """scipy's percentile interval: of fresh resamples, or of ``result``'s distribution."""
        return stats.bootstrap(
            (np.arange(n_seeds),),
            resampled,
            n_resamples=n_boot if result is None else 0,
            vectorized=False,
            confidence_level=0.95,
            method="percentile",
            bootstrap_result=result,
            rng=rng,
        )

    with warnings.catch_warnings(), np.errstate(invalid="ignore"):
        # scipy calls a distribution holding NaN "degenerate", and its standard error of one
        # holding infinities invalid; neither is used here.
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        result = percentile_interval()
        distribution = np.reshape(result.bootstrap_distribution, (size, n_boot))
        undefined = ~np.isfinite(distribution)
        bounds = []
        for fill, side in ((-np.inf, "low"), (np.inf, "high")):
            if undefined.any():
                filled = np.where(undefined, fill, distribution)
                shape = np.shape(result.bootstrap_distribution)
                completed = dataclasses.replace(
                    result, bootstrap_distribution=filled.reshape(shape)
                )
                bound = getattr(percentile_interval(completed).confidence_interval, side)
            else:
                bound = getattr(result.confidence_interval, side)
            bound = np.atleast_1d(np.asarray(bound, float))
            bounds.append(np.where(np.isfinite(bound), bound, np.nan))
    return bounds[0], bounds[1], 1.0 - undefined.mean(axis=1)


def bootstrap_mean(
    values: np.ndarray | pd.Series, rng: np.random.Generator, n_boot: int = N_BOOT
) -> tuple[float, float]:
    """95 % percentile interval of the mean of ``values`` (one per seed or track), by
    ``scipy.stats.bootstrap`` with draws from ``rng``.

    NaN values are dropped first (a track without the measure, e.g. no truly risky state);
    fewer than two values give (NaN, NaN).
    """
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    if data.size < 2:
        return float("nan"), float("nan")
    result = stats.bootstrap(
        (data,), np.mean, n_resamples=n_boot, confidence_level=0.95, method="percentile", rng=rng
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


# --- seed-resampled measures: headline reduction, reduction curve, random control ----------


class SeedGrids:
    """A learning-curve sweep as (seed, iteration) arrays per method, for fast resampling.

    ``base[s]`` is seed s's mean iteration-0 cost (the D0 policy; every method starts from
    it), ``sup[s]`` its supervisor cost; ``labels[m]`` and ``cost[m]`` are method m's padded
    runs. A draw of seeds ``picked`` gives the mean curves that :func:`learning_curves`
    would compute on the frame of those seeds.
    """

    def __init__(self, frame: pd.DataFrame, methods: list[str] | None = None) -> None:
        columns = ["method", "seed", "iteration", "states_labeled", "cost", "supervisor_cost"]
        data = pad_runs(measured_costs(frame)[columns])
        self.seeds = np.unique(data["seed"].to_numpy())
        self.methods = sorted(data["method"].unique()) if methods is None else list(methods)
        base = data[data["iteration"] == 0].groupby("seed")["cost"].mean()
        self.base = base.reindex(self.seeds).to_numpy(float)
        sup = data.groupby("seed")["supervisor_cost"].first()
        self.sup = sup.reindex(self.seeds).to_numpy(float)
        self.labels: dict[str, np.ndarray] = {}
        self.cost: dict[str, np.ndarray] = {}
        for m in self.methods:
            rows = data[data["method"] == m]
            if rows.empty:
                continue
            self.labels[m] = _seed_grid(rows, "states_labeled", self.seeds)
            self.cost[m] = _seed_grid(rows, "cost", self.seeds)

    @property
    def n_seeds(self) -> int:
        return len(self.seeds)

    def span(self, picked: np.ndarray | None = None) -> tuple[float, float]:
        """(C_base, C_base - C_sup) on the drawn seeds (all seeds if ``picked`` is None)."""
        idx = slice(None) if picked is None else picked
        with np.errstate(all="ignore"):
            c_base = float(np.nanmean(self.base[idx]))
            return c_base, c_base - float(np.nanmean(self.sup[idx]))

    def curves(self, picked: np.ndarray | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per method: (mean labels, mean normalised performance) per iteration."""
        idx = slice(None) if picked is None else picked
        c_base, span = self.span(picked)
        out = {}
        with np.errstate(all="ignore"):
            for m in self.labels:
                labels = np.nanmean(self.labels[m][idx], axis=0)
                cost = np.nanmean(self.cost[m][idx], axis=0)
                normalisable = can_normalise(c_base, c_base - span)
                perf = (c_base - cost) / span if normalisable else np.full_like(cost, np.nan)
                out[m] = (labels, perf)
        return out


def headline_level(
    curves: dict[str, tuple[np.ndarray, np.ndarray]],
    methods: tuple[str, str] = ("shiv", "dagger"),
    cap: float = LEVEL_CAP,
) -> float:
    """The highest normalised performance every one of ``methods``' mean curves reaches,
    capped at ``cap``; NaN when a curve is missing or none rises above the D0 policy (0)."""
    peaks = []
    for m in methods:
        if m not in curves:
            return float("nan")
        perf = curves[m][1]
        perf = perf[np.isfinite(perf)]
        if perf.size == 0:
            return float("nan")
        peaks.append(float(perf.max()))
    level = min(min(peaks), cap)
    return level if level > 0 else float("nan")


def _reduction(
    curves: dict[str, tuple[np.ndarray, np.ndarray]], level: float, treatment: str, baseline: str
) -> tuple[float, float, float]:
    """(L_treatment, L_baseline, 1 - L_treatment / L_baseline) at ``level``."""
    if not np.isfinite(level) or treatment not in curves or baseline not in curves:
        return float("nan"), float("nan"), float("nan")
    l_t = labels_at(*curves[treatment], level)
    l_b = labels_at(*curves[baseline], level)
    red = 1.0 - l_t / l_b if np.isfinite(l_b) and l_b > 0 and np.isfinite(l_t) else float("nan")
    return l_t, l_b, red


def reduction_table(
    frame: pd.DataFrame,
    thresholds: tuple[float, ...] = PAPER_THRESHOLDS,
    treatment: str = "shiv",
    baseline: str = "dagger",
    n_boot: int = N_BOOT,
    rng: np.random.Generator | None = None,
) -> pd.DataFrame:
    """The headline reduction first (``kind`` = ``headline``, at :func:`headline_level`),
    then one row per threshold in ``thresholds`` (``kind`` = ``threshold``).

    Columns: ``kind, threshold, labels_<treatment>, labels_<baseline>, reduction, ci_low,
    ci_high, boot_defined`` (the share of resamples on which the reduction is defined) and
    ``n_seeds``. The headline's interval re-chooses the level on every resample; at a
    threshold, a resample on which a resampled mean curve does not reach it counts against
    both bounds, and more than 2.5 % of them leave no interval (the module docstring says
    why). ``rng`` defaults to :func:`bootstrap_rng` of ``"reduction"``.
    """
    grids = SeedGrids(frame, [treatment, baseline])
    full = grids.curves()
    level = headline_level(full, (treatment, baseline))
    levels = [("headline", level)] + [("threshold", float(t)) for t in thresholds]

    def statistic(picked: np.ndarray) -> np.ndarray:
        curves = grids.curves(picked)
        head = headline_level(curves, (treatment, baseline))
        at = [head] + [t for _, t in levels[1:]]
        return np.array([_reduction(curves, t, treatment, baseline)[2] for t in at])

    lows, highs, shares = seed_bootstrap(
        statistic, grids.n_seeds, rng or bootstrap_rng("reduction"), n_boot
    )
    rows = []
    for j, (kind, t) in enumerate(levels):
        l_t, l_b, red = _reduction(full, t, treatment, baseline)
        low, high = (lows[j], highs[j]) if np.isfinite(red) else (np.nan, np.nan)
        rows.append(
            {
                "kind": kind,
                "threshold": t,
                f"labels_{treatment}": l_t,
                f"labels_{baseline}": l_b,
                "reduction": red,
                "ci_low": float(low),
                "ci_high": float(high),
                "boot_defined": float(shares[j]) if np.isfinite(t) else np.nan,
                "n_seeds": grids.n_seeds,
            }
        )
    return pd.DataFrame(rows)


def reduction_curve(
    frame: pd.DataFrame,
    thresholds: tuple[float, ...] = THRESHOLD_GRID,
    treatment: str = "shiv",
    baseline: str = "dagger",
    n_boot: int = N_BOOT,
    rng: np.random.Generator | None = None,
) -> pd.DataFrame:
    """The reduction against the performance threshold, with its bootstrap band: the
    threshold rows of :func:`reduction_table` (the figure ``<artifact>_reduction_curve``)."""
    table = reduction_table(frame, thresholds, treatment, baseline, n_boot, rng)
    return table[table["kind"] == "threshold"].drop(columns="kind").reset_index(drop=True)


def _paired(frame: pd.DataFrame, treatment: str, control: str) -> tuple[SeedGrids, pd.DataFrame]:
    """The seed grids of ``treatment`` and ``control`` and :func:`paired_differences`' table."""
    grids = SeedGrids(frame, [treatment, control])
    online = slice(1, None)
    with np.errstate(all="ignore"):
        gap = np.nanmean(grids.cost[control][:, online] - grids.cost[treatment][:, online], axis=1)
    c_base, span = grids.span()
    normalisable = can_normalise(c_base, c_base - span)
    table = pd.DataFrame(
        {
            "seed": grids.seeds,
            "difference": gap / span if normalisable else np.full(len(gap), np.nan),
            "cost_gap": gap,
            "base_cost": grids.base,
            "supervisor_cost": grids.sup,
        }
    )
    return grids, table


#: The columns of :func:`paired_differences`: one row per seed.
PAIRED_COLUMNS = ["seed", "difference", "cost_gap", "base_cost", "supervisor_cost"]


def paired_differences(
    frame: pd.DataFrame, treatment: str = "shiv", control: str = "random"
) -> pd.DataFrame:
    """Per seed, what :func:`random_control_difference` is computed from
    (:data:`PAIRED_COLUMNS`): ``cost_gap``, the control's cost minus the treatment's averaged
    over the online iterations (positive: the treatment is better; NaN where the seed has no
    pair of runs); ``base_cost`` and ``supervisor_cost``, the seed's C_base (mean iteration-0
    cost) and C_sup; and ``difference``, ``cost_gap`` over the whole sample's C_base - C_sup
    (NaN where it cannot normalise). A resample's difference (:func:`paired_difference`)
    recomputes the normalisation on the drawn seeds, so the table holds everything a seed
    bootstrap of the difference needs: saved beside an artifact, it lets the family-wise
    intervals (:func:`simultaneous_intervals`) be computed without the runs.
    """
    if not {treatment, control} <= set(frame["method"].unique()):
        return pd.DataFrame(columns=PAIRED_COLUMNS)
    return _paired(frame, treatment, control)[1][PAIRED_COLUMNS]


def paired_difference(per_seed: pd.DataFrame, picked: np.ndarray | None = None) -> float:
    """The normalised difference of a draw of seeds (positions in ``per_seed``, a table of
    :func:`paired_differences`; all seeds if None): the mean cost gap over the drawn seeds
    that have one, over C_base - C_sup on the drawn seeds; NaN where it cannot normalise."""
    return _difference_of(
        per_seed["cost_gap"].to_numpy(float),
        per_seed["base_cost"].to_numpy(float),
        per_seed["supervisor_cost"].to_numpy(float),
        picked,
    )


def _difference_of(
    gap: np.ndarray, base: np.ndarray, sup: np.ndarray, picked: np.ndarray | None
) -> float:
    idx = slice(None) if picked is None else picked
    with np.errstate(all="ignore"):
        c_base = float(np.nanmean(base[idx]))
        span = c_base - float(np.nanmean(sup[idx]))
        normalisable = can_normalise(c_base, c_base - span)
        return float(np.nanmean(gap[idx]) / span) if normalisable else float("nan")


def random_control_difference(
    frame: pd.DataFrame,
    treatment: str = "shiv",
    control: str = "random",
    n_boot: int = N_BOOT,
    rng: np.random.Generator | None = None,
) -> dict[str, float]:
    """SHIV minus its matched random control: normalised performance, paired by seed and
    averaged over the online iterations (1..K), with a bootstrap interval over seeds.

    The control asks as many states as SHIV at every iteration of the same seed, so both
    curves sit at the same labels and the difference in performance is the whole comparison.
    Positive: SHIV's policies are closer to the supervisor for the same labels. Also returns
    both methods' mean final labels (equal up to runs that stopped early) and
    ``boot_defined``, the share of resamples that can be normalised (the others count
    against both bounds; see the module docstring). ``rng`` defaults to
    :func:`bootstrap_rng` of ``"shiv_minus_random"``. The per-seed inputs are
    :func:`paired_differences`.
    """
    nan = float("nan")
    out = {
        "difference": nan,
        "ci_low": nan,
        "ci_high": nan,
        "boot_defined": nan,
        f"labels_{treatment}": nan,
        f"labels_{control}": nan,
        "n_seeds": 0,
    }
    if not {treatment, control} <= set(frame["method"].unique()):
        return out
    grids, table = _paired(frame, treatment, control)
    gap = table["cost_gap"].to_numpy(float)
    paired = np.isfinite(gap)
    out["n_seeds"] = int(paired.sum())
    if not paired.any():
        return out

    def statistic(picked: np.ndarray | None) -> float:
        return _difference_of(gap, grids.base, grids.sup, picked)

    out["difference"] = statistic(None)
    (low,), (high,), (share,) = seed_bootstrap(
        statistic, grids.n_seeds, rng or bootstrap_rng("shiv_minus_random"), n_boot
    )
    out["ci_low"], out["ci_high"], out["boot_defined"] = float(low), float(high), float(share)
    for m in (treatment, control):
        out[f"labels_{m}"] = float(np.nanmean(grids.labels[m][:, -1]))
    return out


# --- family-wise intervals: a family of comparisons on one seed bootstrap -------------------

#: The columns of :func:`simultaneous_intervals`, one row per comparison of the family.
FAMILY_COLUMNS = [
    "comparison",
    "estimate",
    "se",
    "n_seeds",
    "boot_defined",
    "alone_low",
    "alone_high",
    "in_family",
    "family_size",
    "critical",
    "family_low",
    "family_high",
]


def _resample_positions(
    draws: np.ndarray, local: np.ndarray, n: int, rng: np.random.Generator
) -> np.ndarray:
    """A comparison's drawn seeds (positions in its own table), one row per resample: the
    first ``n`` of the row's ``draws`` (positions in the family's union of seeds) that are
    among its own seeds (``local``: union position -> own position, -1 if not its seed), topped
    up from ``rng`` in the rare row that has too few. Each row is thus an ordinary bootstrap
    resample of the comparison's own seeds, and comparisons sharing seeds share their draws."""
    if (local >= 0).all() and len(local) == n:
        return local[draws[:, :n]]
    mapped = local[draws]
    hit = mapped >= 0
    take = hit & (np.cumsum(hit, axis=1) <= n)
    picked = rng.integers(0, n, size=(draws.shape[0], n))  # the top-up, used where short
    for row in range(draws.shape[0]):
        own = mapped[row, take[row]]
        picked[row, : len(own)] = own
    return picked


def _ratio_and_se(
    gap: np.ndarray, base: np.ndarray, sup: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per row of (resample, seed) arrays: the normalised difference (:func:`paired_difference`)
    and its delta-method standard error, sd(g - r d) / (sqrt(m) |C_base - C_sup|) over the m
    seeds with a gap (d = the seed's base minus supervisor cost); NaN where it cannot
    normalise."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        c_base = np.nanmean(base, axis=1)
        span = c_base - np.nanmean(sup, axis=1)
        ok = np.isfinite(span) & (span > MIN_RELATIVE_SPAN * np.maximum(np.abs(c_base), 1e-12))
        ratio = np.where(ok, np.nanmean(gap, axis=1) / span, np.nan)
        influence = (gap - ratio[:, None] * (base - sup)) / span[:, None]
        m = np.isfinite(influence).sum(axis=1)
        se = np.where(ok & (m > 1), np.nanstd(influence, axis=1, ddof=1) / np.sqrt(m), np.nan)
    return ratio, se


def simultaneous_intervals(
    members: dict[str, pd.DataFrame],
    rng: np.random.Generator,
    n_boot: int = N_BOOT,
    level: float = 0.95,
) -> pd.DataFrame:
    """Simultaneous ``level`` intervals for a family of paired comparisons with random, from
    one seed bootstrap (the studentised maximum, a bootstrap-t over the family).

    ``members`` maps each comparison's name to its per-seed table (:func:`paired_differences`'
    columns; only ``seed``, ``cost_gap``, ``base_cost`` and ``supervisor_cost`` are read). Each
    resample draws whole seeds from the union of the family's seeds, and every comparison is
    computed on the same draw: where all share their seeds, on exactly the same seeds; a
    comparison run on fewer seeds takes the first of the draws that are its own
    (:func:`_resample_positions`), so it sees an ordinary resample of its own seeds. On
    resample b, comparison j's estimate r*_bj (:func:`paired_difference`, normalisation
    recomputed on the drawn seeds) and its standard error se*_bj (delta method) give its
    studentised deviation |r*_bj - r_j| / se*_bj; T_b is the largest over the family. With c
    the ``level`` quantile of T (the ceil(level x n_boot)-th smallest), comparison j's
    simultaneous interval is r_j +- c se_j: all of them cover their true differences at once
    in about ``level`` of experiments, where per-comparison intervals would miss somewhere
    far more often. A studentised deviation (rather than one scaled by the bootstrap's own
    spread) keeps the coverage at small seed counts: with 20 seeds and 20 null comparisons,
    the bootstrap-SE version claims a difference in about 13 % of experiments, this one in
    about 3 % (tests/experiments/test_family_intervals.py).

    Undefined resamples, as per comparison (module docstring): a comparison undefined on a
    resample (it cannot normalise, or has fewer than two seeds with a gap) makes T_b infinite,
    so it counts against every bound; where more than 1 - level of the resamples are
    undefined, c is infinite and the family has no intervals. A comparison enters the family
    (``in_family``) only where it has an estimate, a standard error, and is defined on at least
    1 - (1 - level) / 2 of the resamples, the rule under which it has a per-comparison interval
    at all; one that does not has no family-wise interval and makes no claim.

    Returns one row per comparison (:data:`FAMILY_COLUMNS`): ``estimate`` (the comparison's
    value, the per-comparison code's), ``se``, ``n_seeds``, ``boot_defined``, ``alone_low`` and
    ``alone_high`` (the percentile interval of the comparison alone on the same resamples, for
    contrast), ``in_family``, ``family_size`` (members in the family), ``critical`` (c) and
    ``family_low``, ``family_high``.
    """
    names = list(members)
    union = np.array(sorted({s for t in members.values() for s in t["seed"].tolist()}))
    draws = rng.integers(0, max(len(union), 1), size=(n_boot, 4 * max(len(union), 1)))
    rows, deviations = [], []
    for name in names:
        table = members[name]
        n = len(table)
        gap, base, sup = (
            table[c].to_numpy(float) for c in ("cost_gap", "base_cost", "supervisor_cost")
        )
        estimate = paired_difference(table)  # exactly the per-comparison code's value
        se = float(_ratio_and_se(gap[None], base[None], sup[None])[1][0])
        row = dict.fromkeys(FAMILY_COLUMNS, float("nan"))
        row.update(comparison=name, estimate=estimate, se=se, n_seeds=int(np.isfinite(gap).sum()))
        row["in_family"] = False
        if n >= 2:
            local = np.full(len(union), -1)
            local[np.searchsorted(union, table["seed"].to_numpy())] = np.arange(n)
            picked = _resample_positions(draws, local, n, rng)
            star, star_se = _ratio_and_se(gap[picked], base[picked], sup[picked])
            defined = np.isfinite(star) & np.isfinite(star_se)
            row["boot_defined"] = float(defined.mean())
            tail = 100 * (1 - level) / 2
            with np.errstate(invalid="ignore"):  # inf - inf where the tail is undefined
                low = np.percentile(np.where(np.isfinite(star), star, -np.inf), tail)
                high = np.percentile(np.where(np.isfinite(star), star, np.inf), 100 - tail)
            if np.isfinite(low) and np.isfinite(high) and np.isfinite(estimate):
                row["alone_low"], row["alone_high"] = float(low), float(high)
            row["in_family"] = bool(
                np.isfinite(estimate) and np.isfinite(se) and row["boot_defined"] >= 1 - tail / 100
            )
            if row["in_family"]:
                with np.errstate(all="ignore"):
                    dev = np.abs(star - estimate) / star_se
                # A resample that gives the estimate back (seeds that all agree, so its
                # standard error is 0 too) deviates by nothing.
                same = np.isclose(star, estimate, rtol=1e-9, atol=1e-12)
                dev = np.where(same, 0.0, dev)
                deviations.append(np.where(defined & ~np.isnan(dev), dev, np.inf))
        rows.append(row)
    size = len(deviations)
    critical = float("nan")
    if size:
        worst = np.sort(np.max(deviations, axis=0))
        critical = float(worst[int(np.ceil(level * n_boot)) - 1])
    out = pd.DataFrame(rows, columns=FAMILY_COLUMNS)
    out["family_size"] = size
    out["in_family"] = out["in_family"].astype(bool)
    if size:
        out["critical"] = critical
    if size and np.isfinite(critical):
        member = out["in_family"]
        half = critical * out.loc[member, "se"]
        out.loc[member, "family_low"] = out.loc[member, "estimate"] - half
        out.loc[member, "family_high"] = out.loc[member, "estimate"] + half
    return out


def largest_open(low: float, high: float) -> float:
    """The largest difference an interval of a difference leaves open, either way:
    max(|low|, |high|), so "no difference larger than that" is what the interval rules out
    (NaN without an interval)."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return float("nan")
    return float(max(abs(low), abs(high)))


def verdict_against(low: float, high: float, better: str, worse: str) -> str:
    """Which side of zero a 95 % interval of (better - worse) lies on, in words."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return NO_INTERVAL
    if low > 0:
        return f"{better} beats {worse}"
    if high < 0:
        return f"{worse} beats {better}"
    return f"no difference between {better} and {worse} is measurable"
