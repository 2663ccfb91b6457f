"""Decides the driving domain's open settings with DAgger alone: the noiseless car
(``domain.env.heading_noise_deg=0``), the north-up view (``domain.env.view``) and D0's 300
frames (``domain.demo_horizon``), each chosen by DAgger's learning curve on development
tracks 5000-5019 (docs/domains.md, "Where each default comes from"). Re-run it with
``python studies/driving_calibration.py --seeds 5000-5019 --jobs 2 --name <label> <overrides>``.

Calibrate the driving domain with DAgger alone, on development tracks (5000-5999) only.

Runs ``method=dagger`` (the paper's setting otherwise: linear SVM C = 0.01, 6 iterations,
700-frame roll-outs) on each development track for the given overrides, through
:func:`shiv.app.run.run` with Hydra's compose API (at most ``--jobs`` processes), then prints,
per iteration, the mean crashes C, the supervisor's C_sup, and the normalised performance
in two forms, each with its standard error over tracks:

- ``norm``: (C_base - C) / (C_base - C_sup) of the track means (C_base: mean iteration-0
  crashes, the policy trained on D0 alone; C_sup: the supervisor's mean crashes on the same
  tracks; C: the iteration's mean crashes); its standard error is a bootstrap over tracks.
- ``norm/track``: the same ratio per track, then averaged (tracks with C_base == C_sup
  have none and are left out, and counted). A track whose D0 policy happens to crash little
  weighs as much as one where it crashes a lot, so this one is noisier.

The evaluation seeds (0-39, 1000-1049) are refused: any seed outside 5000-5999 is.

    python studies/driving_calibration.py --seeds 5000-5019 --jobs 2 \\
        --name car_north domain.env.view=car_north domain.demo_horizon=1200

Results of each run go to ``<--out>/<--name>/seed<seed>`` (a finished run with the same
config is reused, not recomputed).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

DEV_SEEDS = range(5000, 6000)
"""Development tracks: the only ones calibration may look at."""


def parse_seeds(text: str) -> list[int]:
    """``"5000-5007"`` or ``"5000,5003,5010-5012"`` -> sorted unique seeds (all in 5000-5999)."""
    seeds: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            lo, hi = (int(v) for v in part.split("-", 1))
            seeds.update(range(lo, hi + 1))
        else:
            seeds.add(int(part))
    bad = sorted(s for s in seeds if s not in DEV_SEEDS)
    if bad:
        raise SystemExit(
            f"driving_calibration: seeds {bad} are outside the development range 5000-5999 "
            "(the evaluation seeds must not be used to choose settings)"
        )
    if not seeds:
        raise SystemExit("driving_calibration: no seeds given")
    return sorted(seeds)


def run_seed(seed: int, overrides: list[str], out_dir: str) -> pd.DataFrame:
    """One DAgger run on development track ``seed`` (in a worker process)."""
    if seed not in DEV_SEEDS:
        raise ValueError(f"seed {seed} is outside the development range 5000-5999")
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from shiv.app.config import register_configs
    from shiv.app.run import run
    from shiv.app.validation import validate

    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "domain=driving",
                "method=dagger",
                f"seed={seed}",
                "progress=false",
                "pictures=false",
                *overrides,
            ],
        )
    validate(cfg)
    if cfg.method.name != "dagger":
        raise ValueError("calibration runs DAgger only")
    return run(cfg, output_dir=out_dir)


def _se(values: pd.Series) -> float:
    return float(values.std(ddof=1) / np.sqrt(len(values))) if len(values) > 1 else np.nan


def summarise(results: pd.DataFrame, n_boot: int = 2000) -> pd.DataFrame:
    """Per-iteration mean +- SE over tracks of C, C_sup and normalised performance."""
    rows = []
    base = results[results.iteration == 0].set_index("seed")["cost"]
    sup = results.groupby("seed")["supervisor_cost"].first()
    gap = base - sup
    boot = np.random.default_rng(0).integers(0, len(base), size=(n_boot, len(base)))
    for it, grp in results.groupby("iteration"):
        c = grp.set_index("seed")["cost"].reindex(base.index)
        per_track = ((base - c) / gap)[gap != 0].dropna()
        b, s, cc = base.to_numpy(), sup.loc[base.index].to_numpy(), c.to_numpy()
        with np.errstate(divide="ignore", invalid="ignore"):
            resampled = (b[boot].mean(1) - cc[boot].mean(1)) / (b[boot].mean(1) - s[boot].mean(1))
        rows.append(
            {
                "iteration": int(it),
                "tracks": len(c),
                "C": c.mean(),
                "C_se": _se(c),
                "C_sup": s.mean(),
                "C_sup_se": _se(pd.Series(s)),
                "norm": (b.mean() - cc.mean()) / (b.mean() - s.mean()),
                "norm_se": float(np.nanstd(resampled, ddof=1)) if len(c) > 1 else np.nan,
                "norm_track": per_track.mean(),
                "norm_track_se": _se(per_track),
                "norm_tracks": len(per_track),
            }
        )
    return pd.DataFrame(rows)


def format_table(summary: pd.DataFrame) -> str:
    lines = [f"{'iter':>4} {'C':>13} {'C_sup':>12} {'norm':>15} {'norm/track':>15} {'tracks':>7}"]
    for r in summary.itertuples():
        lines.append(
            f"{r.iteration:>4} {r.C:6.2f} +- {r.C_se:4.2f} {r.C_sup:5.2f} +- {r.C_sup_se:4.2f}"
            f" {r.norm:7.3f} +- {r.norm_se:5.3f} {r.norm_track:7.3f} +- {r.norm_track_se:5.3f}"
            f" {r.norm_tracks:>3}/{r.tracks}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. domain.env.view=car")
    parser.add_argument("--seeds", default="5000-5007", help="development seeds, e.g. 5000-5019")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--name", default="default", help="sub-directory of --out for this run")
    parser.add_argument("--out", default="outputs/driving_calibration", help="results root")
    parser.add_argument("--csv", help="also write the per-iteration summary to this CSV")
    args = parser.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    for o in args.overrides:
        key = o.lstrip("+~").split("=", 1)[0]
        if key in ("method", "seed", "domain"):
            raise SystemExit(f"driving_calibration: {key} is fixed (DAgger on driving, --seeds)")
    root = Path(args.out) / args.name
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [
            pool.submit(run_seed, s, list(args.overrides), str(root / f"seed{s}")) for s in seeds
        ]
        results = pd.concat([f.result() for f in futures], ignore_index=True)
    wall = time.perf_counter() - started
    summary = summarise(results)
    print(f"setting {args.name}: {' '.join(args.overrides) or '(defaults)'}")
    print(
        f"tracks {seeds[0]}..{seeds[-1]} ({len(seeds)}), HOG dimension "
        f"{int(results.feature_dim.iloc[0])}, wall {wall:.0f} s with {args.jobs} jobs, "
        f"mean run {results.groupby('seed').wall_time_s.sum().mean():.1f} s of iterations"
    )
    print(format_table(summary))
    if args.csv:
        summary.assign(setting=args.name, overrides=" ".join(args.overrides)).to_csv(
            args.csv, index=False
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
