"""The scripted human stand-in: reaches around the clutter, closes the gripper on the target.

The paper's supervisor was a person with a game pad (Sec. VI-A.2). Ours is a state-feedback
controller, so it gives a sensible control from any state the learner may reach:

* jaws closed (or closing) on nothing: open them while backing off;
* target between the jaws, deep enough: close;
* behind the target, inside a funnel around the approach axis (the radial direction
  through it): push in, slowing down, correcting the lateral error;
* anywhere else: head for the pre-grasp point in front of the target, steering tangentially
  around every box (and the target itself) whose inflated disc blocks the way.

Four switches of :class:`ScriptedReacher` each replace one of those rules with a smoother
one. All off (the dataclass's defaults) gives the rules above, the first demonstrator; the
grasping domain's default (:class:`~shiv.domains.grasping.GraspingEnv`) turns the first
three on, as a calibration with DAgger alone chose
(``studies/grasping_demonstrator_calibration.py``). The switches come from a diagnosis of
why DAgger with ``KernelRidge(kernel='rbf')`` and its default gamma cannot imitate the
rules above (issue 37): the kernel barely sees where the target is, so at one arm pose the
learner averages the labels given for many target positions, and any label that stops the
arm or sends it back near the target cancels the push, and the policy stalls short of the
target.

* ``wide_corridor``: behind the target, the forward speed is never negative inside a wide
  corridor around the approach axis (0.3-0.7, reduced only off the axis, plus a sideways
  correction), where the narrow funnel sent the arm back to the pre-grasp point;
* ``push_while_closing``: closing keeps the push velocity instead of stopping the arm;
* ``close_ramp``: the close command is a smooth ramp of where the target sits between the
  jaws (0.5 at ``ramp_half`` from the palm, fading off-centre) and ignores the closure,
  instead of 0/1 from "between the jaws and lined up, or already closing";
* ``no_back_off``: jaws closed on nothing simply open while the arm keeps moving, instead
  of backing off.

Human-like imprecision comes from :class:`HumanNoise`, a low-pass filtered (AR(1)) velocity
error plus occasional hesitations in which the hand slows down. Its state lives in the
environment and advances with the environment clock, whoever is acting, so labelling a
restored snapshot reproduces exactly what the supervisor would have done then.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shiv.domains.grasping.arm import ee_pose, joint_points
from shiv.domains.grasping.layout import TARGET
from shiv.domains.grasping.world import PhysicsState, TableWorld


@dataclass(frozen=True)
class HumanNoise:
    """AR(1) velocity noise and random hesitations of the human stand-in.

    ``std`` is the stationary standard deviation of the added (vx, vy) noise, ``corr`` the
    per-step correlation (the low-pass filter), ``hesitation_prob`` the per-step chance of
    starting a hesitation lasting ``hesitation_steps`` (inclusive range) steps during which
    the commanded speed is multiplied by ``hesitation_scale``.
    """

    std: float = 0.2
    corr: float = 0.85
    hesitation_prob: float = 0.03
    hesitation_steps: tuple[int, int] = (3, 8)
    hesitation_scale: float = 0.25

    def __post_init__(self) -> None:
        if self.std < 0:
            raise ValueError(f"noise std must be >= 0, got {self.std}")
        if not 0.0 <= self.corr < 1.0:
            raise ValueError(f"noise corr must be in [0, 1), got {self.corr}")
        if not 0.0 <= self.hesitation_prob <= 1.0:
            raise ValueError(f"hesitation_prob must be in [0, 1], got {self.hesitation_prob}")

    def initial(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Noise state at the start of an episode (drawn from the stationary law)."""
        return {"ou": rng.normal(0.0, self.std, size=2), "hesitate": np.array(0)}

    def advance(self, noise: dict[str, np.ndarray], rng: np.random.Generator) -> dict:
        """Noise state one step later; always draws the same number of variates."""
        eps = rng.normal(0.0, 1.0, size=2)
        start = rng.random()
        length = rng.integers(self.hesitation_steps[0], self.hesitation_steps[1] + 1)
        ou = self.corr * noise["ou"] + math.sqrt(1.0 - self.corr**2) * self.std * eps
        hes = int(noise["hesitate"])
        if hes > 0:
            hes -= 1
        elif start < self.hesitation_prob:
            hes = int(length)
        return {"ou": ou, "hesitate": np.array(hes)}

    def apply(self, action: np.ndarray, noise: dict[str, np.ndarray]) -> np.ndarray:
        """The nominal control as the imprecise human would give it.

        While pressing the close button the hand is steadier (30 % of the drift).
        """
        out = np.array(action, dtype=float)
        scale = self.hesitation_scale if int(noise["hesitate"]) > 0 else 1.0
        steady = 0.3 if out[2] >= 0.5 else 1.0
        out[:2] = np.clip(scale * (out[:2] + steady * noise["ou"]), -1.0, 1.0)
        return out


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else np.zeros_like(v)


def _rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


