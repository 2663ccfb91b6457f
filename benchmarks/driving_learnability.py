"""Driving domain check: is the task learnable by a linear SVM, and does DAgger help?

For each track: D0 = the supervisor driving ``--demo-frames`` frames; fit
``LinearSVC(C=0.01)``; roll it out ``--horizon`` frames, count crashes, label every visited
state with the supervisor, aggregate, refit; repeat ``--iterations`` times (DAgger, paper
Fig. 3's premise). Also prints the supervisor's and a constant policy's crashes on the same
roll-out seeds, and timings.

    python benchmarks/driving_learnability.py --tracks 0 1 2 --iterations 4 --scale both
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import LinearSVC

from shiv.domains.driving import DrivingEnv


def rollout(env: DrivingEnv, policy, horizon: int, seed: int) -> tuple[np.ndarray, list, float]:
    """Roll ``policy(obs) -> action`` out; returns observations, snapshots and crashes."""
    obs, _ = env.reset(seed=seed)
    xs, snaps = [], []
    for _ in range(horizon):
        xs.append(obs)
        snaps.append(env.get_state())
        obs, *_ = env.step(policy(obs))
    return np.array(xs), snaps, env.episode_cost()


def make_model(scale: bool):
    svc = LinearSVC(C=0.01)
    return make_pipeline(StandardScaler(), svc) if scale else svc


def run_track(trial: int, args: argparse.Namespace, scale: bool) -> list[float]:
    env = DrivingEnv(trial_seed=trial, **args.env_kwargs)
    obs, _ = env.reset(seed=0)
    xs, us = [], []
    for _ in range(args.demo_frames):
        xs.append(obs)
        u = env.demo_action()
        us.append(u)
        obs, *_ = env.step(u)
    X, U = np.array(xs), np.array(us)
    crashes = []
    for k in range(args.iterations + 1):
        t = time.perf_counter()
        model = make_model(scale).fit(X, U)
        fit_s = time.perf_counter() - t
        Xr, snaps, cost = rollout(
            env, lambda o, m=model: int(m.predict(o[None])[0]), args.horizon, 1000 + k
        )
        crashes.append(cost)
        labels = []
        for s in snaps:
            env.set_state(s)
            labels.append(env.expert_action())
        print(
            f"  track {trial} scale={scale} iter {k}: n={len(X)} fit {fit_s:.1f}s "
            f"crashes {cost:.0f}  agreement {np.mean(model.predict(Xr) == labels):.2f}",
            flush=True,
        )
        X, U = np.vstack([X, Xr]), np.concatenate([U, labels])
    return crashes


def baselines(trial: int, args: argparse.Namespace) -> dict[str, float]:
    env = DrivingEnv(trial_seed=trial, **args.env_kwargs)
    out = {}
    out["supervisor"] = rollout(env, lambda o: env.expert_action(), args.horizon, 1000)[2]
    out["straight"] = rollout(env, lambda o: 1, args.horizon, 1000)[2]
    out["left"] = rollout(env, lambda o: 0, args.horizon, 1000)[2]
    return out


def parse_setting(item: str) -> tuple[str, object]:
    """``key=value`` -> (key, int | float | str value)."""
    key, sep, value = item.partition("=")
    if not sep:
        raise SystemExit(f"--set expects KEY=VALUE, got {item!r}")
    for kind in (int, float):
        try:
            return key, kind(value)
        except ValueError:
            pass
    return key, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tracks", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--iterations", type=int, default=4)
    parser.add_argument("--demo-frames", type=int, default=1200)
    parser.add_argument("--horizon", type=int, default=700)
    parser.add_argument("--scale", choices=["raw", "std", "both"], default="both")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="DrivingEnv keyword argument, e.g. --set road_width=6 (repeatable)",
    )
    args = parser.parse_args()
    args.env_kwargs = dict(parse_setting(item) for item in args.set)
    scales = {"raw": [False], "std": [True], "both": [False, True]}[args.scale]
    for trial in args.tracks:
        print(
            f"track {trial} baselines (crashes in {args.horizon} frames): {baselines(trial, args)}"
        )
        for scale in scales:
            c = run_track(trial, args, scale)
            print(f"track {trial} scale={scale} crashes per iteration: {c}", flush=True)


if __name__ == "__main__":
    main()
