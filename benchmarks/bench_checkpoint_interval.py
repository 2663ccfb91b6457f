"""What the learner's checkpoint and the per-iteration ``fsync`` cost a paper-scale run (not a
test: prints figures).

Runs the same paper-scale runs through ``run(cfg)`` side by side in one process, alternating,
with ``checkpoint_every_s=0`` (a checkpoint after every iteration and each iteration's
results.csv flushed to the disk: the behaviour before the interval) and with the default
interval (30 s), and prints each run's seconds, the medians and their ratio. It also checks
that both give the same value in every column but the clocks and the config's hash.

    python benchmarks/bench_checkpoint_interval.py                  # needle and driving SHIV
    python benchmarks/bench_checkpoint_interval.py --rounds 3 --dir /work/tmp
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_module

from shiv.app.config import register_configs
from shiv.app.run import run
from shiv.app.validation import validate

#: (label, overrides): a development seed's paper-scale SHIV run in each domain it matters in.
RUNS = (
    ("needle SHIV", ["domain=needle", "method=shiv"]),
    ("driving SHIV", ["domain=driving", "method=shiv"]),
)
SETTINGS = (("every iteration", 0.0), ("default (30 s)", 30.0))


def values(frame: pd.DataFrame) -> pd.DataFrame:
    """The results but the clocks and the config's hash (no two runs share those)."""
    keep = [
        c for c in frame if not c.startswith("time_") and c not in ("wall_time_s", "config_hash")
    ]
    return frame[keep]


def timed_run(
    overrides: list[str], every_s: float, seed: int, where: Path
) -> tuple[float, pd.DataFrame]:
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                *overrides,
                f"seed={seed}",
                f"checkpoint_every_s={every_s}",
                "progress=false",
            ],
        )
    validate(cfg)
    cfg.pictures = False
    with tempfile.TemporaryDirectory(dir=where) as out:
        started = time.perf_counter()
        results = run(cfg, output_dir=out)
        return time.perf_counter() - started, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--seed", type=int, default=5003, help="a development seed (5000-5999)")
    parser.add_argument("--dir", type=Path, default=Path("outputs"), help="where runs write")
    args = parser.parse_args()
    args.dir.mkdir(parents=True, exist_ok=True)
    register_configs()
    print(f"| run | {SETTINGS[0][0]} (s) | {SETTINGS[1][0]} (s) | ratio of medians | same values |")
    print("|---|---:|---:|---:|---|")
    for label, overrides in RUNS:
        seconds: dict[float, list[float]] = {every: [] for _, every in SETTINGS}
        frames: dict[float, pd.DataFrame] = {}
        for _ in range(args.rounds):
            for _, every in SETTINGS:
                took, frames[every] = timed_run(overrides, every, args.seed, args.dir)
                seconds[every].append(took)
        before, after = (statistics.median(seconds[every]) for _, every in SETTINGS)
        same = values(frames[0.0]).equals(values(frames[30.0]))
        runs = (
            " / ".join(f"{s:.1f}" for s in seconds[0.0]),
            " / ".join(f"{s:.1f}" for s in seconds[30.0]),
        )
        cells = [f"{before:.1f} ({runs[0]})", f"{after:.1f} ({runs[1]})", f"{before / after:.2f}x"]
        print(f"| {label} | {' | '.join(cells)} | {same} |")


if __name__ == "__main__":
    main()
