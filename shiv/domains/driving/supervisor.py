"""The driving supervisor: a depth-limited search through the car's dynamics.

Paper Sec. VI-A.1: "the supervisor is provided by an algorithm that uses state space search
through the driving simulator to plan the next control. The supervisor is only allowed to
search a finite amount a time ahead in the game and is prone to error". This planner expands
every sequence of ``depth`` steering actions (3**depth leaves, vectorised, geometry only: no
rendering), then continues each leaf straight ahead for ``coast`` more frames, and scores it
by the arc length gained along the track minus a penalty on the distance from the centre
line, with a large penalty for leaving the road. Its first action is returned. It plans on
the noiseless dynamics (the simulator's, by default). With a short horizon (default 2
frames) it sees a sharp corner too late now and then and crashes, like the paper's
supervisor (5.9 crashes a lap; ours ~1.25 in a 700-frame roll-out, about 1.2 laps, on
development tracks 5000-5007, see ``studies/driving_calibration.py``).
"""

from __future__ import annotations

import itertools

import numpy as np

from shiv.domains.driving.simulator import STEER_DEGREES
from shiv.domains.driving.track import Track


class SearchSupervisor:
    """Finite-horizon search planner over the discrete steering actions.

    Parameters
    ----------
    track:
        The road to plan on.
    depth:
        Number of branching steps (3**depth action sequences are evaluated).
    coast:
        Extra frames each sequence is continued without steering, to look a little further
        than the branching depth at low cost.
    speed, steer_degrees:
        The car's dynamics (must match the simulator's).
    crash_penalty:
        Score lost by a sequence that leaves the road, scaled by how early it does
        (an early crash is worse than a late one).
    centre_weight:
        Score lost per unit of mean distance from the centre line along the sequence.
    """

    def __init__(
        self,
        track: Track,
        depth: int = 2,
        coast: int = 0,
        speed: float = 1.0,
        steer_degrees: tuple[float, ...] = STEER_DEGREES,
        crash_penalty: float = 100.0,
        centre_weight: float = 0.0,
    ) -> None:
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        if coast < 0:
            raise ValueError(f"coast must be >= 0, got {coast}")
        self.track = track
        self.depth = int(depth)
        self.coast = int(coast)
        self.speed = float(speed)
        self.crash_penalty = float(crash_penalty)
        self.centre_weight = float(centre_weight)
        steer = np.radians(np.asarray(steer_degrees, dtype=float))
        n_actions = len(steer)
        seqs = np.array(list(itertools.product(range(n_actions), repeat=self.depth)))
        self._first = seqs[:, 0]
        turns = steer[seqs]
        straight = np.zeros((len(seqs), self.coast))
        self._cum_turn = np.cumsum(np.concatenate([turns, straight], axis=1), axis=1)
        self._n_actions = n_actions
        self._straight = int(np.argmin(np.abs(steer)))

    def act(self, x: float, y: float, heading: float, s: float) -> int:
        """The planned action from pose (x, y, heading) at arc length ``s``."""
        headings = heading + self._cum_turn
        steps = self.speed * np.stack([np.cos(headings), np.sin(headings)], axis=2)
        paths = np.array([x, y]) + np.cumsum(steps, axis=1)
        n_seq, horizon, _ = paths.shape
        proj = self.track.project(paths.reshape(-1, 2))
        dist = proj.distance.reshape(n_seq, horizon)
        arc = proj.s.reshape(n_seq, horizon)
        off = dist > self.track.width / 2
        crashed = off.any(axis=1)
        first_off = np.where(crashed, off.argmax(axis=1), horizon)
        p = self.track.perimeter
        gained = (arc[:, -1] - s + p / 2) % p - p / 2
        alive = np.arange(horizon)[None, :] < first_off[:, None]
        mean_dist = (dist * alive).sum(axis=1) / np.maximum(alive.sum(axis=1), 1)
        score = (
            np.where(crashed, 0.0, gained)
            - self.centre_weight * mean_dist
            - crashed * self.crash_penalty * (horizon + 1 - first_off) / horizon
        )
        best = np.full(self._n_actions, -np.inf)
        np.maximum.at(best, self._first, score)
        best[self._straight] += 1e-9
        return int(np.argmax(best))
