"""Justifies the grasping demonstrator as the paper's supervisor stand-in: its success rate
(cost 0), mean cost and episode length, which docs/domains.md reports. Re-run it with
``python studies/grasping_demonstrator.py --trials 5000 5001 5002 5003 --episodes 20``
(development trials).

Success rate, mean cost, episode length and speed of the grasping demonstrator/supervisor.

python studies/grasping_demonstrator.py --trials 5000 5001 5002 5003 --episodes 20
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from shiv.domains.grasping import GraspingEnv


def run(env: GraspingEnv, seed: int, expert: bool) -> tuple[float, int, float, float]:
    """Cost, length, physics seconds and total seconds of one demonstrator episode."""
    env.reset(seed=seed)
    physics = 0.0
    start = time.perf_counter()
    steps = 0
    while steps < env.max_steps:
        steps += 1
        env.get_state()
        u = env.expert_action() if expert else env.demo_action()
        t = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(u)
        physics += time.perf_counter() - t
        if terminated or truncated:
            break
    return env.episode_cost(), steps, physics, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, nargs="+", default=list(range(5000, 5004)))
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--expert", action="store_true", help="roll out expert_action()")
    args = parser.parse_args()
    rows = []
    for trial in args.trials:
        env = GraspingEnv(trial_seed=trial)
        res = np.array([run(env, 1000 * trial + e, args.expert) for e in range(args.episodes)])
        rows.append(res)
        cost, steps = res[:, 0], res[:, 1]
        physics_ms = 1e3 * res[:, 2].sum() / steps.sum()
        total_ms = 1e3 * res[:, 3].sum() / steps.sum()
        print(
            f"trial {trial}: success {np.mean(cost == 0):.2f}  mean cost {cost.mean():.2f}"
            f"  mean length {steps.mean():.0f}  physics/step {physics_ms:.2f} ms"
            f"  total/step {total_ms:.2f} ms"
        )
    res = np.vstack(rows)
    cost, steps = res[:, 0], res[:, 1]
    sem = cost.std(ddof=1) / np.sqrt(len(cost))
    print(
        f"all: success {np.mean(cost == 0):.3f}  mean cost {cost.mean():.3f} (sem {sem:.3f})"
        f"  mean length {steps.mean():.1f}  max length {steps.max():.0f}"
    )


if __name__ == "__main__":
    main()
