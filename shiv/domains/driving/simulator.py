"""Car dynamics on a track (paper Sec. VI-A.1).

The car's state is its position and heading. A control turns the heading instantly by
-15, 0 or +15 degrees, then the car advances at constant unit speed. Leaving the road is a
crash: it is counted and the car is put back on the centre line a little further along the
track, heading along the road.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from shiv.domains.driving.track import Track

STEER_DEGREES = (-15.0, 0.0, 15.0)
"""The paper's control set U = {-15, 0, +15} degrees; action i turns by STEER_DEGREES[i]."""


@dataclass(frozen=True)
class CarState:
    """Everything that evolves during an episode (the track is fixed per trial).

    ``progress`` counts laps driven (arc length along the centre line / perimeter, signed,
    so driving backwards undoes progress); ``s`` is the current arc-length position used to
    unwrap it. ``last_crash`` is where the car last left the road (None before any crash).
    """

    x: float
    y: float
    heading: float
    s: float
    progress: float = 0.0
    crashes: int = 0
    steps: int = 0
    last_crash: tuple[float, float] | None = None


class CarSimulator:
    """Steps a :class:`CarState` on a :class:`Track`.

    Parameters
    ----------
    track:
        The road.
    speed:
        Distance travelled per frame (the paper's "unit speed").
    steer_degrees:
        Heading change of each discrete action.
    heading_noise_deg:
        Standard deviation (degrees) of a Gaussian disturbance added to the heading every
        frame (wind, wheel slip). 0 (the default) gives the paper's noiseless dynamics;
        noise is an option (a car that stops steering then drifts off the straights too).
    respawn_advance:
        How far along the centre line past the exit point the car is put back after a
        crash (world units), so it resumes "nearby" rather than exactly where it failed.
    """

    def __init__(
        self,
        track: Track,
        speed: float = 1.0,
        steer_degrees: tuple[float, ...] = STEER_DEGREES,
        heading_noise_deg: float = 0.0,
        respawn_advance: float = 2.0,
    ) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        if heading_noise_deg < 0:
            raise ValueError(f"heading_noise_deg must be >= 0, got {heading_noise_deg}")
        self.track = track
        self.speed = float(speed)
        self.steer = np.radians(np.asarray(steer_degrees, dtype=float))
        self.heading_noise = float(np.radians(heading_noise_deg))
        self.respawn_advance = float(respawn_advance)

    def start_state(self, s: float, lateral: float = 0.0, heading_offset: float = 0.0) -> CarState:
        """A state at arc length ``s``, shifted ``lateral`` units to the left of the centre
        line and turned ``heading_offset`` radians from the road's direction."""
        x, y, heading = self.track.pose_at(s)
        normal = np.array([-np.sin(heading), np.cos(heading)])
        xy = np.array([x, y]) + lateral * normal
        proj = self.track.project(xy)
        return CarState(
            x=float(xy[0]),
            y=float(xy[1]),
            heading=heading + heading_offset,
            s=float(proj.s[0]),
        )

    def step(
        self, state: CarState, action: int, rng: np.random.Generator | None = None
    ) -> tuple[CarState, bool]:
        """Apply one action; returns the next state and whether the car crashed.

        ``rng`` draws the heading disturbance; it is required when ``heading_noise_deg > 0``.
        """
        turn = self.steer[action]
        if self.heading_noise > 0:
            if rng is None:
                raise ValueError("rng is required when heading_noise_deg > 0")
            turn += self.heading_noise * rng.standard_normal()
        heading = float(np.angle(np.exp(1j * (state.heading + turn))))
        x = state.x + self.speed * np.cos(heading)
        y = state.y + self.speed * np.sin(heading)
        proj = self.track.project(np.array([x, y]))
        s_new = float(proj.s[0])
        progress = state.progress + self._wrap(s_new - state.s) / self.track.perimeter
        crashed = bool(proj.distance[0] > self.track.width / 2)
        if not crashed:
            nxt = replace(
                state,
                x=float(x),
                y=float(y),
                heading=float(heading),
                s=s_new,
                progress=progress,
                steps=state.steps + 1,
            )
            return nxt, False
        s_back = s_new + self.respawn_advance
        rx, ry, rheading = self.track.pose_at(s_back)
        s_back %= self.track.perimeter
        progress += self._wrap(s_back - s_new) / self.track.perimeter
        nxt = CarState(
            x=rx,
            y=ry,
            heading=rheading,
            s=s_back,
            progress=progress,
            crashes=state.crashes + 1,
            steps=state.steps + 1,
            last_crash=(float(x), float(y)),
        )
        return nxt, True

    def _wrap(self, ds: float) -> float:
        """Signed arc-length difference mapped into (-perimeter/2, perimeter/2]."""
        p = self.track.perimeter
        return float((ds + p / 2) % p - p / 2)
