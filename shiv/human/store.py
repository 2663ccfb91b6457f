"""The append-only record of what a person did: every label, skip, undo and demonstration step.

``<run dir>/human_labels.jsonl`` holds one JSON object a line, written and flushed to disk
(``fsync``) the moment the person gives it, so a quit, a closed window, Ctrl-C or a crash
loses at most the label being given. A rerun of the same command recomputes the run up to
where the person stopped (the seeds make the roll-outs identical), takes the labels stored
here instead of asking again, and asks only for the rest.

Records (``kind``):

- ``label``: ``phase`` "online", ``iteration`` k, ``position`` (0-based among the states the
  selector flagged in iteration k), ``index`` (the roll-out step), ``digest`` (of the state's
  features, so a label is never applied to another state), ``control`` as given,
  ``proposed`` (the policy's control there), ``seconds`` (from the state being shown to the
  key), ``input`` ("keys" or "gamepad");
- ``skip``: the same without ``control``: the state is left out of D;
- ``undo``: withdraws the last label or skip of that iteration (``seconds`` counted too);
- ``done``: the person confirmed the iteration's labels;
- ``demo``: ``episode`` e, ``step`` t, ``control``, ``seconds``: one control of a human
  demonstration (D0).

The seconds of every record of an iteration add up to the person's time for it
(``time_labelling_s`` in results.csv); those of the ``demo`` records to
``time_demonstration_s``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

LABELS_FILE = "human_labels.jsonl"


class StoreMismatch(RuntimeError):
    """The stored labels belong to other roll-outs than the ones being recomputed."""


def digest(features: np.ndarray) -> str:
    """A short hash of a state's feature vector (float64 bytes)."""
    data = np.ascontiguousarray(np.asarray(features, dtype=np.float64)).tobytes()
    return hashlib.sha256(data).hexdigest()[:16]


def encode_control(control: Any) -> Any:
    """A control as JSON: an int for discrete domains, a list of floats for continuous ones."""
    arr = np.asarray(control)
    if np.issubdtype(arr.dtype, np.integer) and arr.ndim == 0:
        return int(arr)
    if arr.ndim == 0:
        return float(arr)
    return [float(v) for v in arr.reshape(-1)]


def decode_control(value: Any) -> Any:
    """The control a stored value stands for (an int, or a float array)."""
    if isinstance(value, list):
        return np.asarray(value, dtype=float)
    return value


class LabelStore:
    """Reads and appends ``human_labels.jsonl`` in a run directory (module docstring)."""

    def __init__(self, run_dir: str | Path, config_hash: str = "") -> None:
        self.path = Path(run_dir) / LABELS_FILE
        self.config_hash = config_hash
        self.records: list[dict[str, Any]] = []
        if self.path.is_file():
            lines = self.path.read_text(encoding="utf-8").splitlines()
            for n, line in enumerate(lines, start=1):
                if not line.strip():
                    continue
                try:
                    self.records.append(json.loads(line))
                except json.JSONDecodeError:
                    if n != len(lines):  # only the last line can be cut short by a crash
                        raise
                    # Drop the cut line so that the next record starts on a line of its own.
                    kept = "".join(json.dumps(r, sort_keys=True) + "\n" for r in self.records)
                    self.path.write_text(kept, encoding="utf-8")
        self.session = 1 + max((r.get("session", 0) for r in self.records), default=0)

    def append(self, record: dict[str, Any]) -> dict[str, Any]:
        """Write one record to the end of the file, on disk before this returns."""
        record = {**record, "session": self.session, "time": round(time.time(), 3)}
        if self.config_hash:
            record.setdefault("config_hash", self.config_hash)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(json.dumps(record, sort_keys=True) + "\n")
            f.flush()
            os.fsync(f.fileno())
        self.records.append(record)
        return record

    def _online(self, iteration: int) -> list[dict[str, Any]]:
        return [
            r for r in self.records if r.get("phase") == "online" and r["iteration"] == iteration
        ]

    def effective(self, iteration: int) -> list[dict[str, Any]]:
        """The labels and skips of ``iteration`` still standing after the undos, in order."""
        standing: list[dict[str, Any]] = []
        for r in self._online(iteration):
            if r["kind"] in ("label", "skip"):
                standing.append(r)
            elif r["kind"] == "undo" and standing:
                standing.pop()
        return standing

    def confirmed(self, iteration: int) -> bool:
        """Whether the person confirmed ``iteration``'s labels (a ``done`` record)."""
        return any(r["kind"] == "done" for r in self._online(iteration))

    def seconds(self, iteration: int) -> float:
        """The person's seconds on ``iteration``, over every session and record kind."""
        return float(sum(r.get("seconds", 0.0) for r in self._online(iteration)))

    def demo_controls(self, episode: int) -> list[Any]:
        """The controls of demonstration ``episode`` given so far, in step order."""
        steps = sorted(
            (r for r in self.records if r["kind"] == "demo" and r["episode"] == episode),
            key=lambda r: r["step"],
        )
        for expected, r in enumerate(steps):
            if r["step"] != expected:
                raise StoreMismatch(
                    f"{self.path}: demonstration {episode} has step {r['step']} where step "
                    f"{expected} was expected"
                )
        return [decode_control(r["control"]) for r in steps]

    def demo_seconds(self) -> float:
        """The person's seconds demonstrating (all episodes, all sessions)."""
        return float(sum(r.get("seconds", 0.0) for r in self.records if r["kind"] == "demo"))
