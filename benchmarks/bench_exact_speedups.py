"""Issue 36's exact speed-ups, each against the code it replaced, side by side (prints figures).

Every pair runs in this one process, interleaved round by round, on the same inputs, and is
checked to give the same values (a difference stops the script):

1. **Grasping, the world.** One control step of ``TableWorld`` through Chipmunk's C functions
   (``step``) against pymunk's objects (``step_pymunk``, what every step did before), on states
   of demonstrator and random episodes; then one evaluation (10 episodes of up to 200 steps of a
   KernelRidge policy fitted on one demonstration) with the env step as it was (pymunk's
   objects, the grasp computed four times a step, a snapshot per step) and as it is.
2. **Needle, the evaluation.** One evaluation (5 episodes of 120 steps, KernelRidge fitted on
   the paper's D0 of 3 x 80 states) one episode after the other with a snapshot per step, as
   before, and in lockstep with one stacked SE(3) step, as now.
3. **The policy controller.** Building it for KernelRidge on 2,640 needle states (it checks
   itself against twelve ``predict`` calls): before, twice per iteration (the roll-out's and the
   evaluation's); now once.
4. **Driving, the frame.** The observation of 700 frames of a roll-out: the whole 250x250 frame
   rendered, pyrDown-ed and HOG-ed as before, and the 243x243 corner the HOG reads, into reused
   buffers, as now (without the memory of poses met again, whose share depends on the run:
   per-run seconds in BENCHMARKS.md).

Figures are medians over ``--rounds`` of CPU seconds of this process (``time.process_time``).

    python benchmarks/bench_exact_speedups.py
    python benchmarks/bench_exact_speedups.py --rounds 7
"""

from __future__ import annotations

import argparse
import statistics
import time
import types
from collections.abc import Callable
from typing import Any

import numpy as np
from sklearn.kernel_ridge import KernelRidge

from shiv import collect_demonstrations
from shiv.domains.driving import DrivingEnv
from shiv.domains.grasping import GraspingEnv
from shiv.domains.grasping.arm import jacobian_transpose_step
from shiv.domains.grasping.layout import TARGET
from shiv.domains.grasping.world import copy_state
from shiv.domains.needle import NeedleEnv
from shiv.evaluation import EVALUATION_OPTIONS, evaluate, evaluation_seeds
from shiv.rollout import policy_controller, rollout


def evaluate_before(env: Any, policy: Any, episodes: int, horizon: int, seed: int) -> list:
    """The evaluation before: a controller of its own, each episode a recorded roll-out."""
    act = policy_controller(policy)
    return [
        rollout(env, act, horizon, s, EVALUATION_OPTIONS).cost
        for s in evaluation_seeds(seed, episodes)
    ]


def grasping_step_before(self: GraspingEnv, action: Any) -> tuple:
    """``GraspingEnv.step`` before: the grasp of the new state computed three times."""
    u = np.asarray(action, dtype=float).reshape(-1)
    u = np.clip(u, self.action_space.low, self.action_space.high)
    before = float(self.knocked_off + 10 * (not self.world.is_grasped(self._phys)))
    displacement = u[:2] * self.speed * self.world.config.dt
    q_next = jacobian_transpose_step(self.geom, self._phys["q"], displacement)
    new, ok = self.world.step(self._phys, q_next, close=bool(u[2] >= 0.5))
    self._steps += 1
    self._broken = self._broken or not ok
    self._phys = new
    self._noise_state = self.noise.advance(self._noise_state, self.np_random)
    grasped = self.world.is_grasped(self._phys)
    self._held = self._held + 1 if grasped else 0
    terminated = (
        self._broken or self._held >= self.success_hold or bool(self._phys["fallen"][TARGET])
    )
    truncated = (not terminated) and self._steps >= self.max_steps
    reward = before - float(self.knocked_off + 10 * (not self.world.is_grasped(self._phys)))
    return self._obs(), float(reward), bool(terminated), bool(truncated), self._info()


def grasping_before(trial_seed: int) -> GraspingEnv:
    """A grasping env stepping as before: pymunk's objects, the old step."""
    env = GraspingEnv(trial_seed=trial_seed)
    env.world.step = env.world.step_pymunk
    env.step = types.MethodType(grasping_step_before, env)
    return env


