"""Tests of the grasping-in-clutter domain (shiv.domains.grasping)."""

from __future__ import annotations

import logging
import pickle

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from shiv.domains.grasping import GraspingEnv
from shiv.domains.grasping.arm import ArmGeometry, ee_pose, jacobian_transpose_step


def _run(env: GraspingEnv, steps: int, act=None) -> list[np.ndarray]:
    out = []
    for _ in range(steps):
        u = env.demo_action() if act is None else act
        obs, _, terminated, truncated, _ = env.step(u)
        out.append(obs)
        if terminated or truncated:
            break
    return out


def test_check_env_and_spaces():
    env = GraspingEnv(trial_seed=0)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (22,) and env.feature_dim == 22
    assert env.control_type == "continuous"
    assert np.allclose(env.action_space.low, [-1, -1, 0])
    assert np.allclose(env.action_space.high, [1, 1, 1])


def test_objects_at_rest_stay_at_rest():
    env = GraspingEnv(trial_seed=1)
    obs0, _ = env.reset(seed=0)
    obs = _run(env, 20, act=np.zeros(3))[-1]
    assert np.allclose(obs[:18], obs0[:18], atol=1e-9)


def test_arm_pushes_an_object():
    env = GraspingEnv(trial_seed=0)
    env.reset(seed=0)
    state = env.get_state()
    ee = env.end_effector()
    state["physics"]["pos"][1] = ee[:2] + np.array([0.0, 9.0])
    env.set_state(state)
    before = env.get_state()["physics"]["pos"][1].copy()
    _run(env, 15, act=np.array([0.0, 1.0, 0.0]))
    after = env.get_state()["physics"]["pos"][1]
    assert after[1] - before[1] > 3.0


def test_object_pushed_past_the_edge_is_knocked_off():
    env = GraspingEnv(trial_seed=0)
    env.reset(seed=0)
    state = env.get_state()
    state["physics"]["pos"][3] = [50.0, 99.5]
    state["physics"]["vel"][3] = [0.0, 30.0]
    env.set_state(state)
    _, _, _, _, info = env.step(np.zeros(3))
    assert info["knocked_off"] == 1
    assert env.episode_cost() == 11.0
    _run(env, 3, act=np.zeros(3))
    assert env.knocked_off == 1


@pytest.mark.parametrize("direction", [(1, 0), (-1, 0), (0, 1), (0, -1), (0.7, 0.7)])
def test_jacobian_transpose_moves_end_effector_in_commanded_direction(direction):
    geom = ArmGeometry()
    env = GraspingEnv(trial_seed=0)
    q = env.q_start.copy()
    q = jacobian_transpose_step(geom, q, np.array([0.0, 10.0]))
    start = ee_pose(geom, q)[:2]
    d = np.asarray(direction, dtype=float)
    for _ in range(5):
        q = jacobian_transpose_step(geom, q, 1.2 * d)
    moved = ee_pose(geom, q)[:2] - start
    cosine = moved @ d / (np.linalg.norm(moved) * np.linalg.norm(d))
    assert np.linalg.norm(moved) > 2.0 and cosine > 0.7


def test_demonstrator_succeeds_on_fixed_seed():
    env = GraspingEnv(trial_seed=0)
    env.reset(seed=0)
    _run(env, env.max_steps)
    assert env.episode_cost() == 0.0


def test_expert_opens_gripper_closed_on_nothing():
    env = GraspingEnv(trial_seed=0, expert_noise=False)
    env.reset(seed=0)
    _run(env, 5, act=np.array([0.0, 0.0, 1.0]))
    assert env.get_state()["physics"]["closure"] > 0.5
    u = env.expert_action()
    assert u[2] < 0.5


def test_get_set_state_round_trip_is_exact():
    env = GraspingEnv(trial_seed=2)
    env.reset(seed=5)
    _run(env, 40)
    snap = pickle.loads(pickle.dumps(env.get_state()))
    first = _run(env, 25)
    env.set_state(snap)
    second = _run(env, 25)
    other = GraspingEnv(trial_seed=2)
    other.set_state(snap)
    third = _run(other, 25)
    assert np.array_equal(np.array(first), np.array(second))
    assert np.array_equal(np.array(first), np.array(third))


def test_same_seeds_same_trajectory():
    runs = []
    for _ in range(2):
        env = GraspingEnv(trial_seed=4)
        env.reset(seed=11)
        runs.append(np.array(_run(env, 30)))
    assert np.array_equal(runs[0], runs[1])
    env = GraspingEnv(trial_seed=4)
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=12)
    assert not np.array_equal(a[:2], b[:2])


def test_bad_action_and_physics_failure(caplog):
    env = GraspingEnv(trial_seed=0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0, 0.0]))
    state = env.get_state()
    state["physics"]["vel"][1] = [np.nan, 0.0]
    env.set_state(state)
    with caplog.at_level(logging.WARNING):
        obs, _, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["physics_error"]
    assert np.all(np.isfinite(obs)) and "exploding" in caplog.text


def test_pictures_and_render(tmp_path):
    env = GraspingEnv(trial_seed=0, render_mode="rgb_array")
    env.reset(seed=0)
    snaps = [env.get_state()]
    for _ in range(5):
        env.step(env.demo_action())
        snaps.append(env.get_state())
    paths = env.save_rollout_pictures(snaps, tmp_path)
    assert paths and all(p.exists() and p.suffix == ".png" for p in paths)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3


def test_expert_gives_valid_control_from_arbitrary_states():
    env = GraspingEnv(trial_seed=3)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    geom = env.geom
    for _ in range(50):
        state = env.get_state()
        state["physics"]["q"] = rng.uniform(geom.joint_lower, geom.joint_upper)
        state["physics"]["closure"] = np.array(rng.uniform(0.0, 1.0))
        env.set_state(state)
        u = env.expert_action()
        assert u.shape == (3,) and np.all(np.isfinite(u))
        assert env.action_space.contains(u)
