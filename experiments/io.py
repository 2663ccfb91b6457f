"""Finding and reading the results a sweep wrote, wherever its launcher put them."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from shiv.results import RESULTS_FILE


def find_results(root: str | Path) -> list[Path]:
    """Every finished ``results.csv`` below ``root`` (temporary half-written files excluded).

    Results are written through a temporary file and a rename, so a file of this name is
    always complete; launchers differ only in how deep below the sweep directory it lies.
    """
    return sorted(p for p in Path(root).rglob(RESULTS_FILE) if p.is_file())


def load_results(root: str | Path) -> pd.DataFrame:
    """All runs below ``root`` concatenated into one tidy frame (one row per iteration)."""
    paths = find_results(root)
    if not paths:
        raise FileNotFoundError(f"no {RESULTS_FILE} found below {Path(root).resolve()}")
    frames = []
    for path in paths:
        frame = pd.read_csv(path)
        frame["run_dir"] = str(path.parent)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)
