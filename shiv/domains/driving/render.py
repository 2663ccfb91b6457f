"""Bird's-eye RGB rendering of the track and the car with OpenCV (fast enough for ~1 ms a frame).

Three views are offered (the paper only says "a 2D bird's eye view"):

- ``"car_north"`` (the environment's default): a window of ``view_extent`` world units
  centred on the car, north up, the car drawn with its heading. The road near the car is
  always in the frame at a readable scale, while the car's heading relative to the road
  must be read off the drawn car's orientation and the road's, and the same situation looks
  different on every edge: a policy trained on half a lap of demonstrations has not seen
  the other edges' directions and crashes often there, which DAgger then fixes, the premise
  of the paper's Fig. 3.
- ``"car"``: the same window rotated so that the car always points up (placed at
  ``car_position``). The steering decision then depends on fixed image regions and
  gradient orientations only, the same on every edge: a linear SVM cloned from D0 already
  drives almost as well as it ever will, leaving little for DAgger to improve.
- ``"track"``: the whole track with the car drawn on it. The car is then a few pixels in
  the 125x125 frame, too little for a linear model on HOG.

DAgger-only calibration of the noiseless car (``studies/driving_calibration.py``,
development tracks 5000-5007, linear SVM C = 0.01, 6 iterations of 700 frames; C_base: the
D0 policy's mean crashes, C_sup: the supervisor's, norm: (C_base - C) / (C_base - C_sup) of
the track means at iteration 6):

=========================================  ======  =====  =====
setting                                    C_base  C_sup  norm
=========================================  ======  =====  =====
car_north, 30 units, D0 1200 frames          8.4   1.25   0.51
car, 30 units, D0 1200                       4.8   1.25   0.21
track, D0 1200                               6.8   1.25   0.02
car, 15 units, D0 1200                       3.9   1.25   0.10
car, 10 units, D0 1200                       4.1   1.25   0.52
car_north, 15 units, D0 1200                17.4   1.25   0.82
car, 30 units, D0 300                        4.9   1.25   0.17
car_north, 30 units, D0 150                 25.0   1.25   0.85
car_north, 30 units, D0 300 (default)       30.4   1.25   0.89
=========================================  ======  =====  =====

On 20 tracks (5000-5019) the default gives C_base 27.8 +- 4.9, C_sup 1.10 +- 0.14 and
0.87 +- 0.03 at iteration 6 (D0 of 1200 frames: C_base 11.7 +- 1.9, 0.69 +- 0.07). The
15-unit car_north row owes its C_base to one track (SE 10.6). With D0 300, zooming (20 or
40 units), a car twice as long, a thin line along the heading (tried, not kept), rendering
at 500 pixels or a HOG of 16-pixel blocks did not do better; in every car-centred setting
DAgger's policy ends at 3-5 crashes a roll-out.

The road map is drawn once per track; a car-centred frame is one ``cv2.warpAffine`` of it.
Arrays hold RGB channels.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from shiv.domains.driving.simulator import CarState
from shiv.domains.driving.track import Track

GRASS = (40, 130, 40)
ROAD = (105, 105, 105)
CENTRE_LINE = (235, 215, 60)
CAR = (220, 30, 30)
PATH = (40, 90, 230)
CRASH = (255, 0, 0)
START = (255, 255, 255)
VIEWS = ("car", "car_north", "track")
_SHIFT = 4
_SCALE = 1 << _SHIFT


def _fixed(points: np.ndarray) -> np.ndarray:
    """Pixel coordinates as the int32 fixed-point points OpenCV draws with sub-pixel accuracy."""
    return np.round(np.asarray(points) * _SCALE).astype(np.int32)


class TrackRenderer:
    """Draws frames of one track.

    Parameters
    ----------
    track:
        The road.
    size:
        Side of the square frame in pixels.
    view:
        ``"car"`` or ``"track"`` (module docstring).
    view_extent:
        Side of the car-centred window in world units (``"car"`` view only).
    car_position:
        Where the car sits in the heading-aligned window, as a fraction of the frame height
        from the top (0.75: three quarters of the window lie ahead of the car); the
        north-up window keeps the car in the middle.
    car_length:
        Length of the drawn car in world units (its width is 0.6 of that).
    """

    def __init__(
        self,
        track: Track,
        size: int = 250,
        view: str = "car_north",
        view_extent: float = 30.0,
        car_position: float = 0.75,
        car_length: float = 4.0,
    ) -> None:
        if view not in VIEWS:
            raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
        if size < 16:
            raise ValueError(f"size must be >= 16 pixels, got {size}")
        if not view_extent > 0:
            raise ValueError(f"view_extent must be > 0, got {view_extent}")
        if not 0.0 < car_position < 1.0:
            raise ValueError(f"car_position must be in (0, 1), got {car_position}")
        self.track = track
        self.size = int(size)
        self.view = view
        self.car_length = float(car_length)
        along = car_position if view == "car" else 0.5
        self.car_pixel = np.array([size / 2.0, along * size])
        if view != "track":
            self.ppu = size / float(view_extent)
            lo, hi = track.bounds(margin=2.0)
            self.origin = lo
            shape = np.ceil((hi - lo) * self.ppu).astype(int) + 1
            self._map = self._draw_road(int(shape[0]), int(shape[1]), self.ppu, lo)
        else:
            self._map, self.ppu, self.origin = self._fit(size)
        # What does not change from frame to frame, computed once with the per-frame
        # arithmetic: north-up, the window's rotation and where the car sits in the map's
        # frame of the window; heading-up, the drawn car.
        self._north = self._window_linear(-np.pi / 2)
        self._north_shift = self._north @ self.car_pixel
        self._car_up = _fixed(self._car_polygon(self.car_pixel, -np.pi / 2, self.ppu))

    def _fit(self, size: int, margin: float = 2.0) -> tuple[np.ndarray, float, np.ndarray]:
        """The whole track drawn into a ``size`` x ``size`` frame, its scale and origin."""
        lo, hi = self.track.bounds(margin=margin)
        ppu = size / float((hi - lo).max())
        origin = (lo + hi) / 2 - size / (2 * ppu)
        return self._draw_road(size, size, ppu, origin), ppu, origin

    def _draw_road(self, width: int, height: int, ppu: float, origin: np.ndarray) -> np.ndarray:
        """Grass with the road band (round-capped thick polyline = distance band) on it."""
        img = np.empty((height, width, 3), np.uint8)
        img[:] = GRASS
        pts = _fixed((self.track.vertices - origin) * ppu)
        thickness = max(1, int(round(self.track.width * ppu)))
        cv2.polylines(img, [pts], True, ROAD, thickness, cv2.LINE_AA, _SHIFT)
        line = max(1, int(round(0.15 * ppu)))
        cv2.polylines(img, [pts], True, CENTRE_LINE, line, cv2.LINE_AA, _SHIFT)
        return img

    def _car_polygon(self, centre: np.ndarray, heading: float, ppu: float) -> np.ndarray:
        """Triangle of the car, nose along ``heading`` (radians, image coordinates).

        Scalar arithmetic, operation for operation that of the 2-vectors (nose = centre +
        half fwd, rear -/+ 0.6 half side), hence the same values without a dozen tiny arrays.
        """
        fx, fy = float(np.cos(heading)), float(np.sin(heading))
        half = 0.5 * self.car_length * ppu
        cx, cy = float(centre[0]), float(centre[1])
        rx, ry = cx - half * fx, cy - half * fy
        wide = 0.6 * half
        return np.array(
            [
                [cx + half * fx, cy + half * fy],
                [rx + wide * -fy, ry + wide * fx],
                [rx - wide * -fy, ry - wide * fx],
            ]
        )

    @staticmethod
    def _window_linear(up: float) -> np.ndarray:
        """Columns: the map directions of the window's x (right) and y (down) axes, for a
        window whose "up" points along ``up`` (radians, map coordinates)."""
        h = np.array([np.cos(up), np.sin(up)])
        r = np.array([-h[1], h[0]])
        return np.column_stack([r, -h])

    def frame(self, state: CarState) -> np.ndarray:
        """The ``size`` x ``size`` RGB frame of ``state`` in the configured view."""
        if self.view == "track":
            img = self._map.copy()
            centre = (np.array([state.x, state.y]) - self.origin) * self.ppu
            tri = self._car_polygon(centre, state.heading, self.ppu)
            cv2.fillPoly(img, [_fixed(tri)], CAR, cv2.LINE_AA, _SHIFT)
            return img
        return self._draw(state, (self.size, self.size), None)

    def frame_region(self, state: CarState, out: np.ndarray) -> np.ndarray:
        """The top-left ``n`` x ``n`` pixels of :meth:`frame` drawn into ``out`` (n, n, 3).

        The same pixels: ``cv2.warpAffine`` computes each destination pixel from its own
        coordinates, so a smaller destination is the frame's corner, and the car is drawn
        on it only where it lies inside with a margin (else the whole frame is drawn and
        its corner copied). ``out`` is reused from frame to frame (the HOG of the driving
        features reads only such a corner: :attr:`HogFeatures.region_size`).
        """
        n = out.shape[0]
        if out.shape != (n, n, 3) or out.dtype != np.uint8 or not 0 < n <= self.size:
            raise ValueError(f"out must be an (n, n, 3) uint8 array, n <= {self.size}")
        if self.view != "track":
            tri = self._car_triangle(state)
            if int(tri.max()) < (n - 2) * _SCALE:  # (shift-4 fixed point) the car is inside
                return self._draw(state, (n, n), out, tri)
        out[...] = self.frame(state)[:n, :n]
        return out

    def _car_triangle(self, state: CarState) -> np.ndarray:
        """The drawn car in the car-centred window (fixed-point pixels)."""
        if self.view == "car":
            return self._car_up
        return _fixed(self._car_polygon(self.car_pixel, state.heading, self.ppu))

    def _draw(
        self,
        state: CarState,
        size: tuple[int, int],
        out: np.ndarray | None,
        tri: np.ndarray | None = None,
    ) -> np.ndarray:
        """The car-centred window of ``size`` pixels from the top-left (into ``out``)."""
        aligned = self.view == "car"
        if aligned:
            linear = self._window_linear(state.heading)
            shift = linear @ self.car_pixel
        else:
            linear, shift = self._north, self._north_shift
        inverse = np.empty((2, 3))
        inverse[:, :2] = linear
        inverse[:, 2] = (np.array([state.x, state.y]) - self.origin) * self.ppu - shift
        img = cv2.warpAffine(
            self._map,
            inverse,
            size,
            dst=out,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=GRASS,
        )
        if tri is None:
            tri = self._car_triangle(state)
        cv2.fillPoly(img, [tri], CAR, cv2.LINE_AA, _SHIFT)
        return img

    def overview(self, states: Sequence[CarState], size: int = 800) -> np.ndarray:
        """Whole-track picture with the driven path, crash points and the start marked."""
        lo, hi = self.track.bounds()
        img, ppu, origin = self._fit(size, margin=0.08 * float((hi - lo).max()))
        if len(states) == 0:
            return img
        xy = np.array([[s.x, s.y] for s in states])
        crashes = np.array([s.crashes for s in states])
        starts = np.flatnonzero(np.diff(crashes, prepend=crashes[0]) != 0)
        pieces = np.split(np.arange(len(states)), starts)
        for piece in pieces:
            if len(piece) >= 2:
                pts = _fixed((xy[piece] - origin) * ppu)
                cv2.polylines(img, [pts], False, PATH, 2, cv2.LINE_AA, _SHIFT)
        for i in starts:
            if states[i].last_crash is not None:
                cx, cy = (np.array(states[i].last_crash) - origin) * ppu
                c = (int(round(cx)), int(round(cy)))
                cv2.drawMarker(img, c, CRASH, cv2.MARKER_TILTED_CROSS, 16, 3, cv2.LINE_AA)
        start = (xy[0] - origin) * ppu
        cv2.circle(img, (int(round(start[0])), int(round(start[1]))), 6, START, -1, cv2.LINE_AA)
        text = f"frames {len(states)}  crashes {crashes[-1] - crashes[0]}  "
        text += f"laps {states[-1].progress - states[0].progress:.2f}"
        cv2.putText(img, text, (10, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.8, START, 2, cv2.LINE_AA)
        return img
