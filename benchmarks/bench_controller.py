"""A driving roll-out's policy calls and a learner checkpoint, before and after (prints figures).

Two changes made a paper-scale driving run faster with the same results, and this script
times each against what it replaced, side by side in one process, interleaved round by
round:

1. **The controller.** ``predict`` on one state spends most of its time checking the
   input; :func:`shiv.rollout.policy_controller` does predict's arithmetic itself. One
   700-frame driving roll-out of the paper's policy (``LinearSVC(C=0.01)`` fitted on a
   demonstration) and 20 needle roll-outs of ``KernelRidge(kernel="rbf")`` fitted on 20
   demonstrations, each with ``predict`` per state and with the controller; the two are
   checked to give the same controls and cost.
2. **The checkpoint.** The learner's checkpoint written atomically with ``fsync`` (before)
   and without (after), for D of ``--states`` driving states (paper scale: 700 per
   iteration, up to 4,200 for DAgger), in ``--dir`` (default: here; a memory file system
   such as ``/tmp`` has no disk to wait for).

Figures are the median over ``--rounds`` of CPU seconds (``time.process_time``) for the
roll-out and wall seconds for the checkpoint (``fsync`` waits for the disk, not the CPU).

    python benchmarks/bench_controller.py
    python benchmarks/bench_controller.py --rounds 7 --states 4200
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from sklearn.kernel_ridge import KernelRidge
from sklearn.svm import LinearSVC

from shiv import collect_demonstrations
from shiv.atomic import write_atomic
from shiv.domains.driving import DrivingEnv
from shiv.domains.needle import NeedleEnv
from shiv.rollout import policy_controller, rollout


def predict_controller(policy):
    """The controller before: scikit-learn's ``predict`` on one state."""
    return lambda obs: policy.predict(np.asarray(obs, dtype=np.float64)[None, :])[0]


def time_rollouts(
    env, policy, horizon: int, rounds: int, repeat: int = 1
) -> dict[str, list[float]]:
    seconds: dict[str, list[float]] = {"predict": [], "controller": []}
    outcomes = {}
    for _ in range(rounds):
        for name, make in (("predict", predict_controller), ("controller", policy_controller)):
            start = time.process_time()
            for _ in range(repeat):
                trajectory = rollout(env, make(policy), horizon, seed=5000)
            seconds[name].append(time.process_time() - start)
            outcomes[name] = (trajectory.cost, np.asarray(trajectory.controls).tolist())
    if outcomes["predict"] != outcomes["controller"]:
        raise SystemExit("the two controllers drove differently: the change is not exact")
    return seconds


def time_checkpoints(
    n_states: int, n_features: int, rounds: int, directory: str
) -> dict[str, list[float]]:
    rng = np.random.default_rng(0)
    payload = {"X": rng.normal(size=(n_states, n_features)), "U": rng.integers(0, 5, n_states)}
    seconds: dict[str, list[float]] = {"fsync": [], "no fsync": []}
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        path = Path(tmp) / "checkpoint.pkl"
        for _ in range(rounds):
            for name, durable in (("fsync", True), ("no fsync", False)):
                start = time.perf_counter()
                write_atomic(
                    path,
                    lambda f: pickle.dump(payload, f, protocol=pickle.HIGHEST_PROTOCOL),
                    binary=True,
                    durable=durable,
                )
                seconds[name].append(time.perf_counter() - start)
    return seconds


def report(title: str, seconds: dict[str, list[float]], unit: str) -> None:
    (before, b), (after, a) = seconds.items()
    mb, ma = statistics.median(b), statistics.median(a)
    print(f"{title} ({unit}, median of {len(b)})")
    print(f"  {before:>12}: {mb:.3f} s")
    print(f"  {after:>12}: {ma:.3f} s   ratio before/after {mb / ma:.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--horizon", type=int, default=700, help="frames of the roll-out")
    parser.add_argument("--states", type=int, default=2100, help="states in the checkpoint")
    parser.add_argument(
        "--dir", default=".", help="where the checkpoints go (the disk the runs write to)"
    )
    args = parser.parse_args()
    env = DrivingEnv(trial_seed=5000)
    X0, U0 = collect_demonstrations(env, 1, 300, 5000)
    policy = LinearSVC(C=0.01).fit(X0, U0)
    report(
        f"one {args.horizon}-frame driving roll-out, {X0.shape[1]} features",
        time_rollouts(env, policy, args.horizon, args.rounds),
        "CPU s",
    )
    needle = NeedleEnv(trial_seed=5000)
    X0, U0 = collect_demonstrations(needle, 20, needle.horizon, 5000)
    ridge = KernelRidge(kernel="rbf").fit(X0, U0)
    report(
        f"20 needle roll-outs of {needle.horizon} steps, KernelRidge on {len(X0)} states",
        time_rollouts(needle, ridge, needle.horizon, args.rounds, repeat=20),
        "CPU s",
    )
    report(
        f"one checkpoint of {args.states} driving states",
        time_checkpoints(args.states, X0.shape[1], args.rounds, args.dir),
        "wall s",
    )


if __name__ == "__main__":
    main()
