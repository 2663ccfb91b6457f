"""Visual features of the driving domain (paper Sec. VI-A.1): Gaussian-pyramid
down-sampling of the bird's-eye frame to 125x125 (``cv2.pyrDown``), then OpenCV's HOG.

OpenCV computes HOG window by window: with window W, block B, block stride S, cell C and
``nbins`` bins, one window holds ((W - B) / S + 1)**2 blocks of (B / C)**2 cells of
``nbins`` values, and the windows slide over the image with stride ``win_stride``. The
defaults (40, 8, 8, 8, 9 bins, window stride 8) give 11 x 11 windows x 225 = 27,225 values
on a 125x125 frame, the nearest OpenCV setting to the paper's 27,926; the authors' code used
(32, 16, 8, 8, 9 bins), 12 x 12 windows x 324 = 46,656.
"""

from __future__ import annotations

import cv2
import numpy as np

FEATURE_SIZE = 125
"""Side of the down-sampled frame the HOG is computed on (paper: 125x125 RGB)."""


class HogFeatures:
    """pyrDown a square RGB frame to 125x125, then compute its HOG vector (float32).

    Parameters
    ----------
    render_size:
        Side of the incoming frame; must be 125 * 2**k (k >= 0 pyrDown steps).
    win_size, block_size, block_stride, cell_size, nbins:
        ``cv2.HOGDescriptor`` geometry (square, in pixels of the 125x125 frame).
    win_stride:
        Step between HOG windows (pixels).
    """

    def __init__(
        self,
        render_size: int = 250,
        win_size: int = 40,
        block_size: int = 8,
        block_stride: int = 8,
        cell_size: int = 8,
        nbins: int = 9,
        win_stride: int = 8,
    ) -> None:
        levels = 0
        size = int(render_size)
        while size > FEATURE_SIZE and size % 2 == 0:
            size //= 2
            levels += 1
        if size != FEATURE_SIZE:
            raise ValueError(
                f"render_size must be 125 * 2**k (125, 250, 500, ...), got {render_size}"
            )
        if win_size > FEATURE_SIZE:
            raise ValueError(f"win_size must be <= {FEATURE_SIZE}, got {win_size}")
        if (win_size - block_size) % block_stride or block_size % cell_size:
            raise ValueError(
                "HOG geometry must tile: (win_size - block_size) % block_stride == 0 and "
                f"block_size % cell_size == 0; got win_size={win_size}, block_size={block_size},"
                f" block_stride={block_stride}, cell_size={cell_size}"
            )
        if win_stride % block_stride:
            raise ValueError(
                f"win_stride must be a multiple of block_stride={block_stride}, got {win_stride}"
            )
        self.render_size = int(render_size)
        self.levels = levels
        self.win_stride = (int(win_stride), int(win_stride))
        self.hog = cv2.HOGDescriptor(
            (win_size, win_size),
            (block_size, block_size),
            (block_stride, block_stride),
            (cell_size, cell_size),
            int(nbins),
        )
        per_window = ((win_size - block_size) // block_stride + 1) ** 2
        per_window *= (block_size // cell_size) ** 2 * int(nbins)
        windows = ((FEATURE_SIZE - win_size) // int(win_stride) + 1) ** 2
        self.dim = per_window * windows

    def downsample(self, frame: np.ndarray) -> np.ndarray:
        """The 125x125 RGB frame the policy sees."""
        if frame.shape[:2] != (self.render_size, self.render_size):
            raise ValueError(
                f"frame must be {self.render_size}x{self.render_size}, got {frame.shape[:2]}"
            )
        for _ in range(self.levels):
            frame = cv2.pyrDown(frame)
        return frame

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        """HOG feature vector of a ``render_size`` frame, float32 in [0, 1]."""
        small = np.ascontiguousarray(self.downsample(frame))
        out = self.hog.compute(small, winStride=self.win_stride).reshape(-1)
        np.clip(out, 0.0, 1.0, out=out)
        return out
