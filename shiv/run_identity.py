"""A run is identified by its resolved config, so finished runs are never recomputed.

The fingerprint hashes every resolved config value that can change a result (bookkeeping
such as the output directory or the progress bar excluded) together with the package
version. ``results.csv`` carries it in a ``config_hash`` column and is written atomically as
a run's last step, so a results file whose hash matches is a finished run of exactly this
config; a half-finished run has no results file, and a changed parameter has another hash.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig, OmegaConf

from shiv import __version__
from shiv.results import RESULTS_FILE

#: Top-level keys that do not change what a run computes.
BOOKKEEPING = ("output_dir", "progress", "pictures", "resume", "sweep")


def config_fingerprint(cfg: DictConfig) -> str:
    """A short stable hash of the result-relevant resolved config."""
    keys = [k for k in cfg if k not in BOOKKEEPING]
    resolved = OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)
    text = json.dumps({"config": resolved, "version": __version__}, sort_keys=True, default=str)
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
