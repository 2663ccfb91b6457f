"""Justifies the needle's D0 (three demonstrations) and policy (``KernelRidge``): the D0 policy
falls short of the supervisor and DAgger closes the gap (paper Fig. 5's premise). Re-run it
with ``python studies/needle_premise.py --seeds 5000 5001 5002 5003 5004 --iters 20``
(development starts).

Premise check for the needle domain (paper Fig. 5): D0-only policy vs DAgger vs supervisor.

Builds D0 from 3 demonstrations of ``demo_horizon`` steps, fits KernelRidge, rolls the
policy out, then runs DAgger (:class:`shiv.OnlineLearner` with :class:`shiv.AskAlways`:
label every visited state with the expert, aggregate, refit) and prints the final distance
per iteration, next to the supervisor's over 5 roll-outs, and the means over the seeds.

    python studies/needle_premise.py --seeds 5000 5001 5002 5003 5004 --iters 20
    python studies/needle_premise.py --seeds 5000 --iters 2 --policies rbf       # quick
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from sklearn.kernel_ridge import KernelRidge
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from shiv import AskAlways, OnlineLearner, collect_demonstrations
from shiv.domains.needle import NeedleEnv
from shiv.supervisor import supervisor_cost


def run(seed: int, make_policy, iters: int, env_kwargs: dict) -> tuple[float, list[float]]:
    """Supervisor cost and the DAgger cost curve (index 0 = the D0-only policy)."""
    env = NeedleEnv(trial_seed=seed, **env_kwargs)
    X0, U0 = collect_demonstrations(env, episodes=3, horizon=env.demo_horizon, seed=seed)
    sup = supervisor_cost(env, episodes=5, horizon=env.horizon, seed=seed)
    learner = OnlineLearner(
        env,
        make_policy(),
        AskAlways(),
        iterations=iters,
        horizon=env.horizon,
        seed=seed,
        progress=False,
    )
    return sup, [result.cost for result in learner.learn(X0, U0)]


def main() -> None:
    """Print per-setting mean curves over the given seeds."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, nargs="+", default=[5000, 5001, 5002, 5003, 5004])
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
