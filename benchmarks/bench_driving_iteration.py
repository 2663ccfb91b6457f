"""Where a paper-scale driving run spends its time, per iteration (not a test: prints figures).

Runs ``shiv-run domain=driving method=shiv`` (any extra Hydra overrides on the command line)
through ``run(cfg)`` and prints, per iteration, the learner's own timings (policy fit,
roll-out, selector fit, selector scoring, supervisor labels). The roll-out is then split into
simulation and render + HOG by timing both on 700 frames of the same track.

    python benchmarks/bench_driving_iteration.py                    # paper scale, seed 0
    python benchmarks/bench_driving_iteration.py scale=quick seed=3
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np
from hydra import compose, initialize_config_module

from shiv.app.config import register_configs
from shiv.app.run import build_env, run
from shiv.app.validation import validate

PHASES = ["policy_fit", "rollout", "selector_fit", "selector_score", "supervisor"]


def per_frame_split(cfg, frames: int = 700) -> tuple[float, float]:
    """Seconds per frame of simulation alone and of render + pyrDown + HOG alone."""
    env = build_env(cfg)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    states = []
    start = time.perf_counter()
    state = env.get_state().car
    for _ in range(frames):
        state, _ = env.simulator.step(state, int(rng.integers(3)), env.np_random)
        states.append(state)
    simulate = (time.perf_counter() - start) / frames
    start = time.perf_counter()
    for state in states:
        env.features(env.renderer.frame(state))
    features = (time.perf_counter() - start) / frames
    return simulate, features


def main(overrides: list[str]) -> None:
    register_configs()
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        cfg = compose("config", overrides=["domain=driving", "method=shiv", *overrides])
    validate(cfg)
    with tempfile.TemporaryDirectory() as out:
        cfg.pictures = False
        started = time.perf_counter()
        results = run(cfg, output_dir=out)
        total = time.perf_counter() - started
    simulate, features = per_frame_split(cfg)
    columns = ["iteration", "n_train", "states_labeled", *(f"time_{p}_s" for p in PHASES)]
    table = results[columns + ["wall_time_s"]].rename(
        columns={f"time_{p}_s": p for p in PHASES} | {"wall_time_s": "iteration_total"}
    )
    print(f"driving, method={cfg.method.name}, policy={cfg.policy.name}, seed={cfg.seed}")
    print(f"feature dim {int(results['feature_dim'].iloc[0])}; whole run {total:.1f} s")
    print(table.round(2).to_string(index=False))
    print(
        f"roll-out split per frame: simulate {1e3 * simulate:.3f} ms, "
        f"render + pyrDown + HOG {1e3 * features:.3f} ms "
        f"({cfg.horizon} frames: {cfg.horizon * simulate:.2f} s + {cfg.horizon * features:.2f} s)"
    )
    sums = table[PHASES].sum()
    print("totals over the run (s): " + ", ".join(f"{p} {sums[p]:.1f}" for p in PHASES))


if __name__ == "__main__":
    main(sys.argv[1:])
