"""The folders Hydra makes for a run that is then refused, and their removal.

Hydra creates a run's directory (and its parents, and a sweep's directory) before the task
starts, so a config that :func:`shiv.app.config.validate` refuses, or one Hydra cannot
compose, would leave ``outputs/runs/needle/shiv/<time>_seed0`` behind holding nothing but
Hydra's own files. :class:`RecordNewFolders` notes, when a run or sweep starts, the outermost
folder that does not exist yet; after a refusal :func:`remove_new_folders` removes what this
process created there, only where it holds Hydra's files alone: a run's results, or any
file someone else put there, keeps its folder.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)

#: What Hydra writes into a run or sweep directory by itself: the composed configs, the
#: sweep's config, and the job's log file (``<job name>.log``).
HYDRA_DIRS = (".hydra",)
HYDRA_FILES = ("multirun.yaml",)
HYDRA_SUFFIXES = (".log",)

#: The outermost folders this process's Hydra run is about to create (see the callback).
_created: list[Path] = []
#: The run and sweep folders this process was asked to make (hydra.run.dir, hydra.sweep.dir,
#: output_dir), absolute: an error making one of them (or a folder on its path) is the
#: user's choice of folder, told in one line (``shiv.app.cli_errors.unmakeable_folder``).
output_folders: list[Path] = []


def outermost_missing(path: str | Path) -> Path | None:
    """The outermost of ``path`` and its parents that does not exist (None: it exists)."""
    path = Path(path).absolute()
    if path.exists():
        return None
    missing = path
    for parent in path.parents:
        if parent.exists():
            break
        missing = parent
    return missing


def is_hydra_file(path: Path) -> bool:
    """True for what Hydra writes into a run or sweep directory on its own."""
    if path.is_dir():
        return path.name in HYDRA_DIRS
    return path.name in HYDRA_FILES or path.suffix in HYDRA_SUFFIXES


def remove_hydra_leftovers(folder: str | Path) -> bool:
    """Remove ``folder`` if, once its sub-folders are cleaned the same way, it holds nothing
    but Hydra's own files; return whether it was removed. Anything else keeps it."""
    folder = Path(folder)
    if not folder.is_dir() or folder.is_symlink():
        return False
    for child in list(folder.iterdir()):
        if child.is_dir() and not child.is_symlink() and not is_hydra_file(child):
            remove_hydra_leftovers(child)
    if all(is_hydra_file(child) for child in folder.iterdir()):
        shutil.rmtree(folder)
        return True
    return False


def remove_new_folders() -> None:
    """After a refused run or sweep: remove the folders this process created for it, where
    they hold Hydra's files only."""
    while _created:
        root = _created.pop()
        try:
            remove_hydra_leftovers(root)
        except OSError as err:  # a folder we cannot clean up is left, never a new error
            log.debug("could not remove %s: %s", root, err)


def note_new_folder(path: str | Path) -> None:
    """Remember ``path`` as an output folder, and its outermost folder that does not exist
    yet."""
    note_output_folder(path)
    missing = outermost_missing(path)
    if missing is not None:
        _created.append(missing)


def note_output_folder(path: str | Path) -> None:
    """Remember ``path`` as a folder this process makes for its results."""
    folder = Path(path).absolute()
    if folder not in output_folders:
        output_folders.append(folder)


class RecordNewFolders(Callback):
    """Notes, before Hydra creates them, the folders a run or a sweep will create.

    Runs in the launching process; :func:`remove_new_folders` uses what it noted. A value it
    cannot resolve is ignored: recording must never be what stops a run.
    """

    def _note(self, config: DictConfig, key: str) -> None:
        try:
            note_new_folder(str(config.hydra[key].dir))
        except Exception as err:  # an unresolvable directory is Hydra's to report
            log.debug("not recording hydra.%s.dir: %s", key, err)

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._note(config, "run")

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._note(config, "sweep")
