"""Justifies the driving supervisor's look-ahead search as the paper's imperfect supervisor:
its crashes per lap against a constant and a random policy (docs/domains.md; the paper's
crashed about 5.9 times a lap), and what a query and a frame cost. Re-run it with
``python studies/driving_supervisor.py --tracks 20 --frames 1200``.

Driving domain figures: supervisor crash rate per lap over many tracks, and timings.

    python studies/driving_supervisor.py --tracks 20 --frames 1200
    python studies/driving_supervisor.py --tracks 1 --fit-sizes 1200 2500 4000

Prints crashes per lap of the search supervisor, of a constant "straight" policy and of a
uniformly random policy on the same tracks and seeds; milliseconds per simulator step, per
render + HOG frame and per supervisor query; and, with ``--fit-sizes``, LinearSVC(C=0.01)
fit times on supervisor-driven HOG data of those sizes.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sklearn.svm import LinearSVC

from shiv.domains.driving import DrivingEnv
from shiv.domains.driving.env import DrivingSnapshot


def laps_and_crashes(env: DrivingEnv, policy, frames: int, seed: int) -> tuple[float, float]:
    """Drive ``frames`` frames without computing observations (dynamics only)."""
    env.reset(seed=seed)
    for _ in range(frames):
        car, _ = env.simulator.step(env.get_state().car, policy(), env.np_random)
        env.set_state(DrivingSnapshot(car=car, rng=env.np_random.bit_generator.state))
    return env.get_state().car.progress, env.episode_cost()


def crash_rates(args: argparse.Namespace) -> None:
    policies = {
        "supervisor": lambda env: env.expert_action,
        "straight": lambda env: lambda: 1,
        "random": lambda env: lambda: int(env.np_random.integers(3)),
    }
    for name, make in policies.items():
        rates = []
        for trial in range(args.first_track, args.first_track + args.tracks):
            env = DrivingEnv(trial_seed=trial)
            laps, crashes = laps_and_crashes(env, make(env), args.frames, seed=trial)
            rates.append(crashes / laps if laps > 0 else float("inf"))
        rates = np.array(rates)
        print(
            f"{name:>10}: crashes per lap over {args.tracks} tracks x {args.frames} frames: "
            f"mean {rates.mean():.2f}, s.e. {rates.std(ddof=1) / np.sqrt(len(rates)):.2f}, "
            f"min {rates.min():.2f}, max {rates.max():.2f}",
            flush=True,
        )


def timings(frames: int = 700) -> None:
    env = DrivingEnv(trial_seed=5000)
    env.reset(seed=5000)
    car = env.get_state().car
    t = time.perf_counter()
    for _ in range(frames):
        car, _ = env.simulator.step(car, 1, env.np_random)
    sim = (time.perf_counter() - t) / frames
    env.reset(seed=5000)
    t = time.perf_counter()
    for _ in range(frames):
        env.expert_action()
    query = (time.perf_counter() - t) / frames
    env.reset(seed=5000)
    t = time.perf_counter()
    for _ in range(frames):
        env.features(env.renderer.frame(car))
    hog = (time.perf_counter() - t) / frames
    env.reset(seed=5000)
    t = time.perf_counter()
    for _ in range(frames):
        env.step(env.expert_action())
    full = time.perf_counter() - t
    print(f"feature dim {env.feature_dim}")
    print(f"supervisor query: {query * 1e3:.3f} ms")
    print(f"simulator step: {sim * 1e3:.3f} ms")
    print(f"render + pyrDown + HOG: {hog * 1e3:.3f} ms per frame")
    print(f"{frames} env.step with supervisor actions (render + HOG included): {full:.2f} s")


def fit_times(sizes: list[int]) -> None:
    env = DrivingEnv(trial_seed=0)
    obs, _ = env.reset(seed=0)
    xs, us = [], []
    for _ in range(max(sizes)):
        xs.append(obs)
        us.append(env.expert_action())
        obs, *_ = env.step(us[-1])
    X, U = np.array(xs), np.array(us)
    for n in sizes:
        t = time.perf_counter()
        LinearSVC(C=0.01).fit(X[:n], U[:n])
        print(f"LinearSVC(C=0.01) fit, n={n}, d={X.shape[1]}: {time.perf_counter() - t:.1f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tracks", type=int, default=20)
    parser.add_argument(
        "--first-track", type=int, default=5000, help="first track seed (development: 5000-5999)"
    )
    parser.add_argument("--frames", type=int, default=1200)
    parser.add_argument("--fit-sizes", type=int, nargs="*", default=[])
    args = parser.parse_args()
    crash_rates(args)
    timings()
    if args.fit_sizes:
        fit_times(args.fit_sizes)


if __name__ == "__main__":
    main()
