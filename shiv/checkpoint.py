"""The learner's checkpoint: what continues an interrupted run, and the identity it is keyed by.

After an iteration :meth:`shiv.learner.OnlineLearner.learn` may pickle its :class:`Progress`
(D and the fitted selector in its rounds, the finished results, the supervisor's query
count); a later call with the same settings and D0 continues after it, with results equal to
an uninterrupted run's. The settings are known by :func:`identity`, a process-independent
description of the estimators and selectors (class and parameters, arrays by digest). A
Ctrl-C inside a fit is held until the fit ends (:func:`interrupts_deferred`), so the
checkpoint written on Ctrl-C never holds a half-fitted selector.
"""

from __future__ import annotations

import hashlib
import inspect
import logging
import pickle
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shiv.atomic import write_atomic
from shiv.rounds import LearningRounds

log = logging.getLogger(__name__)

#: Bumped when the checkpoint's contents change meaning (an older file is refused).
CHECKPOINT_VERSION = 1


@dataclass(frozen=True)
class Mark:
    """Where learning stood after the last iteration reported to ``on_iteration``: the
    results, the rows of D and the supervisor's queries."""

    results: int
    rows: int
    queries: int


#: What :func:`attributes_of` gives for an object without ``__dict__`` (nothing to restore).
NO_ATTRIBUTES: dict[str, Any] = {}


def attributes_of(obj: Any) -> dict[str, Any]:
    """A shallow copy of ``obj``'s attributes (:data:`NO_ATTRIBUTES` if it keeps none in
    ``__dict__``): a scikit-learn style fit assigns its learned state anew, so restoring
    them undoes it."""
    try:
        return dict(vars(obj))
    except TypeError:
        return NO_ATTRIBUTES


@contextmanager
def interrupts_deferred(learner: Any) -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) that arrives inside the block until the block has ended, so a
    fit is never left half-done (the checkpoint written on Ctrl-C holds the fitted selector
    and its kernel cache). Only where Python's own handler is in place, in the main thread;
    elsewhere the block runs as it is, and an exception out of it sets
    ``learner._unsafe_to_checkpoint``."""
    main = threading.current_thread() is threading.main_thread()
    if not main or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        try:
            yield
        except BaseException:
            learner._unsafe_to_checkpoint = True
            raise
        return
    pending: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if pending:
            raise KeyboardInterrupt


@dataclass
class Progress:
    """Everything :meth:`OnlineLearner.learn` needs to continue: D and the fitted selector
    (in ``rounds``), the finished results and the supervisor's query count."""

    fingerprint: str
    rounds: LearningRounds
    #: The learner's :class:`shiv.learner.IterationResult` of each finished iteration.
    results: list[Any]
    queries: int
    finished: bool = False
    version: int = CHECKPOINT_VERSION


def constructor_params(obj: Any) -> dict[str, Any] | None:
    """``get_params(deep=False)``, or the constructor's arguments as stored under their own
    names (the scikit-learn convention); None for an object that is neither."""
    if isinstance(obj, type) or obj is None or isinstance(obj, str | int | float | bool):
        return None
    if callable(getattr(obj, "get_params", None)):
        return obj.get_params(deep=False)
    try:
        names = [
            name
            for name, p in inspect.signature(type(obj)).parameters.items()
            if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        ]
    except (TypeError, ValueError):
        return None
    if names and all(hasattr(obj, name) for name in names):
        return {name: getattr(obj, name) for name in names}
    return None


def identity(obj: Any) -> str:
    """A process-independent description of an estimator, selector or parameter value:
    estimators by their class and parameters (recursively), arrays by a digest, other
    objects (e.g. a shared cache) by their class, never by their address."""
    params = constructor_params(obj)
    if params is not None:
        inner = ", ".join(f"{key}={identity(params[key])}" for key in sorted(params))
        return f"{type(obj).__qualname__}({inner})"
    if isinstance(obj, np.ndarray):
        return digest(obj)
    if isinstance(obj, list | tuple):
        return "[" + ", ".join(identity(item) for item in obj) + "]"
    if isinstance(obj, dict):
        return "{" + ", ".join(f"{k!r}: {identity(obj[k])}" for k in sorted(obj, key=repr)) + "}"
    if obj is None or isinstance(obj, str | bool | int | float | np.generic):
        return repr(obj)
    return type(obj).__qualname__


def digest(array: np.ndarray) -> str:
    array = np.ascontiguousarray(array)
    return hashlib.sha256(f"{array.dtype}{array.shape}".encode() + array.tobytes()).hexdigest()


def save_checkpoint(path: str | Path, progress: Progress) -> None:
    """Write the checkpoint atomically but without ``fsync``: at paper scale a driving
    checkpoint holds D's features (hundreds of MB), and flushing each to the disk took a
    tenth of a run. A crash of the machine may then leave it truncated, and
    :func:`load_checkpoint` starts the run afresh from such a file."""
    write_atomic(
        Path(path),
        lambda handle: pickle.dump(progress, handle, protocol=pickle.HIGHEST_PROTOCOL),
        binary=True,
        durable=False,
    )


def load_checkpoint(path: str | Path, fingerprint: str) -> Progress | None:
    """The progress saved at ``path``; None if there is no file, or only a truncated one (a
    crash of the machine while it was written: the run starts afresh, with a warning); an
    error if it is another run's."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with path.open("rb") as handle:
            progress = pickle.load(handle)
    except (EOFError, pickle.UnpicklingError) as err:
        log.warning("checkpoint %s is unreadable (%s); starting the run afresh", path, err)
        return None
    if not isinstance(progress, Progress) or progress.version != CHECKPOINT_VERSION:
        raise ValueError(f"checkpoint {path} is not a learner checkpoint of this version")
    if progress.fingerprint != fingerprint:
        raise ValueError(
            f"checkpoint {path} was written by another run (other learner settings or D0): "
            "remove it or pass another path"
        )
    return progress
