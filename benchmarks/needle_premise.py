"""Premise check for the needle domain (paper Fig. 5): D0-only policy vs DAgger vs supervisor.

Builds D0 from 3 demonstrations of ``demo_horizon`` steps, fits KernelRidge, rolls the
policy out, then runs DAgger (label every visited state with the expert, aggregate,
refit) and prints the mean final distance per iteration, next to the supervisor's.

    /tmp/dev/bin/python benchmarks/needle_premise.py --seeds 0 1 2 3 4 --iters 20
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from sklearn.kernel_ridge import KernelRidge
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from shiv.domains.needle import NeedleEnv


def rollout(env: NeedleEnv, act, seed: int, steps: int) -> tuple[list, list, float]:
    """Run ``act(obs)`` for ``steps`` steps; return observations, snapshots, final cost."""
    obs, _ = env.reset(seed=seed)
    xs, snaps = [], []
    for _ in range(steps):
        snaps.append(env.get_state())
        xs.append(obs)
        obs, _, terminated, truncated, _ = env.step(act(obs))
        if terminated or truncated:
            break
    return xs, snaps, env.episode_cost()


def run(seed: int, make_policy, iters: int, env_kwargs: dict) -> tuple[float, list[float]]:
    """Supervisor cost and the DAgger cost curve (index 0 = the D0-only policy)."""
    env = NeedleEnv(trial_seed=seed, **env_kwargs)
    x0, u0 = [], []
    for d in range(3):
        obs, _ = env.reset(seed=10_000 * seed + d)
        for _ in range(env.demo_horizon):
            u = env.demo_action()
            x0.append(obs)
            u0.append(u)
            obs, *_ = env.step(u)
    sup = np.mean(
        [
            rollout(env, lambda o: env.expert_action(), 10_000 * seed + 500 + r, env.horizon)[2]
            for r in range(5)
        ]
    )
    xs, us = list(x0), list(u0)
    curve = []
    for k in range(iters + 1):
        pol = make_policy().fit(np.array(xs), np.array(us))
        vx, snaps, cost = rollout(
            env, lambda o, p=pol: p.predict(o[None])[0], 10_000 * seed + 100 + k, env.horizon
        )
        curve.append(cost)
        for s in snaps:
            env.set_state(s)
            us.append(env.expert_action())
        xs.extend(vx)
    return sup, curve


def main() -> None:
    """Print per-setting mean curves over the given seeds."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--iters", type=int, default=20)
    parser.add_argument("--policies", nargs="+", default=["linear", "rbf"])
    parser.add_argument("--env", type=json.loads, default={}, help="NeedleEnv kwargs as JSON")
    args = parser.parse_args()
    settings = {
        "linear": lambda: KernelRidge(),
        "rbf": lambda: KernelRidge(kernel="rbf"),
        "scaled-rbf": lambda: make_pipeline(StandardScaler(), KernelRidge(kernel="rbf")),
    }
    for name in args.policies:
        make = settings[name]
        sups, curves = [], []
        for seed in args.seeds:
            sup, curve = run(seed, make, args.iters, args.env)
            sups.append(sup)
            curves.append(curve)
            print(f"{name} seed {seed}: sup {sup:.3f} curve " + " ".join(f"{c:.3f}" for c in curve))
        mean = np.mean(curves, axis=0)
        print(
            f"== {name}: supervisor {np.mean(sups):.4f}; D0 policy {mean[0]:.3f}; "
            f"iters 1..: " + " ".join(f"{c:.3f}" for c in mean[1:])
        )


if __name__ == "__main__":
    main()
