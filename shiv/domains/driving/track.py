"""Polygonal race tracks (paper Sec. VI-A.1).

A track is the convex hull of points drawn from an isotropic Gaussian centred in the
workspace, redrawn until the hull has 5 to 7 edges, as the paper describes. The hull is then
scaled about its centroid to a fixed perimeter, so that a lap takes the same number of
frames on every track (the authors' D0 of two laps is 1200 frames, i.e. ~600 frames a lap at
unit speed); the paper leaves the scale open. The road is the band of points within
``width / 2`` of the closed polyline through the hull's vertices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_EDGES = 5
MAX_EDGES = 7


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of 2-D ``points``, counter-clockwise (monotone chain).

    Collinear points on the hull's boundary are dropped, so every returned vertex is a
    real corner.
    """
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


@dataclass(frozen=True)
class Projection:
    """Where points fall on the track's centre line (arrays, one entry per point)."""

    s: np.ndarray
    """Arc length of the closest centre-line point, in ``[0, perimeter)``."""
    distance: np.ndarray
    """Distance from the centre line; the point is off the road when it exceeds width / 2."""
    segment: np.ndarray
    """Index of the closest edge."""
    closest: np.ndarray
    """The closest centre-line points, shape (n, 2)."""


class Track:
    """A closed polygonal centre line with a road of constant width around it.

    Parameters
    ----------
    vertices:
        (K, 2) polygon corners in order, K >= 3.
    width:
        Road width in world units (the car is on the road while its distance from the
        centre line is at most ``width / 2``).
    """

    def __init__(self, vertices: np.ndarray, width: float) -> None:
        vertices = np.asarray(vertices, dtype=float)
        if vertices.ndim != 2 or vertices.shape[1] != 2 or len(vertices) < 3:
            raise ValueError(f"vertices must have shape (K>=3, 2), got {vertices.shape}")
        if not width > 0:
            raise ValueError(f"width must be > 0, got {width}")
        self.vertices = vertices
        self.width = float(width)
        self.starts = vertices
        self.edges = np.roll(vertices, -1, axis=0) - vertices
        self.lengths = np.linalg.norm(self.edges, axis=1)
        self.directions = self.edges / self.lengths[:, None]
        self.headings = np.arctan2(self.directions[:, 1], self.directions[:, 0])
        self.cumulative = np.concatenate([[0.0], np.cumsum(self.lengths)[:-1]])
        self.perimeter = float(self.lengths.sum())

    @property
    def n_edges(self) -> int:
        """Number of polygon edges (5 to 7 for generated tracks)."""
        return len(self.vertices)

    def project(self, points: np.ndarray) -> Projection:
        """Project (n, 2) points onto the centre line (vectorised over points and edges)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        rel = p[:, None, :] - self.starts[None, :, :]
        t = np.einsum("nkd,kd->nk", rel, self.edges) / (self.lengths**2)[None, :]
        np.clip(t, 0.0, 1.0, out=t)
        closest = self.starts[None, :, :] + t[:, :, None] * self.edges[None, :, :]
        d2 = ((p[:, None, :] - closest) ** 2).sum(axis=2)
        k = d2.argmin(axis=1)
        idx = np.arange(len(p))
        s = self.cumulative[k] + t[idx, k] * self.lengths[k]
        return Projection(s=s, distance=np.sqrt(d2[idx, k]), segment=k, closest=closest[idx, k])

    def pose_at(self, s: float) -> tuple[float, float, float]:
        """Centre-line point at arc length ``s`` (taken modulo the perimeter) and the
        heading of the edge it lies on."""
        s = float(s) % self.perimeter
        k = int(np.searchsorted(self.cumulative, s, side="right") - 1)
        xy = self.starts[k] + (s - self.cumulative[k]) * self.directions[k]
        return float(xy[0]), float(xy[1]), float(self.headings[k])

    def bounds(self, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the road's bounding box, widened by ``margin``."""
        pad = self.width / 2 + margin
        return self.vertices.min(axis=0) - pad, self.vertices.max(axis=0) + pad


def generate_track(
    rng: np.random.Generator,
    *,
    perimeter: float = 600.0,
    width: float = 8.0,
    n_points: int = 10,
    max_tries: int = 10_000,
) -> Track:
    """Draw a track: Gaussian samples, their convex hull, redrawn until it has 5-7 edges.

    The hull is scaled about its vertex centroid so that its perimeter equals
    ``perimeter`` (the workspace is centred on the origin). ``n_points`` Gaussian samples
    are drawn per attempt; 10 gives a 5-7-edge hull on about half of the attempts.
    """
    if n_points < MIN_EDGES:
        raise ValueError(f"n_points must be >= {MIN_EDGES}, got {n_points}")
    if not perimeter > 0:
        raise ValueError(f"perimeter must be > 0, got {perimeter}")
    for _ in range(max_tries):
        hull = convex_hull(rng.standard_normal((n_points, 2)))
        if MIN_EDGES <= len(hull) <= MAX_EDGES:
            hull = hull - hull.mean(axis=0)
            current = np.linalg.norm(np.roll(hull, -1, axis=0) - hull, axis=1).sum()
            return Track(hull * (perimeter / current), width)
    raise RuntimeError(f"no hull with {MIN_EDGES}-{MAX_EDGES} edges in {max_tries} tries")
