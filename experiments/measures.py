"""The paper's measures, computed from tidy results (SPEC "Measures and the paper's artifacts").

- normalised performance (C_base - C) / (C_base - C_sup): C_base is the mean cost of the
  policies trained on D0 alone (iteration 0), C_sup the supervisor's mean cost, both over the
  same seeds; 1 means the policy matches the supervisor;
- learning curves: per method and iteration, mean and standard error over seeds;
- query reduction at matched performance: 1 - L_SHIV / L_DAgger, where L is the number of
  states labelled when a method's mean curve first reaches a performance threshold
  (linearly interpolated between iterations);
- headline reduction (SPEC "Fidelity discipline"): the reduction at the highest normalised
  performance both mean curves reach, capped at 0.95 (:func:`headline_level`), with the level
  stated beside it; and the reduction as a function of the threshold
  (:func:`reduction_table`), so no single threshold carries the claim;
- SHIV against the random control matched to its queries per iteration
  (:func:`random_control_difference`): the paired-by-seed difference of normalised
  performance averaged over the online iterations.

Intervals are 95 % percentile bootstraps over seeds with :data:`N_BOOT` resamples drawn from
``numpy.random.default_rng(0)``, so they are the same on every call. A draw resamples whole
seeds (every method's run on a drawn seed comes with it: the methods are paired by seed) and
recomputes C_base, C_sup and the mean curves on the drawn seeds. ``scipy.stats.bootstrap`` is
not used for the curve measures: their statistic is undefined on draws where a mean curve
never reaches the level, and those draws are dropped (their share is reported) rather than
turned into a NaN interval.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from shiv.experiments.registry import PAPER_THRESHOLDS

RUN_KEYS = ["method", "seed"]
#: Bootstrap resamples of every interval in the reproduction.
N_BOOT = 1000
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


def normalisation_constants(frame: pd.DataFrame) -> tuple[float, float]:
    """(C_base, C_sup) over the seeds in ``frame``."""
    c_base = float(frame.loc[frame["iteration"] == 0, "cost"].mean())
    c_sup = float(frame.groupby("seed")["supervisor_cost"].first().mean())
    return c_base, c_sup


#: C_base - C_sup below this share of C_base is too small to normalise by: the normalised
#: curve would be noise divided by almost nothing (quick needle: 1.370 vs 1.356).
MIN_RELATIVE_SPAN = 0.05


def can_normalise(c_base: float, c_sup: float) -> bool:
    """Whether (C_base - C) / (C_base - C_sup) is meaningful: the D0 policy must be clearly
    worse than the supervisor (by more than :data:`MIN_RELATIVE_SPAN` of C_base)."""
    span = c_base - c_sup
    return bool(np.isfinite(span) and span > MIN_RELATIVE_SPAN * max(abs(c_base), 1e-12))


def with_performance(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with a ``performance`` column (normalised performance of each row); NaN
    when C_base - C_sup is too small to normalise by (:func:`can_normalise`)."""
    c_base, c_sup = normalisation_constants(frame)
    span = c_base - c_sup
    out = frame.copy()
    out["performance"] = (c_base - out["cost"]) / span if can_normalise(c_base, c_sup) else np.nan
    return out


def _se(values: pd.Series) -> float:
    return float(values.std(ddof=1) / np.sqrt(len(values))) if len(values) > 1 else 0.0


def learning_curves(frame: pd.DataFrame, group: str = "method") -> pd.DataFrame:
    """Per ``group`` value and iteration: mean and standard error of labels, cost, performance."""
    data = with_performance(pad_runs(frame))
    rows = []
    for (key, iteration), cell in data.groupby([group, "iteration"]):
        rows.append(
            {
                group: key,
                "iteration": int(iteration),
                "n_runs": len(cell),
                "states_labeled_mean": cell["states_labeled"].mean(),
                "states_labeled_se": _se(cell["states_labeled"]),
                **(
                    {
                        "supervisor_seconds_mean": cell["time_labelling_cum_s"].mean(),
                        "supervisor_seconds_se": _se(cell["time_labelling_cum_s"]),
                    }
                    if "time_labelling_cum_s" in cell
                    else {}
                ),
                "cost_mean": cell["cost"].mean(),
                "cost_se": _se(cell["cost"]),
                "performance_mean": cell["performance"].mean(),
                "performance_se": _se(cell["performance"]),
                "supervisor_cost_mean": cell["supervisor_cost"].mean(),
            }
        )
    return pd.DataFrame(rows)


def _labels_at(labels: np.ndarray, perf: np.ndarray, threshold: float) -> float:
    """Labels where ``perf`` (in iteration order) first reaches ``threshold``, interpolated."""
    for i, value in enumerate(perf):
        if value >= threshold:
            if i == 0:
                return float(labels[0])
            frac = (threshold - perf[i - 1]) / (value - perf[i - 1])
            return float(labels[i - 1] + frac * (labels[i] - labels[i - 1]))
    return float("nan")


