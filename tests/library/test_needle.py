"""Tests of the needle-insertion domain: SE(3) maths, the env contract, expert, demonstrator."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from shiv.domains.needle import NeedleEnv, se3


def _random_twist(rng: np.random.Generator, angle: float) -> np.ndarray:
    axis = rng.normal(size=3)
    return np.concatenate([rng.normal(scale=3.0, size=3), angle * axis / np.linalg.norm(axis)])


@pytest.mark.parametrize("angle_kind", ["uniform", "zero", "tiny", "near_pi", "pi"])
def test_exp_log_roundtrip_on_poses(angle_kind: str) -> None:
    rng = np.random.default_rng(0)
    draw = {
        "uniform": lambda: rng.uniform(0.0, np.pi),
        "zero": lambda: 0.0,
        "tiny": lambda: rng.uniform(0.0, 1e-7),
        "near_pi": lambda: np.pi - rng.uniform(0.0, 1e-7),
        "pi": lambda: np.pi,
    }[angle_kind]
    for _ in range(200):
        pose = se3.exp(_random_twist(rng, draw()))
        assert np.allclose(se3.exp(se3.log(pose)), pose, atol=1e-10)


def test_log_inverts_exp_for_small_twists() -> None:
    rng = np.random.default_rng(1)
    for scale in (1e-9, 1e-4, 1e-2, 0.5):
        for _ in range(100):
            xi = rng.normal(scale=scale, size=6)
            assert np.allclose(se3.log(se3.exp(xi)), xi, atol=1e-12, rtol=1e-9)


def test_exp_is_a_rigid_motion_and_matches_series() -> None:
    rng = np.random.default_rng(2)
    xi = rng.normal(size=6)
    pose = se3.exp(xi)
    rot = pose[:3, :3]
    assert np.allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(rot), 1.0)
    twist = np.zeros((4, 4))
    twist[:3, :3] = se3.hat(xi[3:])
    twist[:3, 3] = xi[:3]
    series, term = np.eye(4), np.eye(4)
    for k in range(1, 30):
        term = term @ twist / k
        series = series + term
    assert np.allclose(pose, series, atol=1e-10)
    assert np.allclose(se3.inverse(pose) @ pose, np.eye(4), atol=1e-12)


def test_se3_rejects_bad_shapes() -> None:
    with pytest.raises(ValueError, match="xi"):
        se3.exp(np.zeros(3))
    with pytest.raises(ValueError, match="4x4"):
        se3.log(np.eye(3))


def test_check_env_passes() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(NeedleEnv(trial_seed=0))


def test_spaces_and_observation() -> None:
    env = NeedleEnv(trial_seed=0)
    obs, _ = env.reset(seed=0)
    assert env.control_type == "continuous"
    assert obs.shape == (16,) and env.feature_dim == 16
    assert np.allclose(obs.reshape(4, 4), env.pose)
    assert env.action_space.shape == (6,)
    assert 2.0 < env.distance_to_goal() < 4.5


def test_expert_reaches_goal_within_horizon() -> None:
    for trial in range(3):
        env = NeedleEnv(trial_seed=trial)
        env.reset(seed=trial)
        for _ in range(env.horizon):
            _, _, terminated, truncated, _ = env.step(env.expert_action())
            assert not terminated
        assert truncated
        assert env.episode_cost() < 0.15


def test_expert_step_is_fixed_far_from_goal() -> None:
    env = NeedleEnv(trial_seed=0, label_noise_std=0.0)
    env.reset(seed=0)
    u = env.expert_action()
    assert np.isclose(np.linalg.norm(u), env.control_magnitude)
    c = env.goal_twist()
    assert np.allclose(u / np.linalg.norm(u), c / np.linalg.norm(c))


def test_demonstrations_reach_goal_and_set_the_magnitude() -> None:
    mags, finals = [], []
    env = NeedleEnv(trial_seed=0)
    for ep in range(3):
        env.reset(seed=ep)
        for _ in range(env.demo_horizon):
            u = env.demo_action()
            mags.append(np.linalg.norm(u))
            env.step(u)
        finals.append(env.episode_cost())
    assert np.mean(finals) < 0.5
    assert abs(np.mean(mags) - env.control_magnitude) < 0.15 * env.control_magnitude


def test_cost_is_final_translational_distance() -> None:
    env = NeedleEnv(trial_seed=3)
    env.reset(seed=0)
    env.step(np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.2]))
    expected = np.linalg.norm(env.pose[:3, 3] - env.goal_pose[:3, 3])
    assert np.isclose(env.episode_cost(), expected)


def test_trial_and_episode_determinism() -> None:
    def run(trial: int, seed: int) -> np.ndarray:
        env = NeedleEnv(trial_seed=trial)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for t in range(20):
            u = env.demo_action() if t % 2 else env.expert_action()
            out.append(env.step(u)[0])
        return np.array(out)

    assert np.array_equal(run(1, 5), run(1, 5))
    assert not np.allclose(run(1, 5), run(2, 5))
    assert not np.allclose(run(1, 5), run(1, 6))


def test_get_set_state_roundtrip() -> None:
    env = NeedleEnv(trial_seed=0)
    env.reset(seed=4)
    for _ in range(10):
        env.step(env.demo_action())
    snap = pickle.loads(pickle.dumps(env.get_state()))
    label, demo = env.expert_action(), env.demo_action()
    after = [env.step(env.demo_action())[0] for _ in range(5)]
    env.reset(seed=99)
    env.set_state(snap)
    assert np.array_equal(env.expert_action(), label)
    assert np.array_equal(env.demo_action(), demo)
    assert np.array_equal(np.array([env.step(env.demo_action())[0] for _ in range(5)]), after)


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="control_magnitude"):
        NeedleEnv(control_magnitude=0.0)
    with pytest.raises(ValueError, match="horizon"):
        NeedleEnv(horizon=0)
    env = NeedleEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(5))


def test_rollout_picture(tmp_path) -> None:
    env = NeedleEnv(trial_seed=0)
    env.reset(seed=0)
    states = []
    for _ in range(15):
        states.append(env.get_state())
        env.step(env.expert_action())
    paths = env.save_rollout_pictures(states, tmp_path)
    assert len(paths) == 1 and paths[0].suffix == ".png" and paths[0].stat().st_size > 1000


def test_the_picture_shows_where_the_cost_is_measured(tmp_path) -> None:
    from shiv.app.run import visited_states
    from shiv.rollout import rollout

    env = NeedleEnv(trial_seed=3, horizon=30)
    trajectory = rollout(env, lambda _obs: env.expert_action(), 30, seed=1)
    states = visited_states(trajectory)
    assert len(states) == len(trajectory) + 1
    final_tip = np.asarray(states[-1]["pose"])[:3, 3]
    assert np.linalg.norm(final_tip - env.goal_pose[:3, 3]) == pytest.approx(trajectory.cost)
    (picture,) = env.save_rollout_pictures(states, tmp_path)
    assert picture.is_file()
