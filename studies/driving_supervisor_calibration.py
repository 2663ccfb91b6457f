"""Decides the driving supervisor (``domain.env.search_centre_weight`` and
``domain.env.search_depth``) by a criterion fixed before its first run, with DAgger and random
subsampling only on fresh development tracks 5100-5139; its table is
``studies/results/driving_supervisor_candidates.csv`` and the README's "Where each default
comes from". Re-run it with ``python studies/driving_supervisor_calibration.py --jobs 2 --csv
studies/results/driving_supervisor_candidates.csv`` (finished runs are reused).

Choose the driving supervisor by a criterion fixed before any run (DAgger and random only).

The criterion, the candidates and the tie rule are written here before the first run:

* Tracks: fresh development tracks 5100-5139 (40), never used to choose anything before.
* Methods: DAgger (``method=dagger``) and random subsampling of 3 % of each roll-out
  (``method=random method.rate=0.03``); no query selector is run.
* Measure: normalised performance (C_base - C) / (C_base - C_sup) of the track means at
  iteration 6 (C_base: the D0 policy's mean crashes, iteration 0; C_sup: the supervisor's mean
  crashes; C: the mean crashes of the iteration's learning roll-out), every other setting
  the driving domain's paper-scale default.
* Criterion: DAgger's normalised performance at iteration 6 >= 0.9, and random 3 % at
  iteration 6 at least 0.15 below DAgger's.
* Candidates: the supervisor's centre-line weight ``domain.env.search_centre_weight`` in
  (0, 0.25, 0.5, 1) crossed with its look-ahead ``domain.env.search_depth`` in (1, 2, 3):
  12 settings. Today's is (0, 2).
* Choice: among the candidates that meet both, the one nearest today's, nearness being the
  number of grid steps (|weight index - 0| + |depth - 2|); ties go to the smaller look-ahead
  (the cheaper supervisor), then the smaller weight. If none meets both, today's stays.

Every candidate is run and tabled, not only the winner; candidates run nearest-first, so a
partial table holds the most relevant ones. Runs go to ``<--out>/<candidate>/<method>/
seed<seed>`` and a finished run is reused.

    nice -n 19 python studies/driving_supervisor_calibration.py --jobs 2 \\
        --csv studies/results/driving_supervisor_candidates.csv
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

TRACKS = range(5100, 5140)
WEIGHTS = (0.0, 0.25, 0.5, 1.0)
DEPTHS = (1, 2, 3)
TODAY = (0.0, 2)
METHODS = {"dagger": ["method=dagger"], "random3": ["method=random", "method.rate=0.03"]}
AT_ITERATION = 6
DAGGER_MIN = 0.9
GAP_MIN = 0.15


def nearness(candidate: tuple[float, int]) -> tuple[int, int, float]:
    """Grid steps from today's setting, then the tie rule (smaller look-ahead, weight)."""
    weight, depth = candidate
    steps = abs(WEIGHTS.index(weight) - WEIGHTS.index(TODAY[0])) + abs(depth - TODAY[1])
    return steps, depth, weight


def candidates() -> list[tuple[float, int]]:
    """Every candidate, nearest to today's first."""
    return sorted(itertools.product(WEIGHTS, DEPTHS), key=nearness)


def name_of(candidate: tuple[float, int]) -> str:
    return f"w{candidate[0]:g}_d{candidate[1]}"


def run_one(candidate: tuple[float, int], method: str, seed: int, out_dir: str) -> pd.DataFrame:
    """One run (in a worker process) through the app's plain ``run(cfg)``."""
    if seed not in TRACKS:
        raise ValueError(f"seed {seed} is not a calibration track (5100-5139)")
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from shiv.app.config import register_configs
    from shiv.app.run import run
    from shiv.app.validation import validate

    register_configs()
    GlobalHydra.instance().clear()
    weight, depth = candidate
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "domain=driving",
                f"seed={seed}",
                "progress=false",
                "pictures=false",
                f"domain.env.search_depth={depth}",
                f"domain.env.search_centre_weight={weight}",
                *METHODS[method],
            ],
        )
    validate(cfg)
    frame = run(cfg, output_dir=out_dir)
    return frame.assign(candidate=name_of(candidate), calib_method=method)


def measure(frame: pd.DataFrame) -> dict[str, float]:
    """C_base, C_sup and both methods' normalised performance at iteration 6 (track means)."""
    dagger = frame[frame.calib_method == "dagger"]
    base = dagger[dagger.iteration == 0].groupby("seed")["cost"].first()
    sup = dagger.groupby("seed")["supervisor_cost"].first()
    out = {"tracks": len(base), "C_base": base.mean(), "C_sup": sup.mean()}
    gap = base.mean() - sup.mean()
    for method in METHODS:
        rows = frame[(frame.calib_method == method) & (frame.iteration == AT_ITERATION)]
        cost = rows.groupby("seed")["cost"].first().reindex(base.index)
        out[f"C_{method}"] = cost.mean()
        out[f"norm_{method}"] = (base.mean() - cost.mean()) / gap if gap > 0 else np.nan
        out[f"tracks_{method}"] = int(cost.notna().sum())
    out["gap"] = out["norm_dagger"] - out["norm_random3"]
    out["meets"] = bool(out["norm_dagger"] >= DAGGER_MIN and out["gap"] >= GAP_MIN)
    return out


def table(frames: dict[str, pd.DataFrame]) -> pd.DataFrame:
    rows = []
    for cand in candidates():
        name = name_of(cand)
        if name not in frames:
            continue
        steps = nearness(cand)[0]
        rows.append(
            {"candidate": name, "centre_weight": cand[0], "depth": cand[1], "steps": steps}
            | measure(frames[name])
        )
    result = pd.DataFrame(rows)
    chosen = result[result.meets].sort_values(["steps", "depth", "centre_weight"]).head(1)
    result["chosen"] = result.candidate.isin(chosen.candidate)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="outputs/driving_supervisor_calibration")
    parser.add_argument("--csv", help="write the candidate table here")
    parser.add_argument("--only", nargs="*", help="candidate names to run (default: all)")
    args = parser.parse_args(argv)
    todo = [c for c in candidates() if not args.only or name_of(c) in args.only]
    started = time.perf_counter()
    frames: dict[str, pd.DataFrame] = {}
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {
            cand: [
                pool.submit(
                    run_one,
                    cand,
                    method,
                    seed,
                    str(Path(args.out) / name_of(cand) / method / f"seed{seed}"),
                )
                for method in METHODS
                for seed in TRACKS
            ]
            for cand in todo
        }
        for cand, jobs in futures.items():
            frames[name_of(cand)] = pd.concat([j.result() for j in jobs], ignore_index=True)
            result = table(frames)
            print(f"[{time.perf_counter() - started:.0f} s] {name_of(cand)} done", flush=True)
            print(result.to_string(index=False, float_format=lambda v: f"{v:.3f}"), flush=True)
            if args.csv:
                Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
                result.to_csv(args.csv, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