def labels_to_reach(curve: pd.DataFrame, threshold: float) -> float:
    """States labelled when a mean curve first reaches ``threshold`` (NaN if it never does)."""
    curve = curve.sort_values("iteration")
    return _labels_at(
        curve["states_labeled_mean"].to_numpy(float),
        curve["performance_mean"].to_numpy(float),
        threshold,
    )


def query_reduction(
    curves: pd.DataFrame, threshold: float, treatment: str = "shiv", baseline: str = "dagger"
) -> dict[str, float]:
    """1 - L_treatment / L_baseline at ``threshold``, with both L (NaN if not reached)."""
    l_treat = labels_to_reach(curves[curves["method"] == treatment], threshold)
    l_base = labels_to_reach(curves[curves["method"] == baseline], threshold)
    reduction = 1.0 - l_treat / l_base if l_base > 0 else float("nan")
    return {
        "threshold": threshold,
        f"labels_{treatment}": l_treat,
        f"labels_{baseline}": l_base,
        "reduction": reduction,
    }


def _seed_grid(data: pd.DataFrame, column: str, seeds: np.ndarray) -> np.ndarray:
    """``column`` as a (seed, iteration) array for one method's padded runs; NaN if absent."""
    grid = data.pivot_table(index="seed", columns="iteration", values=column, aggfunc="mean")
    return grid.reindex(seeds).to_numpy(float)


def bootstrap_reduction(
    frame: pd.DataFrame,
    threshold: float,
    n_boot: int = 500,
    seed: int = 0,
    treatment: str = "shiv",
    baseline: str = "dagger",
) -> tuple[float, float]:
    """95 % percentile interval of the query reduction, resampling seeds (paired methods).

    Each draw resamples the seeds with replacement and recomputes C_base, C_sup and both
    methods' mean curves on the drawn seeds, as :func:`learning_curves` would on the resampled
    frame; it works on (seed, iteration) arrays because the mean normalised performance is
    linear in the mean cost, which makes a draw a few array means.
    """
    rng = np.random.default_rng(seed)
    columns = ["method", "seed", "iteration", "states_labeled", "cost", "supervisor_cost"]
    data = pad_runs(frame[columns])
    seeds = np.unique(data["seed"].to_numpy())
    base = data[data["iteration"] == 0].groupby("seed")["cost"].mean().reindex(seeds)
    sup = data.groupby("seed")["supervisor_cost"].first().reindex(seeds).to_numpy(float)
    base = base.to_numpy(float)
    grids = {
        m: (
            _seed_grid(data[data["method"] == m], "states_labeled", seeds),
            _seed_grid(data[data["method"] == m], "cost", seeds),
        )
        for m in (treatment, baseline)
    }
    draws = []
    with np.errstate(all="ignore"):
        for _ in range(n_boot):
            picked = rng.choice(len(seeds), size=len(seeds), replace=True)
            c_base, c_sup = np.nanmean(base[picked]), np.nanmean(sup[picked])
            span = c_base - c_sup
            reached = {}
            for method, (labels, cost) in grids.items():
                mean_labels = np.nanmean(labels[picked], axis=0)
                mean_cost = np.nanmean(cost[picked], axis=0)
                perf = (c_base - mean_cost) / span if span > 0 else np.full_like(mean_cost, np.nan)
                reached[method] = _labels_at(mean_labels, perf, threshold)
            l_base = reached[baseline]
            draws.append(1.0 - reached[treatment] / l_base if l_base > 0 else np.nan)
    draws = np.asarray(draws, float)
    draws = draws[np.isfinite(draws)]
    if draws.size == 0:
        return float("nan"), float("nan")
    low, high = np.percentile(draws, [2.5, 97.5])
    return float(low), float(high)


