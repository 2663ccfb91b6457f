"""Grasping in clutter (paper Sec. VI-A.2, Fig. 1b, Fig. 4) as a :class:`ShivEnv`.

A top-down table with one green target and five red obstacles, a 4-DOF arm (three revolute
joints and a parallel-jaw gripper) driven by end-effector velocity through a
Jacobian-transpose controller. Control u = (vx, vy, close) in [-1, 1]^2 x [0, 1]; close >= 0.5
closes the jaws. Observation (22 floats): (x, y, theta) of the target then the five
obstacles, the three relative joint angles, and the gripper closure in [0, 1] (0 open,
1 fully closed, as in the paper); positions and joint angles in the units set by
``position_unit`` and ``joint_angle_unit``.

Cost (paper Fig. 4): objects knocked off the table (centre outside it) plus 10 if the target
is not grasped at the end. Grasped: the target's centre lies between the jaws and the jaws
are closed on it (see :meth:`TableWorld.is_grasped`). The episode terminates on success,
once the target has been held for ``success_hold`` consecutive steps (nothing is left to
do, and the learner need not learn what to do afterwards); it also terminates if the
target falls off the table (the task can no longer be done) or if the physics produces a
non-finite or exploding state (logged; the last good state is kept). It is truncated after
``max_steps`` steps, and, with ``stall_steps``, once the arm and the gripper have not moved
for that many consecutive steps while nothing is grasped.
"""

from __future__ import annotations

import copy
import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from gymnasium import spaces

from shiv.domains.base import ShivEnv
from shiv.domains.grasping.arm import (
    ArmGeometry,
    ee_pose,
    inverse_kinematics,
    jacobian_transpose_step,
    wrap_angle,
)
from shiv.domains.grasping.demonstrator import HumanNoise, ScriptedReacher
from shiv.domains.grasping.layout import N_OBJECTS, TARGET, Table, sample_layout
from shiv.domains.grasping.render import SceneRenderer
from shiv.domains.grasping.world import TableWorld, WorldConfig, copy_state

logger = logging.getLogger(__name__)

OBS_DIM = 3 * N_OBJECTS + 3 + 1
START_XY = (50.0, 22.0)
_POS_BOUND = (-50.0, 150.0)


