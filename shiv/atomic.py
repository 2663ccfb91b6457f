"""Atomic file writes: every file the project writes goes through here.

Each file goes through a uniquely named temporary file in the target directory and a
rename, so a crash, a kill or a full disk leaves either the previous file or none (never a
truncated one) and no temporary file behind; the result gets ordinary permissions (0666
less the umask), so others on a shared file system can read it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:  # pandas and matplotlib are the caller's, imported with its frame or figure
    import pandas as pd
    from matplotlib.figure import Figure


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(
    path: Path, write: Callable[[IO], None], binary: bool = False, durable: bool = True
) -> Path:
    """Call ``write(handle)`` on a temporary file beside ``path``, then rename it to ``path``.

    ``durable`` flushes the file to the disk before the rename (``fsync``), so even a power
    cut leaves the old file or the new one; without it the rename is still atomic for every
    process, but a crash of the machine may leave a truncated file, which suits a file its
    reader can do without (the learner's checkpoint).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"newline": ""})) as f:
            write(f)
            f.flush()
            if durable:
                os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_csv_atomic(frame: pd.DataFrame, path: Path, durable: bool = True) -> Path:
    """Write ``frame`` to ``path`` atomically (see the module docstring and
    :func:`write_atomic` for ``durable``)."""
    return write_atomic(path, lambda handle: frame.to_csv(handle, index=False), durable=durable)


def write_text_atomic(text: str, path: Path) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return write_atomic(path, lambda handle: handle.write(text))


def save_figure_atomic(fig: Figure, path: Path) -> Path:
    """Save a matplotlib figure as PNG atomically, then release it."""
    try:
        return write_atomic(
            path,
            lambda handle: fig.savefig(handle, format="png", dpi=120, bbox_inches="tight"),
            binary=True,
        )
    finally:
        if getattr(fig.canvas, "manager", None) is not None:  # made through pyplot
            import matplotlib.pyplot as plt

            plt.close(fig)
