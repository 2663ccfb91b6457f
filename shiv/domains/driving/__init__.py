"""The driving domain (paper Sec. VI-A.1): a car on a random polygonal track, HOG features
of a bird's-eye view, a depth-limited search supervisor, cost = crashes."""

from shiv.domains.driving.env import DrivingEnv

__all__ = ["DrivingEnv"]
