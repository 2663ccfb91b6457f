"""The driving features from the corner of the frame the HOG reads: the whole frame's bits."""

from __future__ import annotations

import numpy as np
import pytest

from shiv.domains.driving import DrivingEnv
from shiv.domains.driving.features import FEATURE_SIZE


def _states(env: DrivingEnv, seed: int, n: int):
    rng = np.random.default_rng(seed)
    env.reset(seed=seed, options={"evaluation": True})
    for _ in range(n):
        env.step(int(rng.integers(3)))
        yield env._state


SETTINGS = [
    {},  # the paper's: car_north, 250 px, 40/8/8/8 HOG, compact
    {"view": "car"},
    {"view": "track"},
    {"hog_compact": False},
    {"render_size": 500},
    {"hog_win_size": 32, "hog_block_size": 16},  # the authors' geometry
    {"car_length": 40.0},  # a car past the corner: the whole frame is drawn
]


@pytest.mark.parametrize("settings", SETTINGS, ids=[str(s) for s in SETTINGS])
def test_observations_are_the_features_of_the_whole_frame(settings):
    n = 0
    for seed in (5000, 5001, 5002):
        env = DrivingEnv(trial_seed=seed, **settings)
        for state in _states(env, seed, 300):
            env._state = state
            observed = env._observe()
            expected = env.features(env.renderer.frame(state))
            np.testing.assert_array_equal(observed.view(np.uint32), expected.view(np.uint32))
            n += 1
    assert n == 900


@pytest.mark.parametrize("view", ["car_north", "car"])
def test_the_region_is_the_corner_of_the_frame(view):
    env = DrivingEnv(trial_seed=5003, view=view)
    out = np.empty((env.features.region_size,) * 2 + (3,), np.uint8)
    for state in _states(env, 5003, 200):
        corner = env.renderer.frame(state)[: out.shape[0], : out.shape[1]]
        np.testing.assert_array_equal(env.renderer.frame_region(state, out), corner)


def test_the_hog_reads_nothing_past_its_corner():
    """Pixels beyond ``read_size`` of the 125x125 frame leave the features alone; the last
    pixel inside changes them (so the corner is no larger than it must be)."""
    env = DrivingEnv(trial_seed=5004)
    features = env.features
    n = features.read_size
    assert n == 121 and features.region_size == 243
    frame = env.renderer.frame(next(iter(_states(env, 5004, 1))))
    small = np.ascontiguousarray(features.downsample(frame))
    base = features._hog(small.copy())
    rng = np.random.default_rng(0)
    outside = small.copy()
    outside[n:, :] = rng.integers(0, 256, size=outside[n:, :].shape)
    outside[:, n:] = rng.integers(0, 256, size=outside[:, n:].shape)
    np.testing.assert_array_equal(features._hog(outside), base)
    inside = small.copy()
    inside[n - 1, : n - 1] = 255 - inside[n - 1, : n - 1]
    assert not np.array_equal(features._hog(inside), base)
    assert small.shape[0] == FEATURE_SIZE


def test_a_region_of_the_wrong_size_is_refused():
    env = DrivingEnv(trial_seed=5005)
    with pytest.raises(ValueError, match="243x243"):
        env.features.of_region(np.zeros((250, 250, 3), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        env.renderer.frame_region(env._state, np.zeros((243, 243, 3)))


def test_a_pose_met_again_gives_the_same_vector_from_memory(monkeypatch):
    """The same episodes twice: the second time from memory, the vectors of a driving env
    without memory; a returned vector is the caller's own, and the memory is bounded."""
    env, plain = DrivingEnv(trial_seed=5006), DrivingEnv(trial_seed=5006)
    plain.OBSERVATION_MEMORY_BYTES = 0
    drawn = []
    original = type(env.renderer).frame_region

    def counting(self, state, out):
        drawn.append(self is env.renderer)
        return original(self, state, out)

    monkeypatch.setattr(type(env.renderer), "frame_region", counting)
    for _ in range(2):
        for e in (env, plain):
            e.reset(seed=5006, options={"evaluation": True})
        for t in range(150):
            a, b = env.step(t % 3)[0], plain.step(t % 3)[0]
            np.testing.assert_array_equal(a.view(np.uint32), b.view(np.uint32))
            a[:] = -1.0  # the caller's copy: the memory keeps its own
    assert drawn.count(True) == 151 and drawn.count(False) == 302
    env.OBSERVATION_MEMORY_BYTES = 10 * env.features.dim * 4
    env.reset(seed=5007)
    for t in range(30):
        env.step(t % 3)
    assert len(env._memory) == 10
