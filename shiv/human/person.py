"""A scripted "person" for tests and headless runs: it presses keys through the real event path.

When the window shows a state, the person asks the scripted supervisor (``env.expert_action()``
at that snapshot), waits a delay drawn from its delay model (a fixed reaction time plus an
exponential thinking time), and posts the key or gamepad events a person giving that answer
would cause (``pygame.event.post``); the window reads them with ``pygame.event.get`` like any
others. It keeps a log of what it pressed, so a test can check that the labels recorded are
the keys pressed. It can also make a mistake and undo it, skip, or quit after a number of
labels (by the quit key, by closing the window, or by Ctrl-C) to test the resume.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pygame

from shiv.human.ui import key

QUIT_MODES = ("key", "close", "interrupt")


class ScriptedPerson:
    """Answers like the scripted supervisor, through events; see the module docstring.

    Parameters
    ----------
    env:
        The run's environment (its ``expert_action`` / ``demo_action`` give the answers);
        None: the run's, set when the run builds it.
    device:
        ``"keys"`` or ``"gamepad"`` (joystick events; continuous (vx, vy) for grasping).
    reaction_s, think_s:
        The delay model: ``reaction_s + Exponential(think_s)`` seconds after the state is
        ready (its replay over) before the answer's events are posted.
    seed:
        Seeds the delay model.
    quit_after, quit_mode:
        Quit when the ``quit_after``-th state of this session is shown (None: never), by
        the quit key, closing the window, or a KeyboardInterrupt (Ctrl-C).
    mistakes, skips:
        ``(iteration, position)`` pairs: there, first give a wrong label and undo it at the
        next state; or skip the state.
    """

    def __init__(
        self,
        env: Any,
        device: str = "keys",
        reaction_s: float = 0.01,
        think_s: float = 0.01,
        seed: int = 0,
        quit_after: int | None = None,
        quit_mode: str = "key",
        mistakes: set[tuple[int, int]] | frozenset = frozenset(),
        skips: set[tuple[int, int]] | frozenset = frozenset(),
    ) -> None:
        if device not in ("keys", "gamepad"):
            raise ValueError(f"device must be 'keys' or 'gamepad', got {device!r}")
        if quit_mode not in QUIT_MODES:
            raise ValueError(f"quit_mode must be one of {QUIT_MODES}, got {quit_mode!r}")
        self.env = env
        self.device = device
        self.reaction_s = float(reaction_s)
        self.think_s = float(think_s)
        self.rng = np.random.default_rng(seed)
        self.quit_after = quit_after
        self.quit_mode = quit_mode
        self.mistakes = set(mistakes)
        self.skips = set(skips)
        self.shown = 0
        self.pressed: dict[tuple[int, int], Any] = {}  # (iteration, position) -> label or None
        self.events_posted = 0
        self.delays: list[float] = []
        self._due: list[tuple[float, Any]] = []
        self._undo_next = False

    def delay(self) -> float:
        d = self.reaction_s + (float(self.rng.exponential(self.think_s)) if self.think_s else 0.0)
        self.delays.append(d)
        return d

    def _schedule(self, at: float, events: list[Any]) -> None:
        self._due.extend((at, e) for e in events)

    def tick(self, now: float) -> None:
        """Post the events that are due (called by the window before it reads its events)."""
        due = [e for t, e in self._due if t <= now]
        self._due = [(t, e) for t, e in self._due if t > now]
        for event in due:
            if event == "interrupt":
                raise KeyboardInterrupt
            pygame.event.post(event)
            self.events_posted += 1

    # labelling
    def present(
        self, ui: Any, ready_at: float, iteration: int, position: int, snapshot: Any, pending: Any
    ) -> None:
        """A flagged state is on screen (after its replay from ``ready_at``): answer it."""
        self._due.clear()
        self.shown += 1
        at = ready_at + self.delay()
        if self.quit_after is not None and self.shown > self.quit_after:
            quit_event = {
                "key": key(pygame.K_ESCAPE),
                "close": pygame.event.Event(pygame.QUIT),
                "interrupt": "interrupt",
            }[self.quit_mode]
            self._schedule(at, [quit_event])
            return
        if self._undo_next:
            self._undo_next = False
            self._schedule(at, [key(pygame.K_BACKSPACE)])
            return
        where = (iteration, position)
        if where in self.skips:
            self.pressed[where] = None
            self._schedule(at, [key(pygame.K_TAB)])
            return
        self.env.set_state(snapshot)
        answer = self.env.expert_action()
        if where in self.mistakes:
            self.mistakes.discard(where)
            self._undo_next = True
            answer = self._wrong(answer)
        else:
            self.pressed[where] = ui.pressed_label(answer, self.device)
        self._schedule(at, ui.label_events(answer, pending, self.device))

    def _wrong(self, answer: Any) -> Any:
        a = np.asarray(answer)
        if np.issubdtype(a.dtype, np.integer):
            return (int(a) + 1) % 3
        wrong = np.array(a, dtype=float)
        wrong[:2] = -np.clip(wrong[:2], -1, 1) if np.any(wrong[:2]) else 1.0
        return wrong

    def confirm(self, ready_at: float) -> None:
        """The iteration's labels are all given: confirm them (Enter)."""
        self._due.clear()
        self._schedule(ready_at + self.delay(), [key(pygame.K_RETURN)])

    # demonstrating
    def start_demo(self, ready_at: float) -> None:
        self._due.clear()
        self._schedule(ready_at + self.delay(), [key(pygame.K_RETURN)])

    def teleop(self, ui: Any, held: Any) -> Any:
        """Hold the keys (or the stick) for the demonstrator's control now; returns it."""
        answer = self.env.demo_action()
        for event in ui.teleop_events(answer, held, self.device):
            pygame.event.post(event)
            self.events_posted += 1
        return ui.pressed_control(answer, self.device)
