"""The pymunk scene: a top-down table, six boxes and the arm, stepped from a plain state dict.

Zero gravity (we look down on the table); the space's velocity damping stands in for table
friction, so a pushed box slides a little and stops. The arm's links, palm and jaws are
kinematic bodies driven along the joint trajectory, so they push the boxes with unlimited
force (a position-controlled arm) and the boxes push each other. The jaws close until they
meet whatever lies between them, so a grasped box is held, not crushed.

Every environment step rebuilds a fresh ``pymunk.Space`` from the state dict and reads the
dict back after the substeps. Contacts therefore start cold at each step (they are
warm-started across the substeps within it), and one step is a pure function of the dict:
a snapshot is a copy of the dict, restoring it is exact, and no hidden solver cache or
spatial-index history can make a restored roll-out drift from the original.

The space is built and stepped through Chipmunk's C functions directly (pymunk's own cffi
binding, ``pymunk._chipmunk_cffi``), not through pymunk's ``Space``, ``Body`` and ``Shape``
objects: the same C calls with the same arguments in the same order, so the same physics
bit for bit, without the Python layer that set every attribute through two Python calls
(most of a grasping run's time). :meth:`TableWorld.step_pymunk` is the same step written
with pymunk's objects, the reference the tests compare with and the fallback for a pymunk
without that binding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk

from shiv.domains.grasping.arm import ArmGeometry, joint_points
from shiv.domains.grasping.layout import TARGET, Table

try:  # pymunk's cffi binding of Chipmunk; the world falls back to pymunk's objects without it
    from pymunk._chipmunk_cffi import lib as _cp
except ImportError:  # pragma: no cover - a pymunk that ships no such module
    _cp = None
_CP_FUNCTIONS = [
    "cpSpaceNew",
    "cpSpaceFree",
    "cpSpaceSetGravity",
    "cpSpaceSetDamping",
    "cpSpaceAddBody",
    "cpSpaceAddShape",
    "cpSpaceStep",
    "cpBodyNew",
    "cpBodyNewKinematic",
    "cpBodyFree",
    "cpMomentForBox",
    "cpBodySetPosition",
    "cpBodySetAngle",
    "cpBodySetVelocity",
    "cpBodySetAngularVelocity",
    "cpBodyGetPosition",
    "cpBodyGetAngle",
    "cpBodyGetVelocity",
    "cpBodyGetAngularVelocity",
    "cpBoxShapeNew",
    "cpSegmentShapeNew",
    "cpShapeSetFriction",
    "cpShapeFree",
]
#: Whether :meth:`TableWorld.step` calls Chipmunk directly (else through pymunk's objects).
DIRECT_CHIPMUNK = _cp is not None and all(hasattr(_cp, name) for name in _CP_FUNCTIONS)

PhysicsState = dict[str, np.ndarray]
_STATE_KEYS = ("q", "closure", "pos", "angle", "vel", "angvel", "fallen")


def copy_state(state: PhysicsState) -> PhysicsState:
    """Deep copy of a physics state dict."""
    return {k: np.array(state[k], copy=True) for k in _STATE_KEYS}


@dataclass(frozen=True)
class WorldConfig:
    """Physical parameters of the scene (table units, seconds)."""

    dt: float = 0.1
    substeps: int = 8
    damping: float = 0.05
    friction: float = 0.6
    object_mass: float = 1.0
    close_rate: float = 2.5
    squeeze: float = 0.1
    grasp_tolerance: float = 1.0
    max_speed: float = 1000.0
    table: Table = field(default_factory=Table)


class TableWorld:
    """Builds and steps the scene; owns no mutable state (that lives in the state dict)."""

    def __init__(self, geom: ArmGeometry, half_sizes: np.ndarray, config: WorldConfig) -> None:
        self.geom = geom
        self.half_sizes = np.asarray(half_sizes, dtype=float)
        self.config = config

    def initial_state(self, q: np.ndarray, poses: np.ndarray) -> PhysicsState:
        """Objects at rest at ``poses`` (6, 3), the arm at ``q`` with the gripper open."""
        n = len(poses)
        return {
            "q": np.asarray(q, dtype=float).copy(),
            "closure": np.array(0.0),
            "pos": np.asarray(poses, dtype=float)[:, :2].copy(),
            "angle": np.asarray(poses, dtype=float)[:, 2].copy(),
            "vel": np.zeros((n, 2)),
            "angvel": np.zeros(n),
            "fallen": np.zeros(n, dtype=bool),
        }

    def inner_gap(self, closure: float) -> float:
        """Free distance between the jaws' inner faces at gripper closure ``closure``."""
        return self.geom.open_gap * (1.0 - float(closure))

    def arm_poses(self, q: np.ndarray, closure: float) -> list[tuple[float, float, float]]:
        """(x, y, angle) of the five arm bodies: three links, then the two jaws."""
        pts = joint_points(self.geom, q)
        phi1 = float(q[0])
        phi2 = phi1 + float(q[1])
        phi3 = phi2 + float(q[2])
        offset = 0.5 * self.inner_gap(closure) + self.geom.jaw_radius
        nx, ny = -math.sin(phi3), math.cos(phi3)
        px, py = float(pts[3, 0]), float(pts[3, 1])
        return [
            (float(pts[0, 0]), float(pts[0, 1]), phi1),
            (float(pts[1, 0]), float(pts[1, 1]), phi2),
            (float(pts[2, 0]), float(pts[2, 1]), phi3),
            (px + offset * nx, py + offset * ny, phi3),
            (px - offset * nx, py - offset * ny, phi3),
        ]

    def gripper_coords(self, q: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Points ``xy`` (..., 2) in the gripper frame: (forward from the palm, lateral)."""
        palm = joint_points(self.geom, q)[3]
        phi = float(np.sum(q))
        h = np.array([math.cos(phi), math.sin(phi)])
        n = np.array([-h[1], h[0]])
        rel = np.asarray(xy, dtype=float) - palm
        return np.stack([rel @ h, rel @ n], axis=-1)

    def projected_width(self, index: int, angle: float, phi: float) -> float:
        """Width of box ``index`` across the jaws when it has angle ``angle``, gripper ``phi``."""
        a, b = self.half_sizes[index]
        psi = angle - phi
        return 2.0 * (a * abs(math.sin(psi)) + b * abs(math.cos(psi)))

    def between_jaws(self, state: PhysicsState, index: int) -> bool:
        """Whether the centre of box ``index`` lies inside the jaws' opening."""
        if bool(state["fallen"][index]):
            return False
        f, lat = self.gripper_coords(state["q"], state["pos"][index])
        gap = self.inner_gap(float(state["closure"]))
        return 0.0 < f < self.geom.jaw_length and abs(lat) < 0.5 * max(gap, 1e-9) + 0.5

    def is_grasped(self, state: PhysicsState) -> bool:
        """Grasped: the target's centre is between the jaws and the jaws are closed on it.

        Closed on it means the inner gap is at most the target's width across the jaws plus
        ``grasp_tolerance``, which only happens while the gripper is closing.
        """
        if not self.between_jaws(state, TARGET):
            return False
        phi = float(np.sum(state["q"]))
        width = self.projected_width(TARGET, float(state["angle"][TARGET]), phi)
        return self.inner_gap(float(state["closure"])) <= width + self.config.grasp_tolerance

    def _closure_limit(self, bodies: list[pymunk.Body | None], q: np.ndarray) -> float:
        """Largest closure that does not crush a box whose centre is between the jaws."""
        palm = joint_points(self.geom, q)[3]
        phi = float(np.sum(q))
        hx, hy = math.cos(phi), math.sin(phi)
        limit = 1.0
        for i, body in enumerate(bodies):
            if body is None:
                continue
            rx = body.position.x - palm[0]
            ry = body.position.y - palm[1]
            f = rx * hx + ry * hy
            lat = -rx * hy + ry * hx
            if 0.0 < f < self.geom.jaw_length and abs(lat) < 0.5 * self.geom.open_gap:
                width = self.projected_width(i, body.angle, phi) - self.config.squeeze
                limit = min(limit, 1.0 - width / self.geom.open_gap)
        return limit

    def _build_pymunk(self, state: PhysicsState) -> tuple[pymunk.Space, list, list]:
        cfg, geom = self.config, self.geom
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = cfg.damping
        objects: list[pymunk.Body | None] = []
        for i in range(len(self.half_sizes)):
            if state["fallen"][i]:
                objects.append(None)
                continue
            size = (2.0 * self.half_sizes[i, 0], 2.0 * self.half_sizes[i, 1])
            body = pymunk.Body(cfg.object_mass, pymunk.moment_for_box(cfg.object_mass, size))
            body.position = (float(state["pos"][i, 0]), float(state["pos"][i, 1]))
            body.angle = float(state["angle"][i])
            body.velocity = (float(state["vel"][i, 0]), float(state["vel"][i, 1]))
            body.angular_velocity = float(state["angvel"][i])
            shape = pymunk.Poly.create_box(body, size)
            shape.friction = cfg.friction
            space.add(body, shape)
            objects.append(body)
        arm: list[pymunk.Body] = []
        for k in range(5):
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            if k < 3:
                shapes = [
                    pymunk.Segment(body, (0.0, 0.0), (geom.link_lengths[k], 0.0), geom.link_radius)
                ]
                if k == 2:
                    w = geom.palm_half_width
                    x = geom.link_lengths[2]
                    shapes.append(pymunk.Segment(body, (x, -w), (x, w), geom.jaw_radius))
            else:
                shapes = [pymunk.Segment(body, (0.0, 0.0), (geom.jaw_length, 0.0), geom.jaw_radius)]
            for shape in shapes:
                shape.friction = cfg.friction
            space.add(body, *shapes)
            arm.append(body)
        return space, objects, arm

    def step(
        self, state: PhysicsState, q_next: np.ndarray, close: bool
    ) -> tuple[PhysicsState, bool]:
        """Advance one control step: joints move linearly to ``q_next``, the jaws close/open.

        Returns the new state and whether the physics stayed finite and bounded; on failure
        the returned state is the input state (never a corrupted one). The same step as
        :meth:`step_pymunk`, bit for bit, through Chipmunk's C functions.
        """
        if not DIRECT_CHIPMUNK:
            return self.step_pymunk(state, q_next, close)
        cfg, geom = self.config, self.geom
        h = cfg.dt / cfg.substeps
        q0 = np.asarray(state["q"], dtype=float)
        dq = np.asarray(q_next, dtype=float) - q0
        q0_list, dq_list = q0.tolist(), dq.tolist()
        closure = float(state["closure"])
        set_position, set_angle = _cp.cpBodySetPosition, _cp.cpBodySetAngle
        set_velocity, set_spin = _cp.cpBodySetVelocity, _cp.cpBodySetAngularVelocity
        space = _cp.cpSpaceNew()
        bodies, shapes = [], []
        try:
            _cp.cpSpaceSetGravity(space, (0.0, 0.0))
            _cp.cpSpaceSetDamping(space, cfg.damping)
            # The boxes, as _build_pymunk adds them: body, its attributes, its shape.
            objects: list = []
            pos, angle = state["pos"].tolist(), state["angle"].tolist()
            vel, angvel = state["vel"].tolist(), state["angvel"].tolist()
            for i, (half_x, half_y) in enumerate(self.half_sizes.tolist()):
                if state["fallen"][i]:
                    objects.append(None)
                    continue
                width, height = 2.0 * half_x, 2.0 * half_y
                moment = _cp.cpMomentForBox(cfg.object_mass, width, height)
                body = _cp.cpBodyNew(cfg.object_mass, moment)
                bodies.append(body)
                set_position(body, (pos[i][0], pos[i][1]))
                set_angle(body, angle[i])
                set_velocity(body, (vel[i][0], vel[i][1]))
                set_spin(body, angvel[i])
                shape = _cp.cpBoxShapeNew(body, width, height, 0.0)
                shapes.append(shape)
                _cp.cpShapeSetFriction(shape, cfg.friction)
                _cp.cpSpaceAddBody(space, body)
                _cp.cpSpaceAddShape(space, shape)
                objects.append(body)
            # The arm: three links (the wrist with the palm bar), then the two jaws.
            arm = []
            for k in range(5):
                body = _cp.cpBodyNewKinematic()
                bodies.append(body)
                if k < 3:
                    segments = [((0.0, 0.0), (geom.link_lengths[k], 0.0), geom.link_radius)]
                    if k == 2:
                        w, x = geom.palm_half_width, geom.link_lengths[2]
                        segments.append(((x, -w), (x, w), geom.jaw_radius))
                else:
                    segments = [((0.0, 0.0), (geom.jaw_length, 0.0), geom.jaw_radius)]
                link_shapes = []
                for a, b, radius in segments:
                    shape = _cp.cpSegmentShapeNew(body, a, b, radius)
                    shapes.append(shape)
                    link_shapes.append(shape)
                    _cp.cpShapeSetFriction(shape, cfg.friction)
                _cp.cpSpaceAddBody(space, body)
                for shape in link_shapes:
                    _cp.cpSpaceAddShape(space, shape)
                arm.append(body)
            poses = self._arm_poses(q0_list, closure)
            for s in range(1, cfg.substeps + 1):
                fraction = s / cfg.substeps
                q_s = [q0_list[j] + dq_list[j] * fraction for j in range(3)]
                if close:
                    limit = self._closure_limit_of([self._body_pose(body) for body in objects], q_s)
                    closure_s = min(closure + cfg.close_rate * h, max(closure, limit))
                else:
                    closure_s = max(closure - cfg.close_rate * h, 0.0)
                closure_s = min(max(closure_s, 0.0), 1.0)
                new_poses = self._arm_poses(q_s, closure_s)
                for body, (x0, y0, a0), (x1, y1, a1) in zip(arm, poses, new_poses, strict=True):
                    set_position(body, (x0, y0))
                    set_angle(body, a0)
                    set_velocity(body, ((x1 - x0) / h, (y1 - y0) / h))
                    set_spin(body, (a1 - a0) / h)
                _cp.cpSpaceStep(space, h)
                poses, closure = new_poses, closure_s
            new = copy_state(state)
            new["q"] = q0 + dq
            new["closure"] = np.array(closure)
            for i, body in enumerate(objects):
                if body is None:
                    continue
                p = _cp.cpBodyGetPosition(body)
                v = _cp.cpBodyGetVelocity(body)
                new["pos"][i] = (p.x, p.y)
                new["angle"][i] = _cp.cpBodyGetAngle(body)
                new["vel"][i] = (v.x, v.y)
                new["angvel"][i] = _cp.cpBodyGetAngularVelocity(body)
        finally:
            # The space first (destroying it may touch its bodies), then what it held.
            _cp.cpSpaceFree(space)
            for shape in shapes:
                _cp.cpShapeFree(shape)
            for body in bodies:
                _cp.cpBodyFree(body)
        return self._checked(state, new)

    @staticmethod
    def _body_pose(body) -> tuple[float, float, float] | None:
        """(x, y, angle) of a box's Chipmunk body, None for a fallen box's place."""
        if body is None:
            return None
        p = _cp.cpBodyGetPosition(body)
        return p.x, p.y, _cp.cpBodyGetAngle(body)

    def _arm_poses(self, q: list[float], closure: float) -> list[tuple[float, float, float]]:
        """:meth:`arm_poses` in Python floats, operation for operation (the same values)."""
        geom = self.geom
        x, y = geom.base
        points = []
        phi = 0.0
        for length, angle in zip(geom.link_lengths, q, strict=True):
            phi += angle
            x += length * math.cos(phi)
            y += length * math.sin(phi)
            points.append((x, y))
        phi1 = q[0]
        phi2 = phi1 + q[1]
        phi3 = phi2 + q[2]
        offset = 0.5 * self.inner_gap(closure) + geom.jaw_radius
        nx, ny = -math.sin(phi3), math.cos(phi3)
        px, py = points[2]
        return [
            (geom.base[0], geom.base[1], phi1),
            (points[0][0], points[0][1], phi2),
            (points[1][0], points[1][1], phi3),
            (px + offset * nx, py + offset * ny, phi3),
            (px - offset * nx, py - offset * ny, phi3),
        ]

    def _closure_limit_of(
        self, boxes: list[tuple[float, float, float] | None], q: list[float]
    ) -> float:
        """:meth:`_closure_limit` from the boxes' (x, y, angle), in Python floats."""
        geom = self.geom
        x, y = geom.base
        phi = 0.0
        for length, angle in zip(geom.link_lengths, q, strict=True):
            phi += angle
            x += length * math.cos(phi)
            y += length * math.sin(phi)
        palm_x, palm_y = x, y
        phi = ((0.0 + q[0]) + q[1]) + q[2]  # float(np.sum(q)): numpy adds from 0.0 left to right
        hx, hy = math.cos(phi), math.sin(phi)
        limit = 1.0
        for i, box in enumerate(boxes):
            if box is None:
                continue
            rx = box[0] - palm_x
            ry = box[1] - palm_y
            f = rx * hx + ry * hy
            lat = -rx * hy + ry * hx
            if 0.0 < f < geom.jaw_length and abs(lat) < 0.5 * geom.open_gap:
                width = self.projected_width(i, box[2], phi) - self.config.squeeze
                limit = min(limit, 1.0 - width / geom.open_gap)
        return limit

    def _checked(self, state: PhysicsState, new: PhysicsState) -> tuple[PhysicsState, bool]:
        """The new state with boxes off the table marked fallen, or ``state`` and False when
        the physics went non-finite or too fast."""
        cfg = self.config
        numbers = np.concatenate([new["pos"].ravel(), new["angle"], new["vel"].ravel()])
        speeds = np.linalg.norm(new["vel"], axis=1)
        if not np.all(np.isfinite(numbers)) or np.any(speeds > cfg.max_speed):
            return state, False
        off = ~cfg.table.contains(new["pos"]) & ~new["fallen"]
        new["fallen"] = new["fallen"] | off
        new["vel"][off] = 0.0
        new["angvel"][off] = 0.0
        return new, True

    def step_pymunk(
        self, state: PhysicsState, q_next: np.ndarray, close: bool
    ) -> tuple[PhysicsState, bool]:
        """:meth:`step` through pymunk's ``Space``, ``Body`` and ``Shape`` objects (the
        reference :meth:`step` is checked against, and its fallback)."""
        cfg = self.config
        space, objects, arm = self._build_pymunk(state)
        h = cfg.dt / cfg.substeps
        q0 = np.asarray(state["q"], dtype=float)
        dq = np.asarray(q_next, dtype=float) - q0
        closure = float(state["closure"])
        poses = self.arm_poses(q0, closure)
        for s in range(1, cfg.substeps + 1):
            q_s = q0 + dq * (s / cfg.substeps)
            if close:
                limit = self._closure_limit(objects, q_s)
                closure_s = min(closure + cfg.close_rate * h, max(closure, limit))
            else:
                closure_s = max(closure - cfg.close_rate * h, 0.0)
            closure_s = min(max(closure_s, 0.0), 1.0)
            new_poses = self.arm_poses(q_s, closure_s)
            for body, (x0, y0, a0), (x1, y1, a1) in zip(arm, poses, new_poses, strict=True):
                body.position = (x0, y0)
                body.angle = a0
                body.velocity = ((x1 - x0) / h, (y1 - y0) / h)
                body.angular_velocity = (a1 - a0) / h
            space.step(h)
            poses, closure = new_poses, closure_s
        new = copy_state(state)
        new["q"] = q0 + dq
        new["closure"] = np.array(closure)
        for i, body in enumerate(objects):
            if body is None:
                continue
            new["pos"][i] = (body.position.x, body.position.y)
            new["angle"][i] = body.angle
            new["vel"][i] = (body.velocity.x, body.velocity.y)
            new["angvel"][i] = body.angular_velocity
        numbers = np.concatenate([new["pos"].ravel(), new["angle"], new["vel"].ravel()])
        speeds = np.linalg.norm(new["vel"], axis=1)
        if not np.all(np.isfinite(numbers)) or np.any(speeds > cfg.max_speed):
            return state, False
        off = ~cfg.table.contains(new["pos"]) & ~new["fallen"]
        new["fallen"] = new["fallen"] | off
        new["vel"][off] = 0.0
        new["angvel"][off] = 0.0
        return new, True
