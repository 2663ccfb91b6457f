"""Finished runs found by their fingerprint wherever they were written, so a run that two
sweeps both need is computed once.

Two jobs of a reproduction can be the same run in two directories: Table I's sigma 200 on a
track is the sigma_r = sigma ablation's sigma 200 on that track (the same resolved config,
:func:`shiv.app.run_identity.config_fingerprint`, once its numbers are in their normal
form). A run's own directory only finds a finished run of its own; this module finds one
anywhere:

* :class:`FinishedRuns` is an index in the shared-work directory (``<cache_dir>/finished/
  <2 hex digits>/<fingerprint>.json``, naming the run directory), written when a run
  finishes or is reused, read by a run that has no finished results of its own;
* :func:`find_finished` walks directories for a manifest of the fingerprint, for callers
  without an index (e.g. a reproduction's sweeps written before the index existed);
* :func:`adopt_finished` gives a run directory the finished run of another: its result files
  copied (the ``results.csv`` checked against the source's manifest), the manifest written
  last, ``.adopted`` naming the source. The copy is the run: same config, same code, same
  results; only its ``time_*`` and ``wall_time_s`` columns are the source's own.

A run with ``cache_dir`` set does this itself (:func:`shiv.app.run.run`): before computing, it
adopts a finished run of its fingerprint from the index; when it finishes, it records itself.
An index entry that no longer holds a finished run of its fingerprint (moved, recomputed,
damaged) is ignored. A person's run (``supervisor=human``, ``demonstrator=human``) never
adopts nor records, as it never uses the shared-work cache.
"""

from __future__ import annotations

import json
import logging
import shutil
from collections.abc import Iterable
from pathlib import Path

from omegaconf import DictConfig

from shiv.app.cache import shared_directory
from shiv.app.results import RESULTS_FILE
from shiv.app.run_identity import (
    CHECKPOINT_PREFIX,
    MANIFEST_FILE,
    REUSED_FILE,
    file_digest,
    read_manifest,
    why_unfinished,
)
from shiv.atomic import write_atomic, write_text_atomic

log = logging.getLogger(__name__)

#: The index's folder below the shared-work directory.
INDEX_DIR = "finished"
#: Written in a run directory that adopted another's finished run: the source and fingerprint.
ADOPTED_FILE = ".adopted"
#: What a run directory holds that is no part of its results: Hydra's record of the job, its
#: log, the markers of reuse and adoption (the manifest is written last, by the adoption).
NOT_COPIED = (".hydra", MANIFEST_FILE, REUSED_FILE, ADOPTED_FILE)


class FinishedRuns:
    """The index of finished runs by fingerprint below ``directory`` (the shared-work
    directory, ``cache_dir``)."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)

    def path(self, fingerprint: str) -> Path:
        """``<directory>/finished/<fingerprint[:2]>/<fingerprint>.json``."""
        return self.directory / INDEX_DIR / fingerprint[:2] / f"{fingerprint}.json"

    def record(self, fingerprint: str, run_dir: str | Path) -> None:
        """Name ``run_dir`` as holding the finished run of ``fingerprint`` (atomically; the
        last run recorded wins, any of them will do)."""
        entry = {"config_hash": fingerprint, "run_dir": str(Path(run_dir).resolve())}
        path = self.path(fingerprint)
        path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps(entry) + "\n"
        write_atomic(path, lambda handle: handle.write(text), durable=False)

    def find(self, fingerprint: str, *, besides: str | Path | None = None) -> Path | None:
        """The recorded run directory of ``fingerprint`` if it still holds that finished,
        intact run (and is not ``besides``); None otherwise."""
        try:
            entry = json.loads(self.path(fingerprint).read_text())
            run_dir = Path(entry["run_dir"])
        except (OSError, ValueError, KeyError, TypeError):
            return None
        if besides is not None and _same_dir(run_dir, besides):
            return None
        return run_dir if why_unfinished(run_dir, fingerprint) is None else None


def finished_runs(cfg: DictConfig) -> FinishedRuns | None:
    """The index of ``cfg``'s shared-work directory, or None where the shared-work cache is
    off (:func:`shiv.app.cache.shared_directory`: no ``cache_dir``, or a person labels)."""
    directory = shared_directory(cfg)
    return None if directory is None else FinishedRuns(directory)


def _same_dir(a: str | Path, b: str | Path) -> bool:
    return Path(a).resolve() == Path(b).resolve()


def find_finished(
    fingerprint: str, roots: Iterable[str | Path], *, besides: str | Path | None = None
) -> Path | None:
    """The first run directory below ``roots`` (in sorted order) holding a finished, intact
    run of ``fingerprint``, other than ``besides``; None if there is none. Reads every
    ``manifest.json`` below the roots (about 2,500 in a paper-scale reproduction): build a
    :class:`FinishedRuns` index where it is called often."""
    for root in roots:
        for manifest in sorted(Path(root).rglob(MANIFEST_FILE)):
            run_dir = manifest.parent
            if besides is not None and _same_dir(run_dir, besides):
                continue
            found = read_manifest(run_dir)
            ours = found is not None and found["config_hash"] == fingerprint
            if ours and why_unfinished(run_dir, fingerprint) is None:
                return run_dir
    return None


def adopt_finished(source: str | Path, dest: str | Path, fingerprint: str) -> bool:
    """Give ``dest`` the finished run of ``fingerprint`` in ``source``: its files (but
    :data:`NOT_COPIED`, logs and checkpoints) copied, the copied ``results.csv`` checked
    against the source's manifest, then the manifest written last and ``.adopted`` beside
    it. False (and ``dest`` left without a manifest) when ``source`` holds no such run or
    changed while it was copied."""
    source, dest = Path(source), Path(dest)
    manifest = read_manifest(source)
    if manifest is None or why_unfinished(source, fingerprint) is not None:
        return False
    dest.mkdir(parents=True, exist_ok=True)
    (dest / MANIFEST_FILE).unlink(missing_ok=True)
    for item in sorted(source.iterdir()):
        if item.name in NOT_COPIED or item.name.startswith(CHECKPOINT_PREFIX):
            continue
        if item.suffix in (".log", ".tmp") or item.name.startswith(".nfs"):
            continue
        target = dest / item.name
        if item.is_dir():
            shutil.copytree(item, target, dirs_exist_ok=True)
        elif item.is_file():
            shutil.copy2(item, target)
    if file_digest(dest / RESULTS_FILE) != manifest["sha256"]:
        log.warning("%s changed while it was copied to %s; not adopted", source, dest)
        return False
    note = json.dumps({"config_hash": fingerprint, "source": str(source.resolve())}) + "\n"
    write_atomic(dest / ADOPTED_FILE, lambda handle: handle.write(note), durable=False)
    write_text_atomic(json.dumps(manifest, indent=1) + "\n", dest / MANIFEST_FILE)
    log.info("%s: the finished run of this config in %s adopted, not recomputed", dest, source)
    return True
