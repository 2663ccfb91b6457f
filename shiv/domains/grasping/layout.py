"""The table and the clutter of one trial: where the target and the five obstacles sit.

A trial (``trial_seed``) fixes the nominal target pose and the obstacles; the episode only
perturbs the target (paper Sec. VI-A.2: isotropic Gaussian, std 3 % of the table width).
The obstacles are placed relative to the straight path from the gripper's start to the
target so that a direct reach runs into them: one blocks the path, one narrows the free side
next to it into a gap too tight for the gripper, one sits behind the target towards the far
table edge and two flank the target, leaving little room on either side of the jaws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

N_OBJECTS = 6
TARGET = 0


@dataclass(frozen=True)
class Table:
    """Axis-aligned table [0, width] x [0, depth]; an object whose centre leaves it has fallen."""

    width: float = 100.0
    depth: float = 100.0

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Whether each centre in ``xy`` (..., 2) lies on the table."""
        xy = np.asarray(xy)
        return (
            (xy[..., 0] >= 0.0)
            & (xy[..., 0] <= self.width)
            & (xy[..., 1] >= 0.0)
            & (xy[..., 1] <= self.depth)
        )


@dataclass(frozen=True)
class Layout:
    """Nominal poses (x, y, theta) of the six objects (row 0: the target) and their half sizes."""

    poses: np.ndarray
    half_sizes: np.ndarray

    @property
    def target_pose(self) -> np.ndarray:
        """Nominal pose of the green target."""
        return self.poses[TARGET]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / float(np.linalg.norm(v))


def sample_layout(
    trial_seed: int, base: tuple[float, float], start_xy: tuple[float, float]
) -> Layout:
    """Draw the clutter of trial ``trial_seed`` around the path from ``start_xy`` to the target."""
    rng = np.random.default_rng(trial_seed)
    base_xy = np.asarray(base, dtype=float)
    target = np.array([50.0 + rng.uniform(-10.0, 10.0), 74.0 + rng.uniform(-3.0, 3.0)])
    axis = _unit(target - base_xy)
    side_axis = np.array([-axis[1], axis[0]])
    heading = math.atan2(axis[1], axis[0])
    start = np.asarray(start_xy, dtype=float)
    pre_grasp = target - 14.0 * axis
    path = pre_grasp - start
    path_side = np.array([-path[1], path[0]]) / float(np.linalg.norm(path))
    side = 1.0 if rng.random() < 0.5 else -1.0
    blocker = start + rng.uniform(0.45, 0.6) * path + rng.uniform(-2.0, 2.0) * path_side
    pinch = blocker + side * rng.uniform(17.0, 19.0) * path_side
    behind = target + rng.uniform(14.0, 16.0) * axis + rng.uniform(-3.0, 3.0) * side_axis
    flank_l = target + rng.uniform(14.0, 16.0) * side_axis + rng.uniform(-4.0, 2.0) * axis
    flank_r = target - rng.uniform(14.0, 16.0) * side_axis + rng.uniform(-4.0, 2.0) * axis
    centres = np.vstack([target, blocker, pinch, behind, flank_l, flank_r])
    angles = np.concatenate([[heading], rng.uniform(-0.6, 0.6, size=5)])
    half_sizes = np.array(
        [[2.5, 2.5], [4.5, 4.5], [4.0, 4.0], [4.0, 4.0], [4.0, 3.5], [4.0, 3.5]], dtype=float
    )
    return Layout(poses=np.column_stack([centres, angles]), half_sizes=half_sizes)
