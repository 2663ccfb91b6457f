"""Planar 3-link arm with a parallel-jaw gripper: kinematics and the Jacobian-transpose controller.

Paper Sec. VI-A.2: the demonstrator commands the horizontal and vertical velocity of the
end-effector centre, "translated into robot arm motions by means of a Jacobian transpose
controller for the 3 main joint angles". The arm is redundant for a 2-D position task, so
the controller also regulates the gripper heading towards the radial direction (pointing
away from the base), a posture task that keeps the jaws facing whatever the arm reaches for.
Joint motion is obtained by a few Jacobian-transpose iterations (with the optimal step
length of the transpose method) towards the commanded end-effector displacement, so the
end-effector moves in the commanded direction even where the plain transpose would skew it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmGeometry:
    """Dimensions of the arm (table units, think centimetres) and its motion limits.

    ``link_lengths[2]`` is the wrist link that ends at the palm; the jaws extend
    ``jaw_length`` in front of the palm and the end-effector centre (the point the
    velocity command moves) lies ``grasp_depth`` in front of the palm, between the jaws.
    """

    base: tuple[float, float] = (50.0, -2.0)
    link_lengths: tuple[float, float, float] = (38.0, 32.0, 10.0)
    link_radius: float = 1.8
    jaw_length: float = 10.0
    jaw_radius: float = 1.0
    open_gap: float = 13.0
    grasp_depth: float = 6.0
    joint_lower: tuple[float, float, float] = (-0.3, -3.0, -2.4)
    joint_upper: tuple[float, float, float] = (math.pi + 0.3, 3.0, 2.4)
    max_joint_step: float = 0.12
    heading_weight: float = 20.0

    @property
    def palm_half_width(self) -> float:
        """Half length of the palm bar, wide enough to carry the fully opened jaws."""
        return 0.5 * self.open_gap + 2.0 * self.jaw_radius


def link_angles(q: np.ndarray) -> np.ndarray:
    """Absolute angle of each link: cumulative sum of the relative joint angles."""
    return np.cumsum(q)


def joint_points(geom: ArmGeometry, q: np.ndarray) -> np.ndarray:
    """(4, 2) array: base, elbow, wrist and palm centre."""
    x, y = geom.base
    pts = [(x, y)]
    phi = 0.0
    for length, angle in zip(geom.link_lengths, q, strict=True):
        phi += float(angle)
        x += length * math.cos(phi)
        y += length * math.sin(phi)
        pts.append((x, y))
    return np.array(pts)


def ee_pose(geom: ArmGeometry, q: np.ndarray) -> np.ndarray:
    """End-effector centre (x, y) and gripper heading phi."""
    x, y = geom.base
    phi = 0.0
    for length, angle in zip(geom.link_lengths, q, strict=True):
        phi += float(angle)
        x += length * math.cos(phi)
        y += length * math.sin(phi)
    return np.array(
        [x + geom.grasp_depth * math.cos(phi), y + geom.grasp_depth * math.sin(phi), phi]
    )


def jacobian(geom: ArmGeometry, q: np.ndarray) -> np.ndarray:
    """3x3 Jacobian of (x, y, phi) of the end-effector centre with respect to q."""
    q0, q1, q2 = (float(v) for v in q)
    phis = (q0, q0 + q1, q0 + q1 + q2)
    l0, l1, l2 = geom.link_lengths
    lengths = (l0, l1, l2 + geom.grasp_depth)
    sx = [ln * math.sin(p) for ln, p in zip(lengths, phis, strict=True)]
    cx = [ln * math.cos(p) for ln, p in zip(lengths, phis, strict=True)]
    return np.array(
        [
            [-(sx[0] + sx[1] + sx[2]), -(sx[1] + sx[2]), -sx[2]],
            [cx[0] + cx[1] + cx[2], cx[1] + cx[2], cx[2]],
            [1.0, 1.0, 1.0],
        ]
    )


def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def radial_heading(geom: ArmGeometry, point: np.ndarray) -> float:
    """Direction from the arm base to ``point``: the heading the posture task asks for."""
    return math.atan2(point[1] - geom.base[1], point[0] - geom.base[0])


def jacobian_transpose_step(
    geom: ArmGeometry, q: np.ndarray, displacement: np.ndarray, iterations: int = 8
) -> np.ndarray:
    """Joint angles after moving the end-effector centre by ``displacement`` (x, y).

    Task error e = (dx, dy, w * dphi) where dphi turns the gripper towards the radial
    heading and w (``heading_weight``) converts radians into table units. Each iteration
    applies q += alpha J^T e with alpha = <e, J J^T e> / |J J^T e|^2, the step length that
    best realises e along the transpose direction. The joint step is clipped to
    ``max_joint_step`` and the joint limits.
    """
    q = np.asarray(q, dtype=float)
    start = ee_pose(geom, q)
    goal_xy = start[:2] + np.asarray(displacement, dtype=float)
    goal_phi = start[2] + float(wrap_angle(radial_heading(geom, goal_xy) - start[2]))
    weights = np.array([1.0, 1.0, geom.heading_weight])
    q_new = q.copy()
    for _ in range(iterations):
        pose = ee_pose(geom, q_new)
        err = np.array([goal_xy[0] - pose[0], goal_xy[1] - pose[1], goal_phi - pose[2]]) * weights
        if float(err @ err) < 1e-12:
            break
        jac = jacobian(geom, q_new) * weights[:, None]
        dq = jac.T @ err
        jdq = jac @ dq
        denom = float(jdq @ jdq)
        if denom < 1e-12:
            break
        q_new = q_new + (float(err @ jdq) / denom) * dq
    step = np.clip(q_new - q, -geom.max_joint_step, geom.max_joint_step)
    return np.clip(q + step, geom.joint_lower, geom.joint_upper)


def inverse_kinematics(
    geom: ArmGeometry, xy: tuple[float, float], phi: float, elbow_left: bool = True
) -> np.ndarray:
    """Closed-form joint angles putting the end-effector centre at ``xy`` with heading ``phi``.

    Used to define the arm's start posture; raises ``ValueError`` if unreachable.
    """
    back = geom.link_lengths[2] + geom.grasp_depth
    wx = xy[0] - back * math.cos(phi) - geom.base[0]
    wy = xy[1] - back * math.sin(phi) - geom.base[1]
    l1, l2 = geom.link_lengths[0], geom.link_lengths[1]
    dist = math.hypot(wx, wy)
    cos_b = (l1 * l1 + dist * dist - l2 * l2) / (2.0 * l1 * dist)
    if not -1.0 <= cos_b <= 1.0:
        raise ValueError(f"xy={xy} with heading {phi} is out of the arm's reach")
    sign = 1.0 if elbow_left else -1.0
    q1 = math.atan2(wy, wx) + sign * math.acos(cos_b)
    ex, ey = l1 * math.cos(q1), l1 * math.sin(q1)
    a2 = math.atan2(wy - ey, wx - ex)
    return np.array([q1, float(wrap_angle(a2 - q1)), float(wrap_angle(phi - a2))])
