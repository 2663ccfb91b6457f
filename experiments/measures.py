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


def labels_to_reach(curve: pd.DataFrame, threshold: float) -> float:
    """States labelled when a mean curve first reaches ``threshold`` (NaN if it never does)."""
    curve = curve.sort_values("iteration")
    labels = curve["states_labeled_mean"].to_numpy(float)
    perf = curve["performance_mean"].to_numpy(float)
    for i, value in enumerate(perf):
        if value >= threshold:
            if i == 0:
                return float(labels[0])
            frac = (threshold - perf[i - 1]) / (value - perf[i - 1])
            return float(labels[i - 1] + frac * (labels[i] - labels[i - 1]))
    return float("nan")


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


def bootstrap_reduction(
    frame: pd.DataFrame,
    threshold: float,
    n_boot: int = 500,
    seed: int = 0,
    treatment: str = "shiv",
    baseline: str = "dagger",
) -> tuple[float, float]:
    """95 % percentile interval of the query reduction, resampling seeds (paired methods)."""
    rng = np.random.default_rng(seed)
    seeds = np.unique(frame["seed"].to_numpy())
    by_seed = {s: cell for s, cell in frame.groupby("seed")}
    draws = []
    for _ in range(n_boot):
        picked = rng.choice(seeds, size=len(seeds), replace=True)
        sample = pd.concat(
            [by_seed[s].assign(seed=i) for i, s in enumerate(picked)], ignore_index=True
        )
        draws.append(
            query_reduction(learning_curves(sample), threshold, treatment, baseline)["reduction"]
        )
    draws = np.asarray(draws, float)
    draws = draws[np.isfinite(draws)]
    if draws.size == 0:
        return float("nan"), float("nan")
    low, high = np.percentile(draws, [2.5, 97.5])
    return float(low), float(high)