class GraspingEnv(ShivEnv):
    """Push-grasping in clutter; see the module docstring for the task, cost and episode end.

    Parameters
    ----------
    trial_seed:
        Fixes the clutter (obstacle poses) and the target's nominal pose.
    max_steps:
        Episode length cap (truncation).
    target_std:
        Std of the per-episode target position noise as a fraction of the table width.
    speed:
        End-effector speed (table units per second) commanded by |vx| = 1 or |vy| = 1.
    dt, substeps, damping:
        Control period (s), physics substeps per control step, pymunk velocity damping
        (fraction of velocity kept after one second; stands in for table friction).
    success_hold:
        Consecutive grasped steps that end the episode as a success.
    noise_std, noise_corr, hesitation_prob:
        The human stand-in's imprecision (see :class:`HumanNoise`).
    expert_noise:
        Whether the supervisor's labels carry the same human noise as the demonstrations.
    wide_corridor, push_while_closing, close_ramp, no_back_off:
        The demonstrator's smoother rules (see :mod:`shiv.domains.grasping.demonstrator`):
        never backwards inside a wide corridor behind the target; keep pushing while
        closing; close by a smooth ramp of the target's place between the jaws; open jaws
        closed on nothing without backing off. All off: the rules of the first demonstrator.
        The default (the first three on) is the candidate SPEC's pre-registered criterion
        chose with DAgger alone on development trials 5100-5119
        (``studies/grasping_demonstrator_calibration.py``; README, "Where each default
        comes from").
    stall_steps:
        End (truncate) an episode once the arm has not moved (no joint by more than 1e-3
        rad, the closure by no more than 1e-3) for this many consecutive steps while the
        target is not grasped; ``None`` (default): never.
    position_unit, joint_angle_unit:
        Units of the observation: object positions are reported in multiples of
        ``position_unit`` table units (default 4: the table is 25 wide) and joint angles in
        multiples of ``joint_angle_unit`` radians (default 0.05); object angles stay in
        radians. They set the length scales the policy's kernel sees:
        ``KernelRidge(kernel='rbf')`` with its default gamma = 1 / 22 learns something from
        these units but nothing from raw centimetres and radians (see
        ``studies/grasping_learnability.py``).
    render_mode:
        ``None`` or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    control_type = "continuous"
    cost_unit = "cost"

    def __init__(
        self,
        trial_seed: int = 0,
        max_steps: int = 200,
        target_std: float = 0.03,
        speed: float = 12.0,
        dt: float = 0.1,
        substeps: int = 8,
        damping: float = 0.05,
        success_hold: int = 10,
        noise_std: float = 0.2,
        noise_corr: float = 0.85,
        hesitation_prob: float = 0.03,
        expert_noise: bool = True,
        wide_corridor: bool = True,
        push_while_closing: bool = True,
        close_ramp: bool = True,
        no_back_off: bool = False,
        stall_steps: int | None = None,
        position_unit: float = 4.0,
        joint_angle_unit: float = 0.05,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        if target_std < 0:
            raise ValueError(f"target_std must be >= 0, got {target_std}")
        if speed <= 0 or dt <= 0 or substeps < 1:
            raise ValueError(
                f"speed and dt must be > 0 and substeps >= 1, got {speed}, {dt}, {substeps}"
            )
        if not 0.0 < damping <= 1.0:
            raise ValueError(f"damping must be in (0, 1], got {damping}")
        if position_unit <= 0 or joint_angle_unit <= 0:
            raise ValueError(
                f"position_unit and joint_angle_unit must be > 0, got {position_unit}, "
                f"{joint_angle_unit}"
            )
        if success_hold < 1:
            raise ValueError(f"success_hold must be >= 1, got {success_hold}")
        if stall_steps is not None and stall_steps < 1:
            raise ValueError(f"stall_steps must be None or >= 1, got {stall_steps}")
        self.stall_steps = None if stall_steps is None else int(stall_steps)
        self.trial_seed = int(trial_seed)
        self.max_steps = int(max_steps)
        self.target_std = float(target_std)
        self.speed = float(speed)
        self.success_hold = int(success_hold)
        self.expert_noise = bool(expert_noise)
        self.render_mode = render_mode
        self.position_unit = float(position_unit)
        self.joint_angle_unit = float(joint_angle_unit)
        self.geom = ArmGeometry()
        self.table = Table()
        config = WorldConfig(dt=dt, substeps=substeps, damping=damping, table=self.table)
        self.q_start = inverse_kinematics(self.geom, START_XY, math.pi / 2)
        self.layout = sample_layout(self.trial_seed, self.geom.base, START_XY)
        self.world = TableWorld(self.geom, self.layout.half_sizes, config)
        self.noise = HumanNoise(std=noise_std, corr=noise_corr, hesitation_prob=hesitation_prob)
        self.reacher = ScriptedReacher(
            self.world,
            wide_corridor=bool(wide_corridor),
            push_while_closing=bool(push_while_closing),
            close_ramp=bool(close_ramp),
            no_back_off=bool(no_back_off),
        )
        self._renderer: SceneRenderer | None = None

        low = np.concatenate(
            [
                np.tile([_POS_BOUND[0], _POS_BOUND[0], -math.pi], N_OBJECTS),
                self.geom.joint_lower,
                [0.0],
            ]
        )
        high = np.concatenate(
            [
                np.tile([_POS_BOUND[1], _POS_BOUND[1], math.pi], N_OBJECTS),
                self.geom.joint_upper,
                [1.0],
            ]
        )
        self._obs_scale = np.concatenate(
            [
                np.tile([self.position_unit, self.position_unit, 1.0], N_OBJECTS),
                np.full(3, self.joint_angle_unit),
                [1.0],
            ]
        )
        self.observation_space = spaces.Box(
            low=low / self._obs_scale, high=high / self._obs_scale, dtype=np.float64
        )
        self.action_space = spaces.Box(
            low=np.array([-1.0, -1.0, 0.0]), high=np.array([1.0, 1.0, 1.0]), dtype=np.float64
        )
        self._phys = self.world.initial_state(self.q_start, self.layout.poses)
        self._noise_state = {"ou": np.zeros(2), "hesitate": np.array(0)}
        self._steps = 0
        self._held = 0
        self._still = 0
        self._broken = False

    def _obs(self) -> np.ndarray:
        p = self._phys
        poses = np.column_stack([np.clip(p["pos"], *_POS_BOUND), wrap_angle(p["angle"])]).ravel()
        q = np.clip(p["q"], self.geom.joint_lower, self.geom.joint_upper)
        raw = np.concatenate([poses, q, [float(p["closure"])]])
        return (raw / self._obs_scale).astype(np.float64)

    def _info(self, grasped: bool | None = None) -> dict[str, Any]:
        """The step's info; ``grasped``: ``world.is_grasped`` of the current state when the
        caller has it already."""
        return {
            "knocked_off": self.knocked_off,
            "grasped": self.world.is_grasped(self._phys) if grasped is None else grasped,
            "success": self._held >= self.success_hold,
            "physics_error": self._broken,
        }

    @property
    def knocked_off(self) -> int:
        """Number of boxes (target included) whose centre has left the table."""
        return int(np.sum(self._phys["fallen"]))

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        """New episode: the trial's clutter, the arm at its start, the target perturbed."""
        super().reset(seed=seed)
        poses = self.layout.poses.copy()
        sigma = self.target_std * self.table.width
        poses[TARGET, :2] += self.np_random.normal(0.0, sigma, size=2)
        self._phys = self.world.initial_state(self.q_start, poses)
        self._noise_state = self.noise.initial(self.np_random)
        self._steps = 0
        self._held = 0
        self._still = 0
        self._broken = False
        return self._obs(), self._info()

    def _cost_now(self, grasped: bool | None = None) -> float:
        if grasped is None:
            grasped = self.world.is_grasped(self._phys)
        return float(self.knocked_off + 10 * (not grasped))

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Apply u = (vx, vy, close) for one control period."""
        u = np.asarray(action, dtype=float).reshape(-1)
        if u.shape != (3,) or not np.all(np.isfinite(u)):
            raise ValueError(f"action must be 3 finite numbers (vx, vy, close), got {action!r}")
        u = np.clip(u, self.action_space.low, self.action_space.high)
        before = self._cost_now()
        displacement = u[:2] * self.speed * self.world.config.dt
        q_next = jacobian_transpose_step(self.geom, self._phys["q"], displacement)
        new, ok = self.world.step(self._phys, q_next, close=bool(u[2] >= 0.5))
        self._steps += 1
        if not ok:
            self._broken = True
            logger.warning(
                "GraspingEnv(trial_seed=%d): non-finite or exploding physics at step %d; "
                "episode terminated, last good state kept",
                self.trial_seed,
                self._steps,
            )
        moved = bool(
            np.max(np.abs(new["q"] - self._phys["q"])) > 1e-3
            or abs(float(new["closure"]) - float(self._phys["closure"])) > 1e-3
        )
        self._phys = new
        self._noise_state = self.noise.advance(self._noise_state, self.np_random)
        grasped = self.world.is_grasped(self._phys)
        self._held = self._held + 1 if grasped else 0
        self._still = 0 if moved or grasped else self._still + 1
        terminated = (
            self._broken or self._held >= self.success_hold or bool(self._phys["fallen"][TARGET])
        )
        stalled = self.stall_steps is not None and self._still >= self.stall_steps
        truncated = (not terminated) and (self._steps >= self.max_steps or stalled)
        # The new state's grasp, computed once for the reward, the hold count and the info.
        reward = before - self._cost_now(grasped)
        return self._obs(), float(reward), bool(terminated), bool(truncated), self._info(grasped)

    def episode_cost(self) -> float:
        """Boxes knocked off the table + 10 x (target not grasped now)."""
        return self._cost_now()

    def episode_measures(self) -> dict[str, float]:
        """``success_rate``: 1 if the target is grasped now (the cost's 10-point term is 0),
        else 0; ``knocked``: boxes knocked off the table so far."""
        return {
            "success_rate": float(self.world.is_grasped(self._phys)),
            "knocked": float(self.knocked_off),
        }

    def nominal_action(self) -> np.ndarray:
        """The human stand-in's control without its noise (for diagnostics and tests)."""
        return self.reacher.action(self._phys)

    def demo_action(self) -> np.ndarray:
        """The demonstrator's control: the scripted reach with human noise (D0)."""
        return self.noise.apply(self.nominal_action(), self._noise_state)

    def expert_action(self) -> np.ndarray:
        """The supervisor's label at the current state (noisy if ``expert_noise``)."""
        if self.expert_noise:
            return self.demo_action()
        return self.nominal_action()

    def end_effector(self) -> np.ndarray:
        """End-effector centre (x, y) and gripper heading."""
        return ee_pose(self.geom, self._phys["q"])

    def get_state(self) -> dict[str, Any]:
        """Plain-dict snapshot: physics, noise, counters and the episode's RNG state."""
        return {
            "physics": copy_state(self._phys),
            "noise": {k: np.array(v, copy=True) for k, v in self._noise_state.items()},
            "steps": self._steps,
            "held": self._held,
            "still": self._still,
            "broken": self._broken,
            "rng": copy.deepcopy(self.np_random.bit_generator.state),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a snapshot from :meth:`get_state` exactly."""
        missing = {"physics", "noise", "steps", "held", "broken", "rng"} - set(state)
        if missing:
            raise ValueError(f"state is missing keys {sorted(missing)}; pass a get_state() dict")
        self._phys = copy_state(state["physics"])
        self._noise_state = {k: np.array(v, copy=True) for k, v in state["noise"].items()}
        self._steps = int(state["steps"])
        self._held = int(state["held"])
        self._still = int(state.get("still", 0))
        self._broken = bool(state["broken"])
        self.np_random.bit_generator.state = copy.deepcopy(state["rng"])

    def _renderer_(self) -> SceneRenderer:
        if self._renderer is None:
            self._renderer = SceneRenderer(self.world)
        return self._renderer

    def render(self) -> np.ndarray | None:
        """RGB image of the current scene when ``render_mode == "rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        return cv2.cvtColor(self._renderer_().draw(self._phys), cv2.COLOR_BGR2RGB)

    def save_rollout_pictures(self, states: Sequence[Any], out_dir: Path) -> list[Path]:
        """A PNG strip of six evenly spaced frames of a roll-out given its snapshots."""
        phys = [s["physics"] for s in states]
        return self._renderer_().save_strip(phys, Path(out_dir))
