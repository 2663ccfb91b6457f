"""Tests of the driving domain (paper Sec. VI-A.1)."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from shiv.domains.driving import DrivingEnv
from shiv.domains.driving.features import HogFeatures
from shiv.domains.driving.simulator import CarSimulator
from shiv.domains.driving.track import convex_hull, generate_track


@pytest.fixture(scope="module")
def env() -> DrivingEnv:
    return DrivingEnv(trial_seed=3, render_mode="rgb_array")


def drive(env: DrivingEnv, policy, frames: int, seed: int) -> tuple[list, list]:
    obs, _ = env.reset(seed=seed)
    observations, states = [obs], [env.get_state()]
    for _ in range(frames):
        obs, *_ = env.step(policy())
        observations.append(obs)
        states.append(env.get_state())
    return observations, states


def test_check_env(env: DrivingEnv) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env)
    assert env.control_type == "discrete"
    assert env.action_space.n == 3
    assert env.render().shape == (250, 250, 3)


def test_convex_hull_drops_interior_and_collinear_points() -> None:
    pts = np.array([[0, 0], [2, 0], [1, 0], [2, 2], [0, 2], [1, 1]], dtype=float)
    hull = convex_hull(pts)
    assert {tuple(p) for p in hull} == {(0, 0), (2, 0), (2, 2), (0, 2)}


@pytest.mark.parametrize("seed", range(20))
def test_tracks_have_five_to_seven_edges(seed: int) -> None:
    track = generate_track(np.random.default_rng(seed))
    assert 5 <= track.n_edges <= 7
    assert track.perimeter == pytest.approx(600.0)


def test_track_is_fixed_by_trial_seed() -> None:
    a, b, c = DrivingEnv(trial_seed=7), DrivingEnv(trial_seed=7), DrivingEnv(trial_seed=8)
    np.testing.assert_array_equal(a.track.vertices, b.track.vertices)
    assert a.track.vertices.shape != c.track.vertices.shape or not np.allclose(
        a.track.vertices, c.track.vertices
    )


def test_crash_is_counted_and_car_put_back_on_road(env: DrivingEnv) -> None:
    env.reset(seed=0)
    crashed_at = None
    for t in range(200):
        _, reward, terminated, _, info = env.step(0)
        assert not terminated
        if info["crashed"]:
            crashed_at = t
            break
    assert crashed_at is not None, "turning left all the time must leave the road"
    assert reward == -1.0 and info["crashes"] == 1 and env.episode_cost() == 1.0
    st = env.get_state().car
    proj = env.track.project(np.array([st.x, st.y]))
    assert proj.distance[0] < 1e-9, "put back on the centre line"
    assert abs(np.angle(np.exp(1j * (st.heading - env.track.headings[proj.segment[0]])))) < 1e-9
    env.reset(seed=0)
    assert env.episode_cost() == 0.0


def test_lap_progress_counts_laps(env: DrivingEnv) -> None:
    _, states = drive(env, env.expert_action, 300, seed=0)
    assert 0.4 < states[-1].car.progress < 0.6


AUTHORS_HOG = dict(win_size=32, block_size=16, block_stride=8, cell_size=8, nbins=9)


@pytest.mark.parametrize(
    ("kwargs", "dim", "compact_dim"),
    [({}, 27_225, 2_025), (AUTHORS_HOG, 46_656, 7_056)],
)
def test_hog_dimension(kwargs: dict, dim: int, compact_dim: int) -> None:
    frame = np.random.default_rng(0).integers(0, 256, (250, 250, 3), dtype=np.uint8)
    full = HogFeatures(render_size=250, compact=False, **kwargs)
    assert full.dim == full.descriptor_dim == dim
    assert full(frame).shape == (dim,)
    compact = HogFeatures(render_size=250, **kwargs)
    assert compact.descriptor_dim == dim and compact.dim == compact_dim
    assert compact(frame).shape == (compact_dim,)
    assert compact.multiplicity.sum() == dim


@pytest.mark.parametrize("kwargs", [{}, AUTHORS_HOG])
def test_compact_hog_has_the_full_descriptors_inner_products(kwargs: dict) -> None:
    env = DrivingEnv(trial_seed=1)
    env.reset(seed=0)
    frames = []
    for _ in range(30):
        frames.append(env.renderer.frame(env.get_state().car))
        env.step(env.expert_action())
    full = HogFeatures(render_size=250, compact=False, **kwargs)
    compact = HogFeatures(render_size=250, **kwargs)
    F = np.array([full(f) for f in frames], dtype=np.float64)
    C = np.array([compact(f) for f in frames], dtype=np.float64)
    gram_full, gram_compact = F @ F.T, C @ C.T
    assert np.abs(gram_full - gram_compact).max() <= 1e-6 * np.abs(gram_full).max()
    # Distinct frames really differ, so the check is not vacuous.
    assert np.ptp(np.diag(gram_full)) > 0 and not np.allclose(F[0], F[-1])


def test_authors_hog_setting_through_env() -> None:
    env = DrivingEnv(trial_seed=0, hog_win_size=32, hog_block_size=16)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (7_056,) and env.feature_dim == 46_656
    env = DrivingEnv(trial_seed=0, hog_win_size=32, hog_block_size=16, hog_compact=False)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (46_656,) and env.feature_dim == 46_656
    assert env.feature_weights.sum() == 46_656


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="render_size"):
        HogFeatures(render_size=200)
    with pytest.raises(ValueError, match="view"):
        DrivingEnv(trial_seed=0, view="side")
    with pytest.raises(ValueError, match="action"):
        DrivingEnv(trial_seed=0).step(3)


def test_same_seeds_same_observations_and_cost() -> None:
    runs = []
    for _ in range(2):
        env = DrivingEnv(trial_seed=5)
        obs, states = drive(env, env.expert_action, 60, seed=11)
        runs.append((np.array(obs), env.episode_cost(), states[-1]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1] and runs[0][2] == runs[1][2]


def test_episodes_repeat_bit_for_bit_across_environments() -> None:
    """The same episode on two live environments, alternately, gives the same features every
    time (OpenCV 4.8 and 4.9 failed this by one float32 ulp: hence the >= 4.10 pin)."""
    envs = [DrivingEnv(trial_seed=5), DrivingEnv(trial_seed=5)]
    first = np.array(drive(envs[0], envs[0].expert_action, 30, seed=11)[0])
    for i in range(6):
        env = envs[i % 2]
        np.testing.assert_array_equal(
            np.array(drive(env, env.expert_action, 30, seed=11)[0]), first
        )


@pytest.mark.parametrize("noise, factor", [(0.0, 2), (3.0, 5)])
def test_supervisor_beats_constant_action(noise: float, factor: int) -> None:
    """Noiseless (the default), driving straight crashes at every corner; with heading
    noise it drifts off the straights too."""
    env = DrivingEnv(trial_seed=1, heading_noise_deg=noise)
    drive(env, env.expert_action, 700, seed=0)
    expert = env.episode_cost()
    drive(env, lambda: 1, 700, seed=0)
    straight = env.episode_cost()
    assert expert <= 3 and straight >= factor * max(expert, 1)


def test_state_round_trip(env: DrivingEnv) -> None:
    obs_list, states = drive(env, env.expert_action, 30, seed=2)
    snap = pickle.loads(pickle.dumps(states[10]))
    env.set_state(snap)
    assert env.get_state() == states[10]
    obs, *_ = env.step(env.expert_action())
    np.testing.assert_array_equal(obs, obs_list[11])
    with pytest.raises(TypeError, match="state"):
        env.set_state({"x": 0})


def test_save_rollout_pictures(env: DrivingEnv, tmp_path) -> None:
    _, states = drive(env, lambda: 1, 120, seed=0)
    paths = env.save_rollout_pictures(states, tmp_path)
    assert [p.name for p in paths] == ["track.png", "frame.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_simulator_unit_speed() -> None:
    track = generate_track(np.random.default_rng(0))
    sim = CarSimulator(track)
    st = sim.start_state(10.0)
    nxt, crashed = sim.step(st, 1)
    assert not crashed
    assert np.hypot(nxt.x - st.x, nxt.y - st.y) == pytest.approx(1.0)


@pytest.mark.parametrize("view", ["car", "car_north", "track"])
def test_every_view_renders_and_gives_features(view: str) -> None:
    env = DrivingEnv(trial_seed=0, view=view, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.render().shape == (250, 250, 3)
    assert env.observation_frame().shape == (125, 125, 3)


def test_car_is_noiseless_by_default_and_noise_is_an_option() -> None:
    """The paper's car: a control instantly turns the heading; noise is only an option."""
    env = DrivingEnv(trial_seed=0)
    assert env.simulator.heading_noise == 0.0
    env.reset(seed=0)
    start = env.get_state().car
    nxt, crashed = env.simulator.step(start, 2)  # no rng needed without noise
    assert not crashed
    assert nxt.heading == pytest.approx(start.heading + np.radians(15.0))
    noisy = DrivingEnv(trial_seed=0, heading_noise_deg=3.0)
    assert noisy.simulator.heading_noise == pytest.approx(np.radians(3.0))


def test_driving_config_defaults(compose_cfg) -> None:
    cfg = compose_cfg(["domain=driving", "method=dagger"])
    assert cfg.domain.env.heading_noise_deg == 0.0
    assert cfg.domain.env.view == "car_north"
    assert (cfg.demo_episodes, cfg.demo_horizon) == (1, 300)
    assert (cfg.iterations, cfg.horizon) == (6, 700)


def test_calibration_refuses_evaluation_seeds() -> None:
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "studies" / "driving_calibration.py"
    spec = importlib.util.spec_from_file_location("driving_calibration", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.parse_seeds("5000-5002,5010") == [5000, 5001, 5002, 5010]
    for bad in ("0-39", "1000", "4999-5001", "6000"):
        with pytest.raises(SystemExit, match="development"):
            module.parse_seeds(bad)
    with pytest.raises(ValueError, match="development"):
        module.run_seed(7, [], "/nonexistent")