def paired(
    rounds: int, before: Callable[[], Any], after: Callable[[], Any], what: str
) -> tuple[float, float]:
    """Median CPU seconds of ``before()`` and ``after()``, interleaved; their values equal."""
    seconds: dict[str, list[float]] = {"before": [], "after": []}
    values = {}
    for _ in range(rounds):
        for name, fn in (("before", before), ("after", after)):
            start = time.process_time()
            values[name] = fn()
            seconds[name].append(time.process_time() - start)
    if not _same(values["before"], values["after"]):
        raise SystemExit(f"{what}: before and after disagree, the change is not exact")
    return statistics.median(seconds["before"]), statistics.median(seconds["after"])


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def grasping_world_cases(n: int) -> list:
    env = GraspingEnv(trial_seed=5000)
    env.reset(seed=5000)
    rng = np.random.default_rng(5000)
    cases = []
    for t in range(n):
        u = env.demo_action() if t % 2 else np.array([*rng.uniform(-1, 1, 2), rng.random() < 0.4])
        u = np.clip(u, env.action_space.low, env.action_space.high)
        state = copy_state(env._phys)
        q_next = jacobian_transpose_step(env.geom, state["q"], u[:2] * env.speed * 0.1)
        cases.append((state, q_next, bool(u[2] >= 0.5)))
        _, _, terminated, truncated, _ = env.step(u)
        if terminated or truncated:
            env.reset(seed=5000 + t)
    return [env.world, cases]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    rows = []

    world, cases = grasping_world_cases(300)
    b, a = paired(
        args.rounds,
        lambda: [world.step_pymunk(*c) for c in cases],
        lambda: [world.step(*c) for c in cases],
        "grasping world step",
    )
    rows.append(("grasping: one world step (us)", 1e6 * b / len(cases), 1e6 * a / len(cases)))

    demo_env = GraspingEnv(trial_seed=5000)
    X, U = collect_demonstrations(demo_env, 1, 200, 5000)
    grasp_policy = KernelRidge(kernel="rbf").fit(X, U)
    old_env, new_env = grasping_before(5000), GraspingEnv(trial_seed=5000)
    b, a = paired(
        max(1, args.rounds // 2),
        lambda: evaluate_before(old_env, grasp_policy, 10, 200, 5000),
        lambda: list(evaluate(new_env, grasp_policy, 10, 200, 5000).costs),
        "grasping evaluation",
    )
    rows.append(("grasping: one evaluation, 10 episodes (s)", b, a))

    needle = NeedleEnv(trial_seed=5000)
    X, U = collect_demonstrations(needle, 3, 80, 5000)
    needle_policy = KernelRidge(kernel="rbf").fit(X, U)
    b, a = paired(
        args.rounds,
        lambda: evaluate_before(needle, needle_policy, 5, 120, 5000),
        lambda: list(evaluate(needle, needle_policy, 5, 120, 5000).costs),
        "needle evaluation",
    )
    rows.append(("needle: one evaluation, 5 episodes (s)", b, a))

    X, U = collect_demonstrations(needle, 22, 120, 5000)
    big = KernelRidge(kernel="rbf").fit(X, U)
    b, a = paired(
        args.rounds,
        lambda: [policy_controller(big) for _ in range(2)][-1](X[0]),
        lambda: policy_controller(big)(X[0]),
        "controller",
    )
    rows.append((f"controllers built per iteration, KernelRidge on {len(X)} states (s)", b, a))

    driving = DrivingEnv(trial_seed=5000)
    driving.OBSERVATION_MEMORY_BYTES = 0
    driving.reset(seed=5000)
    rng = np.random.default_rng(5000)
    states = []
    for _ in range(700):
        driving.step(int(rng.integers(3)))
        states.append(driving._state)

    def observe_all() -> list:
        out = []
        for state in states:
            driving._state = state
            out.append(driving._observe())
        return out

    b, a = paired(
        args.rounds,
        lambda: [driving.features(driving.renderer.frame(s)) for s in states],
        observe_all,
        "driving frame",
    )
    rows.append(("driving: one frame's observation (ms)", 1e3 * b / 700, 1e3 * a / 700))

    print(f"issue 36's exact speed-ups, CPU time, median of {args.rounds} interleaved rounds")
    print(f"{'what':<68}{'before':>10}{'after':>10}{'ratio':>8}")
    for what, before, after in rows:
        print(f"{what:<68}{before:10.4g}{after:10.4g}{before / after:7.2f}x")


if __name__ == "__main__":
    main()
