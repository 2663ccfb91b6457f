"""Visual features of the driving domain (paper Sec. VI-A.1): Gaussian-pyramid
down-sampling of the bird's-eye frame to 125x125 (``cv2.pyrDown``), then OpenCV's HOG.

OpenCV computes HOG window by window: with window W, block B, block stride S, cell C and
``nbins`` bins, one window holds ((W - B) / S + 1)**2 blocks of (B / C)**2 cells of
``nbins`` values, and the windows slide over the image with stride ``win_stride``. The
defaults (40, 8, 8, 8, 9 bins, window stride 8) give 11 x 11 windows x 225 = 27,225 values
on a 125x125 frame, the nearest OpenCV setting to the paper's 27,926; the authors' code used
(32, 16, 8, 8, 9 bins), 12 x 12 windows x 324 = 46,656.

Overlapping windows hold the same blocks: OpenCV computes each block's normalised histogram
once per image position, and a window's descriptor is the concatenation of its blocks'. With
the defaults the 27,225 values hold only 15 x 15 block positions x 9 bins = 2,025 distinct
values, each repeated in up to 25 windows.
The compact form (``compact=True``, the default) stores each distinct block once, multiplied
by the square root of the number of windows that hold it. Every inner product, hence every
Euclidean distance, linear model and kernel, is then exactly that of the full descriptor
(relative difference 1e-16 on driving frames, see the tests), at 1/13 of the storage and
arithmetic (authors' geometry: 46,656 -> 7,056). Per-dimension standardisation must know the
multiplicities to stay exact (``feature_weights``, used by :class:`shiv.kernels.KernelEngine`).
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
    compact:
        Return each distinct block once, scaled by sqrt(multiplicity) (exact inner products
        of the full descriptor; see the module docstring), instead of the full descriptor.

    Attributes
    ----------
    dim:
        Length of the returned vector (2,025 compact, 27,225 full with the defaults).
    descriptor_dim:
        Length of the full OpenCV descriptor the vector stands for (27,225 either way).
    multiplicity:
        (dim,) number of descriptor values each returned value stands for (all 1 if not
        compact); the returned value is sqrt(multiplicity) times the HOG value.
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
        compact: bool = True,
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
        self.compact = bool(compact)
        per_block = (block_size // cell_size) ** 2 * int(nbins)
        per_window = ((win_size - block_size) // block_stride + 1) ** 2 * per_block
        last_window = ((FEATURE_SIZE - win_size) // int(win_stride)) * int(win_stride)
        windows = (last_window // int(win_stride) + 1) ** 2
        self.descriptor_dim = per_window * windows
        if self.compact:
            covered = last_window + win_size
            self.win_stride = (covered, covered)
            self.hog = cv2.HOGDescriptor(
                (covered, covered),
                (block_size, block_size),
                (block_stride, block_stride),
                (cell_size, cell_size),
                int(nbins),
            )
            starts = np.arange(0, covered - block_size + 1, block_stride)
            windows_per_start = np.array(
                [
                    sum(
                        1
                        for p in range(0, last_window + 1, int(win_stride))
                        if p <= a <= p + win_size - block_size
                    )
                    for a in starts
                ]
            )
            per_position = np.outer(windows_per_start, windows_per_start).reshape(-1)
            self.multiplicity = np.repeat(per_position, per_block).astype(np.float64)
        else:
            self.win_stride = (int(win_stride), int(win_stride))
            self.hog = cv2.HOGDescriptor(
                (win_size, win_size),
                (block_size, block_size),
                (block_stride, block_stride),
                (cell_size, cell_size),
                int(nbins),
            )
            self.multiplicity = np.ones(self.descriptor_dim)
        self.dim = int(self.multiplicity.size)
        self._root_multiplicity = np.sqrt(self.multiplicity).astype(np.float32)
        # What the HOG reads: its windows cover pixels 0 .. last_window + win_size - 1 of the
        # 125x125 frame, and the gradient there reads one pixel further; each pyrDown level
        # reads source pixels 2i - 2 .. 2i + 2 for output pixel i (reflected at the top and
        # left edges, which a corner shares with the frame).
        self.read_size = min(FEATURE_SIZE, last_window + int(win_size) + 1)
        sizes = [self.read_size]
        for _ in range(levels):
            sizes.append(2 * sizes[-1] + 1)
        full = [FEATURE_SIZE * 2**k for k in range(levels + 1)]
        if self.read_size < FEATURE_SIZE and all(n <= f for n, f in zip(sizes, full, strict=True)):
            self.region_size = sizes[-1]
            self._level_sizes = sizes[-2::-1]
        else:  # the HOG reads (almost) the whole frame: no corner to cut
            self.region_size, self._level_sizes = self.render_size, None
        self._buffers: list[np.ndarray] = []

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
        """HOG feature vector (float32) of a ``render_size`` frame: HOG values in [0, 1],
        times sqrt(multiplicity) when compact."""
        return self._hog(np.ascontiguousarray(self.downsample(frame)))

    def of_region(self, region: np.ndarray) -> np.ndarray:
        """The features of the frame whose top-left :attr:`region_size` square is
        ``region``: the HOG reads no other pixel, so the same vector as ``self(frame)``.

        Each pyrDown level computes only the corner the next one reads (``dstsize``: the
        same integer arithmetic on the same source pixels), into buffers reused from call
        to call, and the HOG runs on the :attr:`read_size` corner of the 125x125 frame,
        which holds all its windows.
        """
        if region.shape[:2] != (self.region_size, self.region_size):
            raise ValueError(
                f"region must be {self.region_size}x{self.region_size}, got {region.shape[:2]}"
            )
        if self._level_sizes is None:
            return self(region)
        if not self._buffers:
            self._buffers = [np.empty((n, n, 3), np.uint8) for n in self._level_sizes]
        small = region
        for n, buffer in zip(self._level_sizes, self._buffers, strict=True):
            small = cv2.pyrDown(small, dst=buffer, dstsize=(n, n))
        return self._hog(small)

    def _hog(self, small: np.ndarray) -> np.ndarray:
        out = self.hog.compute(small, winStride=self.win_stride).reshape(-1)
        np.clip(out, 0.0, 1.0, out=out)
        if self.compact:
            out *= self._root_multiplicity
        return out

    @property
    def upper_bounds(self) -> np.ndarray:
        """Largest value of each returned feature (sqrt(multiplicity)), float32."""
        return self._root_multiplicity.copy()
