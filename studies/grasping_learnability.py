"""Justifies grasping's observation units (``domain.env.position_unit=4``,
``domain.env.joint_angle_unit=0.05``): ``KernelRidge(kernel='rbf')`` with scikit-learn's
default gamma learns from these units and nothing from raw table units and radians. Re-run it
with ``python studies/grasping_learnability.py --seeds 5000 5001 5002 5003 --iterations 7``
(development trials).

Learnability check of the grasping domain: DAgger with KernelRidge(kernel='rbf').

D0 = one demonstration; then DAgger (:class:`shiv.OnlineLearner` with
:class:`shiv.AskAlways`, paper Sec. V, VI-A.2): each iteration fits the policy, rolls it
out once (beta = 0) on a fresh target pose, labels every visited state with the supervisor,
aggregates, refits; the last iteration is evaluated only. Prints the roll-out cost per
iteration (the D0 policy first) for each seed, with raw and with standardised observations.

    python studies/grasping_learnability.py --seeds 5000 5001 5002 5003 --iterations 7
    python studies/grasping_learnability.py --seeds 5000 --iterations 2 --scaling raw  # quick
"""

from __future__ import annotations

import argparse

import numpy as np
from sklearn.kernel_ridge import KernelRidge
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from shiv import AskAlways, OnlineLearner, collect_demonstrations
from shiv.domains.grasping import GraspingEnv


def dagger(seed: int, iterations: int, scaled: bool, horizon: int, **env_kwargs) -> list[float]:
    """Per-iteration roll-out costs of DAgger on trial ``seed`` (iteration 0: D0 alone)."""
    env = GraspingEnv(trial_seed=seed, **env_kwargs)
    X0, U0 = collect_demonstrations(env, episodes=1, horizon=horizon, seed=seed)
    model = KernelRidge(kernel="rbf")
    policy = make_pipeline(StandardScaler(), model) if scaled else model
    learner = OnlineLearner(
        env, policy, AskAlways(), iterations=iterations, horizon=horizon, seed=seed, progress=False
    )
    return [result.cost for result in learner.learn(X0, U0)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, nargs="+", default=[5000, 5001, 5002, 5003])
    parser.add_argument("--iterations", type=int, default=7, help="labelled iterations")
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
