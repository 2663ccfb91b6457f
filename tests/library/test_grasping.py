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


SMOOTH = dict.fromkeys(("wide_corridor", "push_while_closing", "close_ramp", "no_back_off"), True)
FIRST = dict.fromkeys(SMOOTH, False)  # the first demonstrator's rules


def _place(env: GraspingEnv, along: float, across: float, closure: float = 0.0) -> dict:
    """Physics state with the end-effector centre ``along`` behind the target on its approach
    axis and ``across`` to the side, the gripper facing radially out, jaws at ``closure``."""
    from shiv.domains.grasping.arm import inverse_kinematics, radial_heading

    env.reset(seed=0)
    state = env.get_state()
    target = state["physics"]["pos"][0]
    axis = (target - np.asarray(env.geom.base)) / np.linalg.norm(target - env.geom.base)
    side = np.array([-axis[1], axis[0]])
    xy = target - along * axis + across * side
    state["physics"]["q"] = inverse_kinematics(env.geom, tuple(xy), radial_heading(env.geom, xy))
    state["physics"]["closure"] = np.array(closure)
    env.set_state(state)
    return {"axis": axis, "phys": env.get_state()["physics"]}


def test_wide_corridor_never_sends_the_arm_back_behind_the_target():
    today = GraspingEnv(trial_seed=1, **FIRST)
    smooth = GraspingEnv(trial_seed=1, **(FIRST | {"wide_corridor": True}))
    backwards = {"today": 0, "smooth": 0}
    free = 0
    for along in (3.0, 6.0, 10.0, 14.0):
        for across in (-9.0, -6.0, -4.0, 0.0, 4.0, 6.0, 9.0):
            for name, env in (("today", today), ("smooth", smooth)):
                placed = _place(env, along, across)
                if env.reacher._caught_obstacle(placed["phys"]) is not None:
                    continue  # an obstacle between the jaws: both back off sideways
                free += 1
                u = env.reacher.action(placed["phys"])
                backwards[name] += int(float(u[:2] @ placed["axis"]) < -1e-9)
    assert free >= 40
    assert backwards["smooth"] == 0 and backwards["today"] >= 5


def test_close_ramp_is_a_function_of_where_the_target_sits_between_the_jaws():
    env = GraspingEnv(trial_seed=1, **(FIRST | {"close_ramp": True}))
    reacher, geom = env.reacher, env.geom
    depth = geom.grasp_depth  # the target at the end-effector centre: this far from the palm
    values = {}
    for along, across, closure in [(0.0, 0.0, 0.0), (0.0, 0.0, 0.9), (-2.0, 0.0, 0.0)]:
        values[(along, across, closure)] = reacher.close_command(
            _place(env, along, across, closure)["phys"]
        )
    assert values[(0.0, 0.0, 0.0)] == pytest.approx(1.0) == values[(0.0, 0.0, 0.9)]
    half = _place(env, reacher.ramp_half - depth, 0.0)["phys"]
    assert reacher.close_command(half) == pytest.approx(0.5, abs=0.02)
    assert reacher.close_command(_place(env, geom.jaw_length - depth + 1.0, 0.0)["phys"]) == 0
    assert reacher.close_command(_place(env, 0.0, 5.0)["phys"]) == 0
    between = reacher.close_command(_place(env, 0.0, 2.5)["phys"])
    assert 0.0 < between < 1.0


def test_push_while_closing_keeps_pushing_and_no_back_off_moves_on():
    today, smooth = GraspingEnv(trial_seed=1, **FIRST), GraspingEnv(trial_seed=1, **SMOOTH)
    for env, pushes in ((today, False), (smooth, True)):
        placed = _place(env, 0.0, 0.0)
        u = env.reacher.action(placed["phys"])
        assert u[2] >= 0.5
        assert (float(u[:2] @ placed["axis"]) > 0.1) == pushes
    for env, backs in ((today, True), (smooth, False)):
        placed = _place(env, 20.0, 0.0, closure=0.8)
        u = env.reacher.action(placed["phys"])
        assert u[2] < 0.5
        assert (float(u[:2] @ placed["axis"]) < 0.0) == backs


def test_every_demonstrator_succeeds_on_fixed_seed():
    for rules in (FIRST, SMOOTH):
        env = GraspingEnv(trial_seed=0, **rules)
        env.reset(seed=0)
        _run(env, env.max_steps)
        assert env.episode_cost() == 0.0


def test_default_demonstrator_is_the_calibrated_one():
    env = GraspingEnv(trial_seed=0)
    reacher = env.reacher
    assert (reacher.wide_corridor, reacher.push_while_closing, reacher.close_ramp) == (True,) * 3
    assert not reacher.no_back_off and env.stall_steps is None


def test_stall_steps_ends_an_episode_where_the_arm_stands_still():
    env = GraspingEnv(trial_seed=0, stall_steps=5)
    env.reset(seed=0)
    ends = []
    for _ in range(8):
        _, _, terminated, truncated, _ = env.step(np.zeros(3))
        ends.append((terminated, truncated))
    assert ends[:4] == [(False, False)] * 4 and ends[4] == (False, True)
    assert env.get_state()["still"] >= 5
    never = GraspingEnv(trial_seed=0)
    never.reset(seed=0)
    assert not any(never.step(np.zeros(3))[3] for _ in range(20))
    moving = GraspingEnv(trial_seed=0, stall_steps=5)
    moving.reset(seed=0)
    assert not any(moving.step(moving.demo_action())[3] for _ in range(20))
    with pytest.raises(ValueError, match="stall_steps"):
        GraspingEnv(stall_steps=0)
