"""The grasping world stepped through Chipmunk's C functions is the pymunk-object world's."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from shiv.domains.grasping import GraspingEnv
from shiv.domains.grasping.arm import jacobian_transpose_step, joint_points
from shiv.domains.grasping.layout import TARGET
from shiv.domains.grasping.world import DIRECT_CHIPMUNK, copy_state

pytestmark = pytest.mark.skipif(not DIRECT_CHIPMUNK, reason="this pymunk has no cffi binding")


def _steps(trial_seed: int, n: int):
    """(world, state, q_next, close) along episodes that mix the demonstrator's controls and
    random ones (pushes, grasps, boxes knocked off), each state as the env reached it."""
    env = GraspingEnv(trial_seed=trial_seed)
    env.reset(seed=trial_seed)
    rng = np.random.default_rng(trial_seed)
    for t in range(n):
        if t % 3 == 0:
            u = env.demo_action()
        else:
            u = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), float(rng.random() < 0.4)])
        u = np.clip(u, env.action_space.low, env.action_space.high)
        state = copy_state(env._phys)
        q_next = jacobian_transpose_step(
            env.geom, state["q"], u[:2] * env.speed * env.world.config.dt
        )
        yield env.world, state, q_next, bool(u[2] >= 0.5)
        _, _, terminated, truncated, _ = env.step(u)
        if terminated or truncated:
            env.reset(seed=trial_seed + 1000 + t)


def test_one_step_gives_the_pymunk_worlds_state_on_2000_states():
    cases = [case for seed in range(5000, 5010) for case in _steps(seed, 200)]
    assert sum(close for *_, close in cases) > 300
    for i, (_, state, _, _) in enumerate(cases[::10]):  # some with a box off the table
        state["fallen"][1 + i % 5] = True
    for world, state, q_next, close in cases:
        direct = world.step(state, q_next, close)
        reference = world.step_pymunk(state, q_next, close)
        assert pickle.dumps(direct) == pickle.dumps(reference)


def _trajectory(env: GraspingEnv, seed: int, steps: int):
    env.reset(seed=seed)
    out = []
    for t in range(steps):
        u = env.demo_action() if t % 2 else np.array([0.8, 0.3, float(t % 7 < 3)])
        out.append(env.step(u))
        out.append(env.get_state())
    return pickle.dumps(out)


@pytest.mark.parametrize("seed", [5010, 5011, 5012])
def test_episodes_of_200_steps_end_in_the_pymunk_worlds_state(seed):
    """Stepped through the whole env, every step's observation, reward, flags, info and the
    snapshot after it match the env whose world is the pymunk-object world."""
    direct, reference = GraspingEnv(trial_seed=seed), GraspingEnv(trial_seed=seed)
    reference.world.step = reference.world.step_pymunk
    assert _trajectory(direct, seed, 200) == _trajectory(reference, seed, 200)


def test_a_box_between_the_closing_jaws_and_a_fallen_box():
    """The jaws close on the target (the closure limit) and a box off the table is skipped."""
    env = GraspingEnv(trial_seed=5013)
    env.reset(seed=5013)
    state = copy_state(env._phys)
    q = state["q"]
    phi = float(np.sum(q))
    palm = joint_points(env.geom, q)[3]
    state["pos"][TARGET] = palm + 5.0 * np.array([np.cos(phi), np.sin(phi)])
    state["fallen"][1] = True
    for close in (True, False):
        for q_next in (q, q + 0.05):
            direct = env.world.step(state, q_next, close)
            reference = env.world.step_pymunk(state, q_next, close)
            assert pickle.dumps(direct) == pickle.dumps(reference)
    closed, _ = env.world.step(state, q, True)
    assert 0.0 < float(closed["closure"]) < 1.0 and env.world.between_jaws(closed, TARGET)