@dataclass(frozen=True)
class ScriptedReacher:
    """Noise-free controller (vx, vy, close) of the human stand-in; see the module docstring.

    ``pre_grasp`` is the distance of the pre-grasp point in front of the target along the
    approach axis. The reacher pushes in along the axis inside a funnel whose half width is
    ``corridor + funnel * distance to the target``, slowing down the further it is off the
    axis while correcting the lateral error, so its control varies smoothly there (which
    the learner needs). ``clearance`` is the free space it keeps between the gripper and
    other boxes elsewhere.

    ``wide_corridor``, ``push_while_closing``, ``close_ramp`` and ``no_back_off`` switch on
    the smoother rules of the module docstring. The wide corridor's half width is
    ``wide_width + funnel * distance to the target``, its forward speed
    ``push_speed`` (low, high), full on the axis and falling linearly to 0 at the corridor's
    edge beyond ``push_full`` off the axis. The close ramp is 1 when the target's centre is
    ``ramp_full`` or less in front of the palm, 0 at the jaws' tips, 0.5 at ``ramp_half``
    (piecewise linear), times a lateral factor that is 1 within ``ramp_lateral[0]`` of the
    jaws' centre line and 0 beyond ``ramp_lateral[1]``. Those numbers were set with DAgger
    alone on development trials 5004-5011 (all four rules on; mean evaluation success at
    iteration 10): a ramp of 0.5 at 7 from the palm and a corridor of half width 8 gave 0.89,
    0.5 at 8.5 gave 0.93, with the corridor widened to 11 0.94.
    """

    world: TableWorld
    pre_grasp: float = 14.0
    corridor: float = 3.0
    funnel: float = 0.3
    clearance: float = 2.0
    close_depth: float = 3.5
    close_lateral: float = 4.0
    wide_corridor: bool = False
    push_while_closing: bool = False
    close_ramp: bool = False
    no_back_off: bool = False
    wide_width: float = 11.0
    push_speed: tuple[float, float] = (0.3, 0.7)
    push_full: float = 2.0
    ramp_full: float = 6.0
    ramp_half: float = 8.5
    ramp_lateral: tuple[float, float] = (1.5, 4.0)

    def _avoid(self, ee: np.ndarray, goal: np.ndarray, state: PhysicsState) -> np.ndarray:
        """Heading towards ``goal``, turned around the nearest box whose inflated disc blocks it.

        The box is passed on the side of the end-effector relative to the line from the box
        to the goal, so the choice does not flip while circling it.
        """
        direction = _unit(goal - ee)
        dist = float(np.linalg.norm(goal - ee))
        geom = self.world.geom
        reach = geom.palm_half_width + self.clearance
        best, best_along = None, math.inf
        for i in range(len(self.world.half_sizes)):
            if state["fallen"][i]:
                continue
            centre = state["pos"][i]
            radius = float(np.hypot(*self.world.half_sizes[i]))
            radius += 0.5 * geom.open_gap if i == TARGET else reach
            rel = centre - ee
            along = float(rel @ direction)
            across = float(rel[0] * direction[1] - rel[1] * direction[0])
            inside = float(np.linalg.norm(rel)) < radius and along > -radius
            ahead = 0.0 < along < dist + 0.5 * radius and abs(across) < radius
            if (inside or ahead) and along < best_along:
                best, best_along = (i, rel, radius), along
        if best is None:
            return direction
        index, rel, radius = best
        d = float(np.linalg.norm(rel))
        turn = self._pass_side(index, ee, goal, state)
        if d <= radius:
            away = -rel / max(d, 1e-9)
            tangent = _rotate(away, -turn * math.pi / 2)
            return _unit(0.7 * tangent + min(1.0, 0.3 + 2.0 * (1.0 - d / radius)) * away)
        half_angle = math.asin(min(radius / d, 1.0))
        return _rotate(_unit(rel), turn * half_angle)

    def _pass_side(
        self, index: int, ee: np.ndarray, goal: np.ndarray, state: PhysicsState
    ) -> float:
        """+1 to pass box ``index`` keeping it on the right, -1 on the left.

        The end-effector keeps to its side of the line from the box to the goal. When it is
        (nearly) straight behind the box, that side is ill-defined, so it takes the side away
        from the box's nearest neighbour instead: a fixed choice, no dithering.
        """
        centre = state["pos"][index]
        to_goal = _unit(goal - centre)
        from_box = ee - centre
        side = float(to_goal[0] * from_box[1] - to_goal[1] * from_box[0])
        behind = float(to_goal @ from_box) < 0.0
        if abs(side) > 0.5 * float(np.linalg.norm(from_box)) or not behind:
            return 1.0 if side > 0 else -1.0
        others = [
            j for j in range(len(self.world.half_sizes)) if j != index and not state["fallen"][j]
        ]
        nearest = min(others, key=lambda j: float(np.linalg.norm(state["pos"][j] - centre)))
        rel = state["pos"][nearest] - centre
        return -1.0 if float(to_goal[0] * rel[1] - to_goal[1] * rel[0]) > 0 else 1.0

    def _caught_obstacle(self, state: PhysicsState) -> float | None:
        """Lateral offset of an obstacle caught in the jaws or pressed on the palm, if any."""
        geom = self.world.geom
        coords = self.world.gripper_coords(state["q"], state["pos"])
        for i in range(len(coords)):
            if i == TARGET or state["fallen"][i]:
                continue
            f, lat = coords[i]
            reach = float(np.max(self.world.half_sizes[i]))
            if -1.0 < f < geom.jaw_length + 0.5 * reach and abs(lat) < 0.5 * geom.open_gap + 1.0:
                return float(lat)
        return None

    def close_command(self, state: PhysicsState) -> float:
        """The close ramp (``close_ramp``): a function of where the target's centre sits in
        the gripper frame only, 1 deep between the jaws, 0 beyond their tips or off-centre."""
        geom = self.world.geom
        f, lat = self.world.gripper_coords(state["q"], state["pos"][TARGET])
        tip = geom.jaw_length
        if f <= 0.0 or f >= tip:
            return 0.0
        if f <= self.ramp_full:
            depth = 1.0
        elif f <= self.ramp_half:
            depth = 1.0 - 0.5 * (f - self.ramp_full) / (self.ramp_half - self.ramp_full)
        else:
            depth = 0.5 * (tip - f) / (tip - self.ramp_half)
        near, far = self.ramp_lateral
        across = float(np.clip((far - abs(lat)) / (far - near), 0.0, 1.0))
        return float(depth * across)

    def _push(self, state: PhysicsState, ee: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """The push in along the approach axis when the end-effector is in the funnel (or the
        wide corridor), else None."""
        geom, q = self.world.geom, state["q"]
        base = np.asarray(geom.base)
        axis = _unit(target - base)
        side = np.array([-axis[1], axis[0]])
        pre = target - self.pre_grasp * axis
        e_lat = float((ee - pre) @ side)
        palm = joint_points(geom, q)[3]
        behind_target = float((target - palm) @ axis) > 0.0
        remaining = float((target - ee) @ axis)
        if not (remaining < self.pre_grasp + 4.0 and behind_target):
            return None
        correction = float(np.clip(0.25 * e_lat, -1.0, 1.0)) * side
        if self.wide_corridor:
            width = self.wide_width + self.funnel * max(remaining, 0.0)
            if abs(e_lat) >= width:
                return None
            low, high = self.push_speed
            speed = float(np.clip(low + 0.03 * remaining, low, high))
            off = max(abs(e_lat) - self.push_full, 0.0) / max(width - self.push_full, 1e-9)
            return speed * (1.0 - off) * axis - correction
        width = self.corridor + self.funnel * max(remaining, 0.0)
        if abs(e_lat) >= width:
            return None
        speed = float(np.clip(0.15 + 0.08 * remaining, 0.15, 0.8))
        speed *= 1.0 - abs(e_lat) / width
        return speed * axis - correction

    def action(self, state: PhysicsState) -> np.ndarray:
        """The control (vx, vy, close) at ``state``."""
        world, geom = self.world, self.world.geom
        q = state["q"]
        pose = ee_pose(geom, q)
        ee, phi = pose[:2], float(pose[2])
        heading = np.array([math.cos(phi), math.sin(phi)])
        closure = float(state["closure"])
        if state["fallen"][TARGET]:
            return np.array([-0.5 * heading[0], -0.5 * heading[1], 0.0])
        target = state["pos"][TARGET]
        if self.close_ramp:
            close = self.close_command(state)
        else:
            f, lat = world.gripper_coords(q, target)
            lined_up = (
                0.0 < f < geom.grasp_depth + self.close_depth and abs(lat) < self.close_lateral
            )
            inside = world.between_jaws(state, TARGET) and (lined_up or closure > 0.05)
            close = 1.0 if inside else 0.0
        if close >= 0.5:
            push = self._push(state, ee, target) if self.push_while_closing else None
            v = np.zeros(2) if push is None else push
            return np.array([v[0], v[1], close])
        if closure > 0.15 and not self.no_back_off:
            back = -0.5 * heading
            return np.array([back[0], back[1], 0.0])
        caught = self._caught_obstacle(state)
        if caught is not None:
            side = np.array([-heading[1], heading[0]])
            back = -0.7 * heading - 0.5 * math.copysign(1.0, caught) * side
            return np.array([back[0], back[1], close])
        push = self._push(state, ee, target)
        if push is not None:
            return np.array([push[0], push[1], close])
        base = np.asarray(geom.base)
        pre = target - self.pre_grasp * _unit(target - base)
        dist = float(np.linalg.norm(pre - ee))
        direction = self._avoid(ee, pre, state)
        speed = float(np.clip(dist / 8.0, 0.3, 1.0))
        v = speed * direction
        return np.array([v[0], v[1], close])
