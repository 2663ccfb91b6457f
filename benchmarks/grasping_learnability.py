"""Learnability check of the grasping domain: DAgger with KernelRidge(kernel='rbf').

D0 = one demonstration; each iteration fits the policy, rolls it out once (beta = 0) on a
fresh target pose, labels every visited state with the supervisor, aggregates, refits
(paper Sec. V, VI-A.2). Prints the roll-out cost per iteration for each seed, with raw and
with standardised observations.

    python benchmarks/grasping_learnability.py --seeds 0 1 2 3 --iterations 8
"""

from __future__ import annotations

import argparse

import numpy as np
from sklearn.kernel_ridge import KernelRidge
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from shiv.domains.grasping import GraspingEnv


def rollout(env: GraspingEnv, act, episode_seed: int, horizon: int):
    """States, snapshots and cost of one episode driven by ``act(obs)``."""
    obs, _ = env.reset(seed=episode_seed)
    xs, snaps, us = [], [], []
    for _ in range(horizon):
        xs.append(obs)
        snaps.append(env.get_state())
        u = act(obs)
        us.append(u)
        obs, _, terminated, truncated, _ = env.step(u)
        if terminated or truncated:
            break
    return np.array(xs), snaps, np.array(us), env.episode_cost()


def dagger(seed: int, iterations: int, scaled: bool, horizon: int, **env_kwargs) -> list[float]:
    """Per-iteration roll-out costs of DAgger on trial ``seed``."""
    env = GraspingEnv(trial_seed=seed, **env_kwargs)
    x, _, u, _ = rollout(env, lambda o: env.demo_action(), 1000 * seed, horizon)
    costs = []
    for k in range(iterations):
        model = KernelRidge(kernel="rbf")
        policy = make_pipeline(StandardScaler(), model) if scaled else model
        policy.fit(x, u)
        xs, snaps, _, cost = rollout(
            env, lambda o, p=policy: p.predict(o[None])[0], 1000 * seed + k + 1, horizon
        )
        costs.append(cost)
        labels = []
        for snap in snaps:
            env.set_state(snap)
            labels.append(env.expert_action())
        x = np.vstack([x, xs])
        u = np.vstack([u, np.array(labels)])
    return costs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--horizon", type=int, default=200)
    parser.add_argument("--scaling", choices=["raw", "standardised", "both"], default="both")
    parser.add_argument("--env", nargs="*", default=[], help="GraspingEnv kwargs as key=value")
    args = parser.parse_args()
    env_kwargs = {k: float(v) for k, v in (item.split("=") for item in args.env)}
    modes = {"raw": (False,), "standardised": (True,), "both": (False, True)}[args.scaling]
    for scaled in modes:
        table = [dagger(s, args.iterations, scaled, args.horizon, **env_kwargs) for s in args.seeds]
        name = "standardised" if scaled else "raw"
        for s, costs in zip(args.seeds, table, strict=True):
            print(f"{name:12s} seed {s}: " + " ".join(f"{c:4.0f}" for c in costs))
        print(f"{name:12s} mean   : " + " ".join(f"{c:4.1f}" for c in np.mean(table, axis=0)))


if __name__ == "__main__":
    main()
