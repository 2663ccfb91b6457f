"""The pygame window a person labels and demonstrates in (headless with SDL_VIDEODRIVER=dummy).

Keys in every domain (the domain's own keys are in :mod:`shiv.human.ui`):

- Backspace or Z: undo the last label of this iteration (pad Y)
- Tab: skip this state, it is left out of D (pad X)
- R: replay the frames leading to the state again
- Enter: confirm an iteration's labels; start a demonstration (pad A)
- P: pause a demonstration
- Esc or Q, or closing the window, or Ctrl-C: quit; every label given is already saved
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pygame

from shiv.human.ui import PAD_A, PAD_BACK, PAD_X, PAD_Y

QUIT_KEYS = (pygame.K_ESCAPE, pygame.K_q)
UNDO_KEYS = (pygame.K_BACKSPACE, pygame.K_z)
SKIP_KEYS = (pygame.K_TAB,)
REPLAY_KEYS = (pygame.K_r,)
CONFIRM_KEYS = (pygame.K_RETURN, pygame.K_KP_ENTER)
PAUSE_KEYS = (pygame.K_p,)
COMMON_HELP = (
    "Backspace/Z: undo   Tab: skip   R: replay   Esc/Q: quit (all labels are saved; "
    "rerun the same command to go on)"
)

SIZE = (940, 720)
_BG = (24, 24, 28)
_TEXT = (235, 235, 235)
_DIM = (160, 160, 170)
_BLUE = (90, 150, 255)
_ORANGE = (245, 160, 40)


class Quit(Exception):
    """Raised inside the window when the person quits; ``how`` says how."""

    def __init__(self, how: str) -> None:
        super().__init__(how)
        self.how = how


class SessionQuit(SystemExit):
    """The person stopped the run; everything they gave is in the label store.

    A ``SystemExit`` so that ``shiv-run`` ends with this one line and no traceback.
    """

    def __init__(self, how: str, store_path: Path, saved: int) -> None:
        self.how = how
        self.store_path = store_path
        self.saved = saved
        super().__init__(
            f"shiv-run: stopped by the supervisor ({how}); {saved} labels are saved in "
            f"{store_path}: run the same command again to go on from the next unlabelled state"
        )


def is_confirm(event: Any) -> bool:
    return (event.type == pygame.KEYDOWN and event.key in CONFIRM_KEYS) or (
        event.type == pygame.JOYBUTTONDOWN and event.button == PAD_A
    )


def is_undo(event: Any) -> bool:
    return (event.type == pygame.KEYDOWN and event.key in UNDO_KEYS) or (
        event.type == pygame.JOYBUTTONDOWN and event.button == PAD_Y
    )


def is_skip(event: Any) -> bool:
    return (event.type == pygame.KEYDOWN and event.key in SKIP_KEYS) or (
        event.type == pygame.JOYBUTTONDOWN and event.button == PAD_X
    )


def is_key(event: Any, keys: tuple[int, ...]) -> bool:
    return event.type == pygame.KEYDOWN and event.key in keys


class Window:
    """One pygame window for a run; ``poll`` returns the events, raising :class:`Quit`."""

    def __init__(self, title: str, fps: float = 60.0, person: Any = None) -> None:
        pygame.display.init()
        pygame.font.init()
        pygame.joystick.init()
        self.screen = pygame.display.set_mode(SIZE)
        pygame.display.set_caption(title)
        self.big = pygame.font.Font(None, 34)
        self.font = pygame.font.Font(None, 26)
        self.small = pygame.font.Font(None, 21)
        self.clock = pygame.time.Clock()
        self.fps = float(fps)
        self.person = person
        self.pads: dict[int, Any] = {}
        for i in range(pygame.joystick.get_count()):
            self._open_pad(i)

    def _open_pad(self, index: int) -> None:
        pad = pygame.joystick.Joystick(index)
        self.pads[pad.get_instance_id()] = pad

    def poll(self) -> list[Any]:
        """This frame's events (the scripted person's posted first); quitting raises Quit."""
        if self.person is not None:
            self.person.tick(time.monotonic())
        events = []
        for event in pygame.event.get():
            if event.type == pygame.QUIT:
                raise Quit("window closed")
            if event.type == pygame.JOYDEVICEADDED:
                self._open_pad(event.device_index)
            elif event.type == pygame.JOYDEVICEREMOVED:
                self.pads.pop(event.instance_id, None)
            elif is_key(event, QUIT_KEYS) or (
                event.type == pygame.JOYBUTTONDOWN and event.button == PAD_BACK
            ):
                raise Quit("quit key")
            events.append(event)
        return events

    def wait(self) -> None:
        self.clock.tick(self.fps)

    def _surface(self, image: np.ndarray) -> Any:
        image = np.ascontiguousarray(image, dtype=np.uint8)
        h, w = image.shape[:2]
        return pygame.image.frombuffer(image.tobytes(), (w, h), "RGB")

    def draw(
        self,
        panels: list[tuple[np.ndarray, str]],
        lines: list[tuple[str, str]],
        extra: np.ndarray | None = None,
    ) -> None:
        """Panels side by side at the top, then ``(text, style)`` lines below them."""
        self.screen.fill(_BG)
        x, bottom = 10, 10
        for image, caption in panels:
            surface = self._surface(image)
            self.screen.blit(surface, (x, 10))
            self.screen.blit(self.small.render(caption, True, _DIM), (x, 14 + surface.get_height()))
            if extra is not None and x > 10:
                self.screen.blit(self._surface(extra), (x, 40 + surface.get_height()))
            bottom = max(bottom, 34 + surface.get_height())
            x += surface.get_width() + 15
        y = bottom + 8
        styles = {
            "title": (self.big, _TEXT),
            "policy": (self.font, _BLUE),
            "label": (self.font, _ORANGE),
            "text": (self.font, _TEXT),
            "help": (self.small, _DIM),
        }
        for text, style in lines:
            font, colour = styles[style]
            self.screen.blit(font.render(text, True, colour), (10, y))
            y += font.get_linesize() + 2
        pygame.display.flip()

    def save(self, path: str | Path) -> Path:
        """The window as it is now, as a PNG."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        pygame.image.save(self.screen, str(path))
        return path

    def close(self) -> None:
        pygame.display.quit()
