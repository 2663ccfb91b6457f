"""Surgical needle insertion in SE(3) (paper Sec. VI-A.3, Fig. 5)."""

from shiv.domains.needle.env import NeedleEnv

__all__ = ["NeedleEnv"]
