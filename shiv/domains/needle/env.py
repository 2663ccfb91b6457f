"""The needle-insertion environment: correct a bad needle pose to the insertion pose.

Paper Sec. VI-A.3: a surgeon corrected a needle from an attempted insertion pose P0 to the
goal pose P_G on a da Vinci Research Kit; the state is the 4x4 pose P flattened (16 dims),
the control a 6-vector of the Lie algebra se(3), the cost the final translational distance
to the goal in centimetres. The surgeon's recordings are not public, so the demonstrator
here is synthetic (see :meth:`NeedleEnv.demo_action`).

Conventions (fixed throughout the domain):

* Units: centimetres for translation, radians for rotation. A twist is ``(v, w)``,
  translation first (see :mod:`shiv.domains.needle.se3`).
* Controls act in the needle's *body* frame: ``P <- P exp(u + w_t)`` with small Gaussian
  process noise ``w_t``.
* Hence the expert's error transform is ``C = P^-1 P_G`` (so that ``P exp(log C) = P_G``).
  The paper writes ``C = P P_G^-1``; with spatial-frame controls ``P <- exp(u) P`` that is
  the inverse of the error ``P_G P^-1``, so a step along its log moves away from the goal
  (one would step along ``-log C``). With body-frame controls the matching error is
  ``P^-1 P_G``, used here; the step direction is checked by the tests (the expert
  converges).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from shiv.domains.base import ShivEnv
from shiv.domains.needle import se3
from shiv.domains.needle.render import save_tip_path

GOAL_ROTATION_VECTOR = np.array([0.3, -0.2, 0.5])
GOAL_TRANSLATION = np.array([1.0, 0.5, -0.5])
START_DIRECTION = np.array([1.0, -2.0, 1.5]) / np.linalg.norm([1.0, -2.0, 1.5])
START_ROTATION_AXIS = np.array([1.0, 1.0, -0.5]) / np.linalg.norm([1.0, 1.0, -0.5])

_LABEL_STREAM = 1
_DEMO_STREAM = 2


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    """Validate a scalar parameter: finite and > 0 (or >= 0)."""
    value = float(value)
    ok = np.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {bound}, got {value!r}")
    return value


class NeedleEnv(ShivEnv):
    """Needle insertion in SE(3) with a synthetic supervisor and demonstrator.

    Parameters
    ----------
    trial_seed:
        Fixes the trial: the start translation ~ N(nominal start, trial_start_variance I).
    horizon:
        Steps of a roll-out; the episode is truncated after this many steps.
    demo_horizon:
        Steps of one demonstration (paper: about 80; 3 demos give |D0| = 240).
    control_magnitude:
        ||c_bar_D||: the expert's step length, the mean control magnitude of the
        demonstrations (paper Sec. VI-A.3). The default 0.042 is the mean ||u|| (0.0417) of the
        synthetic demonstrations (3 x 80 steps) with the default demonstrator settings.
    demo_speed:
        The demonstrator's nominal cruising step (twist norm per step).
    approach_radius:
        Twist norm below which expert and demonstrator slow down in proportion to the
        remaining error, so that they settle on the goal instead of chattering around it
        with a fixed step (near the goal the expert is u = c * control_magnitude / radius).
    start_distance, start_rotation_deg:
        Offset of the nominal start P0 from the goal P_G (cm, degrees).
    trial_start_variance:
        Isotropic variance (cm^2) of the start translation across trials (paper: 0.1).
    episode_start_std:
        Extra per-episode jitter (cm) of the start translation, drawn at reset.
    noise_translation, noise_rotation:
        Standard deviations of the process noise added to each control (cm, rad).
    label_noise_std:
        Std of the zero-mean noise on the supervisor's labels (paper Sec. V, u ~ pi(x) + eps).
    demo_noise, demo_noise_correlation, demo_speed_jitter:
        The demonstrator's low-pass direction noise (relative to its step), its AR(1)
        correlation per step, and the relative spread of its speed.
    max_control:
        Bound of every control component: the action space is [-max_control, max_control]^6.
    workspace_radius:
        The episode terminates if the needle tip gets farther than this from the goal (cm).
    """

    control_type = "continuous"
    cost_unit = "cm"
    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        trial_seed: int = 0,
        horizon: int = 120,
        demo_horizon: int = 80,
        control_magnitude: float = 0.042,
        demo_speed: float = 0.05,
        start_distance: float = 3.0,
        start_rotation_deg: float = 30.0,
        trial_start_variance: float = 0.1,
        episode_start_std: float = 0.02,
        noise_translation: float = 0.02,
        noise_rotation: float = 0.005,
        label_noise_std: float = 0.002,
        demo_noise: float = 0.3,
        demo_noise_correlation: float = 0.9,
        demo_speed_jitter: float = 0.3,
        approach_radius: float = 0.25,
        max_control: float = 1.0,
        workspace_radius: float = 100.0,
    ) -> None:
        if int(horizon) < 1:
            raise ValueError(f"horizon must be a positive number of steps, got {horizon!r}")
        if int(demo_horizon) < 1:
            raise ValueError(
                f"demo_horizon must be a positive number of steps, got {demo_horizon!r}"
            )
        if not 0.0 <= float(demo_noise_correlation) < 1.0:
            raise ValueError(
                f"demo_noise_correlation must lie in [0, 1), got {demo_noise_correlation!r}"
            )
        self.trial_seed = int(trial_seed)
        self.horizon = int(horizon)
        self.demo_horizon = int(demo_horizon)
        self.control_magnitude = _positive("control_magnitude", control_magnitude)
        self.demo_speed = _positive("demo_speed", demo_speed)
        self.start_distance = _positive("start_distance", start_distance, allow_zero=True)
        self.start_rotation_deg = float(start_rotation_deg)
        self.trial_start_variance = _positive(
            "trial_start_variance", trial_start_variance, allow_zero=True
        )
        self.episode_start_std = _positive("episode_start_std", episode_start_std, True)
        self.noise_translation = _positive("noise_translation", noise_translation, True)
        self.noise_rotation = _positive("noise_rotation", noise_rotation, True)
        self.label_noise_std = _positive("label_noise_std", label_noise_std, True)
        self.demo_noise = _positive("demo_noise", demo_noise, True)
        self.demo_noise_correlation = float(demo_noise_correlation)
        self.demo_speed_jitter = _positive("demo_speed_jitter", demo_speed_jitter, True)
        self.approach_radius = _positive("approach_radius", approach_radius)
        self.max_control = _positive("max_control", max_control)
        self.workspace_radius = _positive("workspace_radius", workspace_radius)

        self.goal_pose = se3.exp(np.concatenate([np.zeros(3), GOAL_ROTATION_VECTOR]))
        self.goal_pose[:3, 3] = GOAL_TRANSLATION
        self.nominal_start_pose = self._nominal_start()
        trial_rng = np.random.default_rng(self.trial_seed)
        self.trial_start_pose = self.nominal_start_pose.copy()
        self.trial_start_pose[:3, 3] += trial_rng.normal(
            0.0, np.sqrt(self.trial_start_variance), size=3
        )

        bound = np.full((4, 4), 1.0 + 1e-6)
        bound[:3, 3] = 10.0 * (self.workspace_radius + np.abs(GOAL_TRANSLATION).max())
        self.observation_space = spaces.Box(-bound.ravel(), bound.ravel(), dtype=np.float64)
        self.action_space = spaces.Box(
            -self.max_control, self.max_control, shape=(6,), dtype=np.float64
        )
        self._noise_std = np.array([self.noise_translation] * 3 + [self.noise_rotation] * 3)
        self._pose = self.trial_start_pose.copy()
        self._t = 0
        self._episode_key = 0
        self._demo_dir_noise = np.zeros(6)
        self._demo_speed_noise = 0.0

    def _nominal_start(self) -> np.ndarray:
        """P0: goal rotated by start_rotation_deg about a fixed axis, start_distance away."""
        angle = np.deg2rad(self.start_rotation_deg)
        rot = se3.so3_exp(START_ROTATION_AXIS * angle)
        pose = np.eye(4)
        pose[:3, :3] = self.goal_pose[:3, :3] @ rot
        pose[:3, 3] = GOAL_TRANSLATION + self.start_distance * START_DIRECTION
        return pose

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the trial's start pose plus a small per-episode jitter."""
        super().reset(seed=seed)
        self._pose = self.trial_start_pose.copy()
        self._pose[:3, 3] += self.np_random.normal(0.0, self.episode_start_std, size=3)
        self._t = 0
        self._episode_key = int(self.np_random.integers(2**63 - 1))
        self._demo_dir_noise = self.np_random.normal(0.0, 1.0, size=6)
        self._demo_speed_noise = float(self.np_random.normal())
        return self._observation(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the twist ``action`` (clipped to the action box) in the body frame."""
        u = np.asarray(action, dtype=float)
        if u.shape != (6,) or not np.all(np.isfinite(u)):
            raise ValueError(f"action must be a finite se(3) twist of shape (6,), got {action!r}")
        u = np.clip(u, -self.max_control, self.max_control)
        noise = self.np_random.normal(0.0, self._noise_std)
        self._pose = se3.project(self._pose @ se3.exp(u + noise))
        self._advance_demo_noise()
        self._t += 1
        dist = self.distance_to_goal()
        terminated = bool(dist > self.workspace_radius)
        truncated = self._t >= self.horizon
        return self._observation(), -dist, terminated, truncated, self._info()

    def lockstep_episodes(
        self,
        act: Callable[[np.ndarray], Any],
        horizon: int,
        seeds: Sequence[int],
        options: dict[str, Any] | None = None,
    ) -> list[tuple[float, dict[str, float]]] | None:
        """The episodes of :func:`shiv.rollout.run_episodes`, stepped in lockstep: same costs.

        Every episode is reset as on its own (its own generator from its seed, the same
        draws), then at each step ``act`` gives each live episode's control from its own
        observation, in turn, and each draws its process noise from its own generator; the
        poses of all of them are moved at once by :func:`se3.exp_batch` and
        :func:`se3.project_batch`, which give :func:`se3.exp` and :func:`se3.project`'s
        bits. An episode stops where :meth:`step` would stop it (terminated far from the
        goal, truncated at ``self.horizon``) or after ``horizon`` steps. Nothing reads the
        demonstrator's noise in these episodes, so it is advanced only for the last one,
        which the env is left in, as after running the episodes one by one. ``act`` must be
        a function of the observation alone (a policy's controller, not the supervisor,
        which reads the env); a seed of None returns None (the episodes would share one
        generator): run them one by one.
        """
        if any(seed is None for seed in seeds):
            return None
        starts = []
        for seed in seeds:
            self.reset(seed=int(seed), options=options)
            starts.append(
                (
                    self._pose,
                    self.np_random,
                    self._episode_key,
                    self._demo_dir_noise,
                    self._demo_speed_noise,
                )
            )
        k = len(starts)
        if k == 0:
            return []
        poses = np.stack([start[0] for start in starts])
        generators = [start[1] for start in starts]
        steps = np.zeros(k, dtype=int)
        live = np.arange(k)
        goal = self.goal_pose[:3, 3]
        t = 0
        while t < horizon and live.size:
            twists = np.empty((live.size, 6))
            for row, i in enumerate(live):
                action = act(poses[i].ravel().copy())
                u = np.asarray(action, dtype=float)
                if u.shape != (6,) or not np.all(np.isfinite(u)):
                    raise ValueError(
                        f"action must be a finite se(3) twist of shape (6,), got {action!r}"
                    )
                u = np.clip(u, -self.max_control, self.max_control)
                twists[row] = u + generators[i].normal(0.0, self._noise_std)
            poses[live] = se3.project_batch(np.matmul(poses[live], se3.exp_batch(twists)))
            t += 1
            steps[live] = t
            far = se3.norms(poses[live, :3, 3] - goal) > self.workspace_radius
            live = live[~far] if t < self.horizon else live[:0]
        outcomes = []
        for i in range(k):
            self._pose = poses[i].copy()
            outcomes.append((float(self.episode_cost()), dict(self.episode_measures())))
        _, generator, key, dir_noise, speed_noise = starts[-1]
        self.np_random = generator
        self._episode_key = key
        self._demo_dir_noise = dir_noise
        self._demo_speed_noise = speed_noise
        for step in range(int(steps[-1])):
            self._t = step
            self._advance_demo_noise()
        self._t = int(steps[-1])
        return outcomes

    def _advance_demo_noise(self) -> None:
        """One AR(1) step of the demonstrator's smooth noise (a human's slow wobble).

        The innovations come from a generator keyed by (episode, step), so the noise is a
        fixed function of time in the episode and never disturbs the dynamics' stream.
        """
        rng = np.random.default_rng([self._episode_key, _DEMO_STREAM, self._t])
        rho = self.demo_noise_correlation
        scale = np.sqrt(1.0 - rho * rho)
        self._demo_dir_noise = rho * self._demo_dir_noise + scale * rng.normal(size=6)
        self._demo_speed_noise = rho * self._demo_speed_noise + scale * float(rng.normal())

    def _observation(self) -> np.ndarray:
        return self._pose.ravel().copy()

    def _info(self) -> dict[str, Any]:
        return {"distance": self.distance_to_goal(), "step": self._t}

    @property
    def pose(self) -> np.ndarray:
        """The current 4x4 needle pose (a copy)."""
        return self._pose.copy()

    def distance_to_goal(self) -> float:
        """Translational distance (cm) between the needle tip and the goal."""
        return float(np.linalg.norm(self._pose[:3, 3] - self.goal_pose[:3, 3]))

    def goal_twist(self) -> np.ndarray:
        """c = log(P^-1 P_G): the body-frame twist that would take P to P_G in one step."""
        return se3.log(se3.inverse(self._pose) @ self.goal_pose)

    def expert_action(self) -> np.ndarray:
        """The supervisor: step of length ||c_bar_D|| along c = log(P^-1 P_G), plus noise.

        Paper Sec. VI-A.3 normalises c to the demonstrations' mean control magnitude; the
        step is control_magnitude * min(1, ||c|| / approach_radius), so the expert settles
        on the goal instead of oscillating around it with a fixed step. Label noise (paper
        Sec. V) is drawn from a generator keyed by (episode, step): re-querying a restored
        snapshot gives the same label.
        """
        c = self.goal_twist()
        norm = float(np.linalg.norm(c))
        u = c * (self.control_magnitude / max(norm, self.approach_radius))
        rng = np.random.default_rng([self._episode_key, _LABEL_STREAM, self._t])
        u = u + rng.normal(0.0, self.label_noise_std, size=6)
        return np.clip(u, -self.max_control, self.max_control)

    def demo_action(self) -> np.ndarray:
        """A synthetic, human-like demonstration control (stand-in for Dr. Boyd's data).

        Heads along c = log(P^-1 P_G) with a speed that drifts around demo_speed (relative
        spread demo_speed_jitter, itself a smooth AR(1) process), a smooth AR(1) wobble of
        the direction (demo_noise relative to the step) that makes it drift off the
        geodesic, overshoot a little and correct, and a proportional slow-down within
        approach_radius. The wobble's state evolves in :meth:`step` and is part of the
        snapshot, so the demonstrator is a deterministic function of the snapshot. From the
        nominal start it reaches the goal in about 65-80 steps with the default settings.
        """
        c = self.goal_twist()
        norm = float(np.linalg.norm(c))
        if norm == 0.0:
            return np.zeros(6)
        speed_factor = float(
            np.clip(1.0 + self.demo_speed_jitter * self._demo_speed_noise, 0.3, 1.7)
        )
        cruise = self.demo_speed * speed_factor / np.sqrt(1.0 + self.demo_noise**2)
        step = cruise * min(1.0, norm / self.approach_radius)
        u = step * (c / norm + self.demo_noise * self._demo_dir_noise / np.sqrt(6.0))
        return np.clip(u, -self.max_control, self.max_control)

    def episode_cost(self) -> float:
        """Paper Sec. VI-A.3: Euclidean distance (cm) of the final tip position to the goal."""
        return self.distance_to_goal()

    def get_state(self) -> dict[str, Any]:
        """Snapshot: pose, step count, the episode's noise keys and the demonstrator's noise."""
        return {
            "pose": self._pose.copy(),
            "t": self._t,
            "episode_key": self._episode_key,
            "demo_dir_noise": self._demo_dir_noise.copy(),
            "demo_speed_noise": self._demo_speed_noise,
            "rng_state": self.np_random.bit_generator.state,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a snapshot from :meth:`get_state` (the process-noise stream included)."""
        pose = np.asarray(state["pose"], dtype=float)
        if pose.shape != (4, 4):
            raise ValueError(f"state['pose'] must be a 4x4 pose, got shape {pose.shape}")
        self._pose = pose.copy()
        self._t = int(state["t"])
        self._episode_key = int(state["episode_key"])
        self._demo_dir_noise = np.asarray(state["demo_dir_noise"], dtype=float).copy()
        self._demo_speed_noise = float(state["demo_speed_noise"])
        self.np_random.bit_generator.state = state["rng_state"]

    def save_rollout_pictures(self, states: Sequence[Any], out_dir: Path) -> list[Path]:
        """One PNG of the tip path (3-D and two projections) with start, goal and end."""
        if len(states) == 0:
            return []
        path = np.array([np.asarray(s["pose"])[:3, 3] for s in states])
        out = save_tip_path(path, self.goal_pose[:3, 3], Path(out_dir) / "needle_tip_path.png")
        return [out]
