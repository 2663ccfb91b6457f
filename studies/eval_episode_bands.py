"""Decided ``domain.eval_episodes`` (needle 5, driving 2, grasping 10; rule 2 of
``studies/evaluation_cuts.py``, which reads each k exactly, kept driving's 2 and may cut
grasping's to 9 once re-run under today's demonstrator): the band each number of
evaluation episodes gives a learning curve against its time, measured with DAgger and SHIV
on development seeds (docs/domains.md, "Evaluation episodes"; its table is
``studies/results/eval_episode_bands.csv``). Re-run it on saved sweeps with
``python studies/eval_episode_bands.py <sweep dir> ...``.

How much the evaluation episodes narrow a learning curve's band, measured on saved runs.

A learning curve's band is 1.96 standard errors over seeds of the mean normalised performance
per method and iteration. Runs made with ``eval_episodes=k`` carry three measurements of the
same policies, so the effect of k is read off one set of runs, side by side:

* ``rollout``: the learning roll-out's cost, one episode: what every curve used before the
  evaluation episodes;
* ``eval``: the mean over the k evaluation episodes (``eval_cost``): what the curves use now;
* ``eval_k1`` (an estimate): the band one evaluation episode would give, from the variance
  decomposition across seeds, Var_1 = Var_k + (k - 1) mean(se^2), where se is each run's
  ``eval_cost_se`` (the within-seed spread of its k episodes).

Each is normalised by its own C_base and C_sup (iteration 0's and the supervisor's mean on
the same measurement), as the figures normalise. Prints one row per sweep and method: the
mean band half-width over the online iterations under each measurement, and the ratios.

    python studies/eval_episode_bands.py outputs/bands/needle outputs/bands/driving
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from shiv.experiments.io import load_results
from shiv.experiments.measures import can_normalise, pad_runs

Z = 1.96


def _performance(frame: pd.DataFrame, cost: str, supervisor: str) -> pd.Series | None:
    """Normalised performance of each row on columns ``cost`` / ``supervisor``; None where
    the span is too small to normalise by."""
    c_base = frame.loc[frame["iteration"] == 0, cost].mean()
    c_sup = frame.groupby("seed")[supervisor].first().mean()
    if not can_normalise(c_base, c_sup):
        return None
    return (c_base - frame[cost]) / (c_base - c_sup)


def band_widths(frame: pd.DataFrame) -> pd.DataFrame:
    """Per method: the mean band half-width (normalised performance) over online iterations
    under the roll-out, the k-episode evaluation and the one-episode estimate."""
    frame = pad_runs(frame)
    rows = []
    for method, runs in frame.groupby("method"):
        k = int(runs["eval_episodes"].iloc[0]) if "eval_episodes" in runs else np.nan
        width: dict[str, float] = {}
        for name, cost, sup in (
            ("rollout", "cost", "supervisor_cost"),
            ("eval", "eval_cost", "supervisor_eval_cost"),
        ):
            perf = _performance(runs, cost, sup)
            if perf is None:
                width[name] = np.nan
                continue
            online = runs.assign(performance=perf)[runs["iteration"] >= 1]
            width[name] = float(
                online.groupby("iteration")["performance"]
                .agg(lambda v: Z * v.std(ddof=1) / np.sqrt(len(v)))
                .mean()
            )
        perf = _performance(runs, "eval_cost", "supervisor_eval_cost")
        if perf is None or not np.isfinite(k) or k < 2:
            width["eval_k1"] = np.nan
        else:
            c_base = runs.loc[runs["iteration"] == 0, "eval_cost"].mean()
            c_sup = runs.groupby("seed")["supervisor_eval_cost"].first().mean()
            span = c_base - c_sup
            online = runs.assign(performance=perf)[runs["iteration"] >= 1]
            per_iteration = []
            for _, cell in online.groupby("iteration"):
                var_k = cell["performance"].var(ddof=1)
                within = (k - 1) * float(np.mean((cell["eval_cost_se"] / span) ** 2))
                per_iteration.append(Z * np.sqrt((var_k + within) / len(cell)))
            width["eval_k1"] = float(np.mean(per_iteration))
        rows.append(
            {
                "method": method,
                "seeds": runs["seed"].nunique(),
                "eval_episodes": k,
                "band_rollout": width["rollout"],
                "band_eval_k1": width["eval_k1"],
                "band_eval": width["eval"],
                "eval_over_rollout": width["eval"] / width["rollout"],
                "eval_over_k1": width["eval"] / width["eval_k1"],
            }
        )
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweeps", nargs="+", type=Path, help="directories of saved runs")
    parser.add_argument("--csv", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    tables = []
    for sweep in args.sweeps:
        frame = load_results(sweep)
        domain = frame["domain"].iloc[0]
        tables.append(band_widths(frame).assign(domain=domain, sweep=str(sweep)))
    table = pd.concat(tables, ignore_index=True)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    if args.csv:
        table.to_csv(args.csv, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
