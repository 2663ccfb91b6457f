"""A run is identified by its resolved config, so finished runs are never recomputed.

The fingerprint hashes every resolved config value that can change a result (bookkeeping
such as the output directory or the progress bar excluded) together with the source of the
``shiv`` package, so a code change re-runs too. ``results.csv`` carries it in a
``config_hash`` column and is written atomically as a run's last step, so a results file
whose hash matches is a finished run of exactly this config and code; a half-finished run
has no results file, and a changed parameter has another hash.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig, OmegaConf

import shiv
from shiv.results import RESULTS_FILE

#: Touched in a run directory each time a later invocation reuses its finished results, so
#: that a progress display can count reused runs without reading the launchers' state
#: (the results file itself is never rewritten: its modification time proves it).
REUSED_FILE = ".reused"

#: Top-level keys that do not change what a run computes.
BOOKKEEPING = ("output_dir", "progress", "pictures", "resume", "sweep")


@cache
def code_fingerprint() -> str:
    """A hash of every Python source file of the installed ``shiv`` package."""
    root = Path(shiv.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def config_fingerprint(cfg: DictConfig) -> str:
    """A short stable hash of the result-relevant resolved config and of the code."""
    keys = [k for k in cfg if k not in BOOKKEEPING]
    resolved = OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)
    text = json.dumps({"config": resolved, "code": code_fingerprint()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def finished_results(out_dir: str | Path, fingerprint: str) -> pd.DataFrame | None:
    """The results already in ``out_dir`` if they are a finished run of ``fingerprint``."""
    path = Path(out_dir) / RESULTS_FILE
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, OSError):
        return None
    if "config_hash" not in frame or frame.empty:
        return None
    return frame if (frame["config_hash"].astype(str) == fingerprint).all() else None


def mark_reused(out_dir: str | Path, fingerprint: str) -> None:
    """Record that the finished run in ``out_dir`` was reused (see ``REUSED_FILE``)."""
    (Path(out_dir) / REUSED_FILE).write_text(fingerprint + "\n")
