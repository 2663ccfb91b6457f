"""Grasping in clutter (paper Sec. VI-A.2): a pymunk table top, a 4-DOF arm, six boxes."""

from shiv.domains.grasping.env import GraspingEnv

__all__ = ["GraspingEnv"]
