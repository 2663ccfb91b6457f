"""``DrivingEnv``: the paper's driving simulator as a :class:`~shiv.domains.base.ShivEnv`
(Sec. VI-A.1, Fig. 3, Fig. 6, Table I).

The trial seed fixes the polygonal track; the car drives at unit speed and each of the
three actions turns it by -15, 0 or +15 degrees. The observation is the HOG vector of a
bird's-eye RGB frame pyrDown-ed to 125x125; the cost is the number of crashes (times the
car left the road) in the episode; the supervisor is a depth-limited search through a copy
of the dynamics that never renders.
"""

from __future__ import annotations

import struct
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from gymnasium import spaces

from shiv.domains.base import ShivEnv
from shiv.domains.driving.features import HogFeatures
from shiv.domains.driving.render import TrackRenderer
from shiv.domains.driving.simulator import STEER_DEGREES, CarSimulator, CarState
from shiv.domains.driving.supervisor import SearchSupervisor
from shiv.domains.driving.track import generate_track


@dataclass(frozen=True)
class DrivingSnapshot:
    """What :meth:`DrivingEnv.get_state` returns (picklable)."""

    car: CarState
    rng: dict[str, Any]


class DrivingEnv(ShivEnv):
    """Keep a car on a random polygonal track from HOG features of a bird's-eye view.

    Parameters
    ----------
    trial_seed:
        Fixes the track (Gaussian samples -> convex hull with 5-7 edges).
    track_perimeter:
        Centre-line length in world units; at unit speed a lap takes this many frames
        (600: the authors' two-lap D0 is 1200 frames).
    road_width:
        Width of the road band in world units. The car turns 15 degrees a frame at unit
        speed (turning radius 3.8), so a road of 6 needs steering to stay on at the sharp
        corners and, because the heading moves in 15-degree steps, along the straights too.
    track_points:
        Gaussian samples per hull attempt.
    speed:
        Distance per frame.
    heading_noise_deg:
        Std of the per-frame Gaussian heading disturbance (drawn from ``self.np_random``).
        Default 0: the paper's car is noiseless ("a control input instantly changes the
        angle at a unit speed"), so a roll-out is fixed by the policy and the start noise.
        Noise (e.g. 3 degrees: the car also drifts off the straights) is an option, for
        ablations; it is not what the paper describes.
    view, render_size, view_extent, car_length:
        The bird's-eye frame (see :mod:`shiv.domains.driving.render` for why the default is
        ``"car_north"``, car-centred and north up; ``"car"`` also turns it with the car,
        ``"track"`` shows the whole track); frame side in
        pixels (125 * 2**k); width of the car-centred window in world units; length of the drawn
        car in world units.
    hog_win_size, hog_block_size, hog_block_stride, hog_cell_size, hog_nbins, hog_win_stride:
        OpenCV HOG geometry on the 125x125 frame (default 27,225 features; the authors'
        32, 16, 8, 8, 9, 8 gives 46,656).
    hog_compact:
        Observe each distinct HOG block once, scaled by sqrt of the number of windows that
        hold it (2,025 values standing exactly for the 27,225: same inner products and
        distances; see :mod:`shiv.domains.driving.features`); False: the full descriptor.
    search_depth, search_coast, search_centre_weight:
        The supervisor's look-ahead (see :class:`SearchSupervisor`).
    start_jitter, start_lateral, start_heading_deg:
        Half-ranges of the uniform start noise drawn at ``reset``: arc length, sideways
        offset (world units) and heading (degrees).
    max_episode_steps:
        Truncate episodes after this many frames (None: never; the learner sets horizons).
    render_mode:
        None or ``"rgb_array"`` (``render()`` returns the bird's-eye frame).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}
    control_type = "discrete"
    cost_unit = "crashes"

    def __init__(
        self,
        trial_seed: int = 0,
        track_perimeter: float = 600.0,
        road_width: float = 6.0,
        track_points: int = 10,
        speed: float = 1.0,
        heading_noise_deg: float = 0.0,
        view: str = "car_north",
        render_size: int = 250,
        view_extent: float = 30.0,
        car_length: float = 4.0,
        hog_win_size: int = 40,
        hog_block_size: int = 8,
        hog_block_stride: int = 8,
        hog_cell_size: int = 8,
        hog_nbins: int = 9,
        hog_win_stride: int = 8,
        hog_compact: bool = True,
        search_depth: int = 2,
        search_coast: int = 0,
        search_centre_weight: float = 0.0,
        start_jitter: float = 5.0,
        start_lateral: float = 0.5,
        start_heading_deg: float = 5.0,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be None or >= 1, got {max_episode_steps}")
        self.trial_seed = int(trial_seed)
        self.render_mode = render_mode
        self.max_episode_steps = max_episode_steps
        self.start_jitter = float(start_jitter)
        self.start_lateral = float(start_lateral)
        self.start_heading = np.radians(float(start_heading_deg))
        self.track = generate_track(
            np.random.default_rng(self.trial_seed),
            perimeter=track_perimeter,
            width=road_width,
            n_points=track_points,
        )
        self.simulator = CarSimulator(self.track, speed=speed, heading_noise_deg=heading_noise_deg)
        self.supervisor = SearchSupervisor(
            self.track,
            depth=search_depth,
            coast=search_coast,
            speed=speed,
            centre_weight=search_centre_weight,
        )
        self.renderer = TrackRenderer(
            self.track,
            size=render_size,
            view=view,
            view_extent=view_extent,
            car_length=car_length,
        )
        self.features = HogFeatures(
            render_size=render_size,
            win_size=hog_win_size,
            block_size=hog_block_size,
            block_stride=hog_block_stride,
            cell_size=hog_cell_size,
            nbins=hog_nbins,
            win_stride=hog_win_stride,
            compact=hog_compact,
        )
        self.action_space = spaces.Discrete(len(STEER_DEGREES))
        self.observation_space = spaces.Box(
            np.zeros(self.features.dim, dtype=np.float32),
            self.features.upper_bounds,
            dtype=np.float32,
        )
        self.start_s = float(self.track.lengths[0] / 2)
        self._state = self.simulator.start_state(self.start_s)

    @property
    def feature_dim(self) -> int:
        """Length of the HOG descriptor the observation stands for (27,225 by default)."""
        return self.features.descriptor_dim

    @property
    def feature_weights(self) -> np.ndarray:
        """Descriptor values each observed value stands for (see ``hog_compact``)."""
        return self.features.multiplicity

    #: Bytes of observations remembered by the car's pose (0: none). A frame is a function
    #: of (x, y, heading) alone on a given track, and a run meets many poses again: its
    #: evaluation episodes start from the same poses at every iteration and follow them
    #: while the policies agree (17-21 % of a paper-scale run's frames on development track
    #: 5003). 32 MB hold the latest 4,142 frames of the default 2,025 features.
    OBSERVATION_MEMORY_BYTES = 2**25

    def _observe(self) -> np.ndarray:
        """The HOG vector of the current frame, from the corner of it the HOG reads
        (:meth:`TrackRenderer.frame_region`, :meth:`HogFeatures.of_region`: the same vector
        as ``features(renderer.frame(state))``), drawn into a buffer reused every step; a
        pose met among the latest ones is not drawn again (a copy of its vector)."""
        st = self._state
        key = struct.pack("3d", st.x, st.y, st.heading)
        memory = self.__dict__.get("_memory")
        if memory is None:
            memory = self._memory = OrderedDict()
        known = memory.get(key)
        if known is not None:
            memory.move_to_end(key)
            return known.copy()
        n = self.features.region_size
        region = self.__dict__.get("_region")
        if region is None or region.shape[0] != n:
            region = self._region = np.empty((n, n, 3), np.uint8)
        observation = self.features.of_region(self.renderer.frame_region(st, region))
        capacity = self.OBSERVATION_MEMORY_BYTES // max(observation.nbytes, 1)
        if capacity > 0:
            memory[key] = observation
            while len(memory) > capacity:
                memory.popitem(last=False)
            return observation.copy()
        return observation

    def _info(self, crashed: bool = False) -> dict[str, Any]:
        st = self._state
        return {
            "crashes": st.crashes,
            "crashed": crashed,
            "lap_progress": st.progress,
            "steps": st.steps,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Put the car near the start (middle of the first edge) with small uniform noise;
        ``options={"evaluation": True}`` (an evaluation episode) anywhere along the lap."""
        super().reset(seed=seed)
        rng = self.np_random
        if (options or {}).get("evaluation", False):
            start = rng.uniform(0.0, self.track.perimeter)
        else:
            start = self.start_s + rng.uniform(-self.start_jitter, self.start_jitter)
        self._state = self.simulator.start_state(
            start,
            lateral=rng.uniform(-self.start_lateral, self.start_lateral),
            heading_offset=rng.uniform(-self.start_heading, self.start_heading),
        )
        return self._observe(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Steer by ``STEER_DEGREES[action]`` and advance; reward -1 on a crash, else 0."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an int in {{0, 1, 2}}, got {action!r}")
        self._state, crashed = self.simulator.step(self._state, int(action), self.np_random)
        truncated = (
            self.max_episode_steps is not None and self._state.steps >= self.max_episode_steps
        )
        return self._observe(), -float(crashed), False, bool(truncated), self._info(crashed)

    def render(self) -> np.ndarray | None:
        """The bird's-eye RGB frame the observation is computed from (``rgb_array``)."""
        if self.render_mode == "rgb_array":
            return self.renderer.frame(self._state)
        return None

    def expert_action(self) -> int:
        """The search supervisor's action at the current state (one query)."""
        st = self._state
        return self.supervisor.act(st.x, st.y, st.heading, st.s)

    def get_state(self) -> DrivingSnapshot:
        """Snapshot: the car (pose, arc position, lap progress, crash and step counts) and
        the random generator, so that stepping on from a restored state repeats itself."""
        return DrivingSnapshot(car=self._state, rng=self.np_random.bit_generator.state)

    def set_state(self, state: Any) -> None:
        """Restore a :meth:`get_state` snapshot (the track is fixed by ``trial_seed``)."""
        if not isinstance(state, DrivingSnapshot):
            raise TypeError(
                f"state must be a DrivingSnapshot from get_state(), got {type(state).__name__}"
            )
        self._state = state.car
        self.np_random.bit_generator.state = state.rng

    def episode_cost(self) -> float:
        """Crashes since the last reset (paper Fig. 3's performance measure)."""
        return float(self._state.crashes)

    def observation_frame(self, state: DrivingSnapshot | None = None) -> np.ndarray:
        """The 125x125 RGB frame the policy's HOG features come from."""
        st = self._state if state is None else state.car
        return self.features.downsample(self.renderer.frame(st))

    def save_rollout_pictures(
        self, states: Sequence[Any], out_dir: Path, frame_index: int | None = None
    ) -> list[Path]:
        """Write ``track.png`` (driven path, crashes marked with red crosses) and
        ``frame.png`` (the 125x125 frame the policy saw at ``frame_index``, default the
        middle of the roll-out, enlarged 4x with nearest-neighbour pixels)."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        written: list[Path] = []
        track_png = out / "track.png"
        picture = self.renderer.overview([s.car for s in states])
        cv2.imwrite(str(track_png), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
        written.append(track_png)
        if len(states):
            i = len(states) // 2 if frame_index is None else int(frame_index)
            small = self.observation_frame(states[i])
            big = cv2.resize(small, None, fx=4, fy=4, interpolation=cv2.INTER_NEAREST)
            frame_png = out / "frame.png"
            cv2.imwrite(str(frame_png), cv2.cvtColor(big, cv2.COLOR_RGB2BGR))
            written.append(frame_png)
        return written
