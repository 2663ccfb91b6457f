"""The driving frame and its HOG features equal, bit for bit, those of a plain reference
renderer kept here: the renderer precomputes what does not change between frames and draws
the car with scalar arithmetic, which must not move a single pixel or feature."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from shiv.domains.driving.env import DrivingEnv
from shiv.domains.driving.render import CAR, GRASS, TrackRenderer, _fixed


def reference_frame(renderer: TrackRenderer, state) -> np.ndarray:
    """The frame computed step by step with 2-vectors, as the renderer first did."""

    def car_polygon(centre, heading):
        fwd = np.array([np.cos(heading), np.sin(heading)])
        side = np.array([-fwd[1], fwd[0]])
        half = 0.5 * renderer.car_length * renderer.ppu
        nose = centre + half * fwd
        rear = centre - half * fwd
        return np.array([nose, rear + 0.6 * half * side, rear - 0.6 * half * side])

    if renderer.view == "track":
        img = renderer._map.copy()
        centre = (np.array([state.x, state.y]) - renderer.origin) * renderer.ppu
        cv2.fillPoly(img, [_fixed(car_polygon(centre, state.heading))], CAR, cv2.LINE_AA, 4)
        return img
    aligned = renderer.view == "car"
    up = state.heading if aligned else -np.pi / 2
    h = np.array([np.cos(up), np.sin(up)])
    r = np.array([-h[1], h[0]])
    car_map = (np.array([state.x, state.y]) - renderer.origin) * renderer.ppu
    linear = np.column_stack([r, -h])
    offset = car_map - linear @ renderer.car_pixel
    img = cv2.warpAffine(
        renderer._map,
        np.column_stack([linear, offset]),
        (renderer.size, renderer.size),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=GRASS,
    )
    tri = car_polygon(renderer.car_pixel, -np.pi / 2 if aligned else state.heading)
    cv2.fillPoly(img, [_fixed(tri)], CAR, cv2.LINE_AA, 4)
    return img


def episode_states(env: DrivingEnv, seed: int, steps: int) -> list:
    """Car states of a random-action episode (crashes and respawns included)."""
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(3, size=steps)
    states = [env.get_state().car]
    for a in actions:
        env.step(int(a))
        states.append(env.get_state().car)
    return states


@pytest.mark.parametrize("view", ["car_north", "car", "track"])
def test_frames_and_features_equal_the_reference_bit_for_bit(view):
    for trial in (5000, 5003):
        env = DrivingEnv(trial_seed=trial, view=view)
        states = episode_states(env, seed=5100 + trial, steps=60)
        assert max(s.crashes for s in states) > 0  # respawned poses are covered too
        for state in states:
            frame = env.renderer.frame(state)
            expected = reference_frame(env.renderer, state)
            assert frame.dtype == expected.dtype and np.array_equal(frame, expected)
            features = env.features(frame)
            assert np.array_equal(features, env.features(expected))


def test_a_frame_depends_on_the_state_only_not_on_the_frames_before():
    env = DrivingEnv(trial_seed=5001, view="car")
    states = episode_states(env, seed=5002, steps=20)
    first = [env.renderer.frame(s) for s in states]
    again = [env.renderer.frame(s) for s in reversed(states)][::-1]
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
