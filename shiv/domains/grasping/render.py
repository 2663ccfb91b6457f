"""Top-down pictures of the scene (cv2): table, boxes, arm and jaws, plus roll-out strips."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from shiv.domains.grasping.layout import TARGET
from shiv.domains.grasping.world import PhysicsState, TableWorld

_FLOOR = (235, 235, 235)
_TABLE = (170, 170, 170)
_EDGE = (60, 60, 60)
_GREEN = (60, 170, 40)
_RED = (40, 40, 210)
_ARM = (120, 70, 30)
_JAW = (20, 20, 20)


class SceneRenderer:
    """Draws a physics state as a BGR image of ``size`` x ``size`` pixels."""

    def __init__(self, world: TableWorld, size: int = 400, margin: float = 10.0) -> None:
        if size < 32:
            raise ValueError(f"size must be >= 32 pixels, got {size}")
        self.world = world
        self.size = size
        table = world.config.table
        self.margin = margin
        self.scale = size / (max(table.width, table.depth) + 2.0 * margin)

    def _px(self, x: float, y: float) -> tuple[int, int]:
        depth = self.world.config.table.depth
        return (
            int(round((x + self.margin) * self.scale)),
            int(round((depth + self.margin - y) * self.scale)),
        )

    def _segment(self, img, a, b, radius: float, colour) -> None:
        thickness = max(1, int(round(2.0 * radius * self.scale)))
        cv2.line(img, self._px(*a), self._px(*b), colour, thickness, cv2.LINE_AA)

    def draw(self, state: PhysicsState) -> np.ndarray:
        """BGR uint8 image of ``state``."""
        world, geom = self.world, self.world.geom
        table = world.config.table
        img = np.full((self.size, self.size, 3), _FLOOR, dtype=np.uint8)
        cv2.rectangle(img, self._px(0, table.depth), self._px(table.width, 0), _TABLE, -1)
        cv2.rectangle(img, self._px(0, table.depth), self._px(table.width, 0), _EDGE, 2)
        for i in range(len(world.half_sizes)):
            x, y = state["pos"][i]
            a = float(state["angle"][i])
            hx, hy = world.half_sizes[i]
            c, s = math.cos(a), math.sin(a)
            corners = [
                self._px(x + c * dx - s * dy, y + s * dx + c * dy)
                for dx, dy in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))
            ]
            colour = _GREEN if i == TARGET else _RED
            pts = np.array(corners, dtype=np.int32)
            if state["fallen"][i]:
                cv2.polylines(img, [pts], True, colour, 1, cv2.LINE_AA)
            else:
                cv2.fillPoly(img, [pts], colour, cv2.LINE_AA)
        q, closure = state["q"], float(state["closure"])
        poses = world.arm_poses(q, closure)
        for k in range(3):
            x, y, a = poses[k]
            end = (x + geom.link_lengths[k] * math.cos(a), y + geom.link_lengths[k] * math.sin(a))
            self._segment(img, (x, y), end, geom.link_radius, _ARM)
            cv2.circle(img, self._px(x, y), max(2, int(geom.link_radius * self.scale)), _EDGE, -1)
        x, y, a = poses[2]
        palm = (x + geom.link_lengths[2] * math.cos(a), y + geom.link_lengths[2] * math.sin(a))
        nx, ny = -math.sin(a), math.cos(a)
        w = geom.palm_half_width
        self._segment(
            img,
            (palm[0] - w * nx, palm[1] - w * ny),
            (palm[0] + w * nx, palm[1] + w * ny),
            geom.jaw_radius,
            _JAW,
        )
        for x, y, a in poses[3:]:
            end = (x + geom.jaw_length * math.cos(a), y + geom.jaw_length * math.sin(a))
            self._segment(img, (x, y), end, geom.jaw_radius, _JAW)
        return img

    def save_strip(
        self, states: Sequence[PhysicsState], out_dir: Path, frames: int = 6, name: str = "rollout"
    ) -> list[Path]:
        """A PNG strip of ``frames`` evenly spaced states of a roll-out; returns its path."""
        if not states:
            return []
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        idx = np.unique(np.linspace(0, len(states) - 1, num=min(frames, len(states))).astype(int))
        tiles = []
        for i in idx:
            tile = self.draw(states[int(i)])
            cv2.putText(tile, f"t={int(i)}", (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, _EDGE, 1)
            tiles.append(tile)
        strip_path = out_dir / f"{name}.png"
        cv2.imwrite(str(strip_path), np.hstack(tiles))
        return [strip_path]
