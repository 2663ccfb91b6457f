"""The paper's measures, computed from tidy results (SPEC "Measures and the paper's artifacts").

- normalised performance (C_base - C) / (C_base - C_sup): C_base is the mean cost of the
  policies trained on D0 alone (iteration 0), C_sup the supervisor's mean cost, both over the
  same seeds; 1 means the policy matches the supervisor;
- learning curves: per method and iteration, mean and standard error over seeds;
- query reduction at matched performance: 1 - L_SHIV / L_DAgger, where L is the number of
  states labelled when a method's mean curve first reaches a performance threshold
  (linearly interpolated between iterations).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

RUN_KEYS = ["method", "seed"]


def pad_runs(frame: pd.DataFrame, run_keys: list[str] = RUN_KEYS) -> pd.DataFrame:
    """Extend runs that stopped early (cost reached the goal) to the longest run's length.

    A run that stops keeps its last policy, so its cost and labels stay where they were.
    """
    last = int(frame["iteration"].max())
    padded = []
    for _, run in frame.groupby(run_keys, sort=False):
        run = run.sort_values("iteration")
        missing = range(int(run["iteration"].max()) + 1, last + 1)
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


def with_performance(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with a ``performance`` column (normalised performance of each row)."""
    c_base, c_sup = normalisation_constants(frame)
    span = c_base - c_sup
    out = frame.copy()
    out["performance"] = (c_base - out["cost"]) / span if span > 0 else np.nan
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