def bootstrap_mean(
    values: np.ndarray | pd.Series, n_boot: int = 1000, seed: int = 0
) -> tuple[float, float]:
    """95 % percentile interval of the mean of ``values`` (one per seed), resampling seeds.

    NaN values are dropped first; fewer than two values give (NaN, NaN). The generator is
    seeded, so the interval is the same on every call.
    """
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    if data.size < 2:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    means = data[rng.integers(0, data.size, size=(n_boot, data.size))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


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
        data = pad_runs(frame[columns])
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
                perf = (c_base - cost) / span if span > 0 else np.full_like(cost, np.nan)
                out[m] = (labels, perf)
        return out

    def draws(self, n_boot: int = N_BOOT, seed: int = 0) -> np.ndarray:
        """``n_boot`` resamples of the seed indices (rows), from a seeded generator."""
        rng = np.random.default_rng(seed)
        return rng.integers(0, self.n_seeds, size=(n_boot, self.n_seeds))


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
    l_t = _labels_at(*curves[treatment], level)
    l_b = _labels_at(*curves[baseline], level)
    red = 1.0 - l_t / l_b if np.isfinite(l_b) and l_b > 0 and np.isfinite(l_t) else float("nan")
    return l_t, l_b, red


def _percentile_interval(draws: np.ndarray) -> tuple[float, float, float]:
    """(low, high, share of finite draws) of a 95 % percentile interval; NaN if < 2 draws."""
    finite = draws[np.isfinite(draws)]
    share = finite.size / draws.size if draws.size else 0.0
    if finite.size < 2:
        return float("nan"), float("nan"), share
    low, high = np.percentile(finite, [2.5, 97.5])
    return float(low), float(high), share


def reduction_table(
    frame: pd.DataFrame,
    thresholds: tuple[float, ...] = PAPER_THRESHOLDS,
    treatment: str = "shiv",
    baseline: str = "dagger",
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> pd.DataFrame:
    """The headline reduction first (``kind`` = ``headline``, at :func:`headline_level`),
    then one row per threshold in ``thresholds`` (``kind`` = ``threshold``).

    Columns: ``kind, threshold, labels_<treatment>, labels_<baseline>, reduction, ci_low,
    ci_high, boot_defined`` (the share of bootstrap draws on which both resampled mean curves
    reach the threshold; the interval is over those draws, and NaN where the full sample's
    reduction is) and ``n_seeds``. The headline's interval keeps the level fixed at the full
    sample's.
    """
    grids = SeedGrids(frame, [treatment, baseline])
    full = grids.curves()
    level = headline_level(full, (treatment, baseline))
    levels = [("headline", level)] + [("threshold", float(t)) for t in thresholds]
    draws = np.full((n_boot, len(levels)), np.nan)
    for b, picked in enumerate(grids.draws(n_boot, seed)):
        curves = grids.curves(picked)
        for j, (_, t) in enumerate(levels):
            draws[b, j] = _reduction(curves, t, treatment, baseline)[2]
    rows = []
    for j, (kind, t) in enumerate(levels):
        l_t, l_b, red = _reduction(full, t, treatment, baseline)
        low, high, share = _percentile_interval(draws[:, j]) if np.isfinite(t) else (np.nan,) * 3
        if not np.isfinite(red):
            # No point estimate: an interval from the draws that happen to reach the level
            # would describe a quantity we do not report.
            low, high = float("nan"), float("nan")
        rows.append(
            {
                "kind": kind,
                "threshold": t,
                f"labels_{treatment}": l_t,
                f"labels_{baseline}": l_b,
                "reduction": red,
                "ci_low": low,
                "ci_high": high,
                "boot_defined": share,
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
    seed: int = 0,
) -> pd.DataFrame:
    """The reduction against the performance threshold, with its bootstrap band."""
    table = reduction_table(frame, thresholds, treatment, baseline, n_boot, seed)
    return table[table["kind"] == "threshold"].drop(columns="kind").reset_index(drop=True)


def random_control_difference(
    frame: pd.DataFrame,
    treatment: str = "shiv",
    control: str = "random",
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> dict[str, float]:
    """SHIV minus its matched random control: normalised performance, paired by seed and
    averaged over the online iterations (1..K), with a bootstrap interval over seeds.

    The control asks as many states as SHIV at every iteration of the same seed, so both
    curves sit at the same labels and the difference in performance is the whole comparison.
    Positive: SHIV's policies are closer to the supervisor for the same labels. Also returns
    both methods' mean final labels (equal up to runs that stopped early).
    """
    nan = float("nan")
    out = {
        "difference": nan,
        "ci_low": nan,
        "ci_high": nan,
        f"labels_{treatment}": nan,
        f"labels_{control}": nan,
        "n_seeds": 0,
    }
    if not {treatment, control} <= set(frame["method"].unique()):
        return out
    grids = SeedGrids(frame, [treatment, control])
    online = slice(1, None)
    with np.errstate(all="ignore"):
        gap = np.nanmean(grids.cost[control][:, online] - grids.cost[treatment][:, online], axis=1)
    paired = np.isfinite(gap)
    out["n_seeds"] = int(paired.sum())
    if not paired.any():
        return out

    def statistic(picked: np.ndarray | None) -> float:
        idx = slice(None) if picked is None else picked
        _, span = grids.span(picked)
        with np.errstate(all="ignore"):
            return float(np.nanmean(gap[idx]) / span) if span > 0 else nan

    out["difference"] = statistic(None)
    draws = np.array([statistic(p) for p in grids.draws(n_boot, seed)])
    if grids.n_seeds > 1:
        out["ci_low"], out["ci_high"], _ = _percentile_interval(draws)
    for m in (treatment, control):
        out[f"labels_{m}"] = float(np.nanmean(grids.labels[m][:, -1]))
    return out


def verdict_against(low: float, high: float, better: str, worse: str) -> str:
    """Which side of zero a 95 % interval of (better - worse) lies on, in words."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return "too few seeds for an interval"
    if low > 0:
        return f"{better} beats {worse}"
    if high < 0:
        return f"{worse} beats {better}"
    return f"no difference between {better} and {worse} is measurable"
