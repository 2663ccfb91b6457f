"""``python -m shiv.experiments.compare A B``: do two reproductions hold the same results?

Compares every file below two output directories of ``make reproduce-paper`` (or two sweep
directories): byte for byte, and for CSVs value for value (an int and a float of the same
number agree) once the columns that record *how*
a run went rather than *what* it found are set aside (wall-clock times, and ``config_hash``,
which includes the code's fingerprint and so changes with any edit). Files that name the
machine, the output path or the attempt are skipped: Hydra's ``.hydra/`` records,
``multirun.yaml``, the log files, the manifests (whose digests cover the time columns), the
markers of a run reused or adopted from another directory (``.reused``, ``.adopted``), the
shared-work cache and the time table (``timing.csv``).
Exit status 0 when every compared file agrees, 1 otherwise, so a restructure or a refactor
can be checked with one command::

    make reproduce-paper SCALE=quick OUT=/tmp/before   # on the old commit
    make reproduce-paper SCALE=quick OUT=/tmp/after    # on the new one
    python -m shiv.experiments.compare /tmp/before /tmp/after
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

#: Columns that describe the run's circumstances, not its results.
CIRCUMSTANCE_COLUMNS = ("wall_time_s", "config_hash")
#: Path parts and file names that record the machine, the paths or the attempt (and the
#: shared-work cache, which holds no result of its own and exists only when it was on, and
#: the time table, which holds only how long things took).
SKIPPED_PARTS = ("logs", ".hydra", "cache")
SKIPPED_NAMES = ("multirun.yaml", "manifest.json", "timing.csv", ".reused", ".adopted")


def is_circumstance(column: str) -> bool:
    """True for a column that records how long a phase took or which code ran it."""
    return column.startswith("time_") or column in CIRCUMSTANCE_COLUMNS


def compared_files(root: Path) -> set[Path]:
    """Every file below ``root`` that holds results, relative to ``root``."""
    return {
        p.relative_to(root)
        for p in root.rglob("*")
        if p.is_file()
        and not any(part in SKIPPED_PARTS for part in p.relative_to(root).parts)
        and p.name not in SKIPPED_NAMES
        and not p.name.endswith((".tmp", ".log"))
    }


def same_values(a: Path, b: Path, ignored: tuple[str, ...] = ()) -> bool:
    """Two CSVs with the same columns and equal values outside the circumstance columns and
    the ``ignored`` ones (which may also exist on one side only, e.g. a new parameter)."""
    try:
        fa, fb = pd.read_csv(a), pd.read_csv(b)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        return False
    fa = fa.drop(columns=[c for c in ignored if c in fa.columns])
    fb = fb.drop(columns=[c for c in ignored if c in fb.columns])
    if list(fa.columns) != list(fb.columns):
        return False
    kept = [c for c in fa.columns if not is_circumstance(c)]
    return all(same_column(fa[c], fb[c]) for c in kept)


def same_column(a: pd.Series, b: pd.Series) -> bool:
    """Equal values, NaN where the other has NaN. A column of ints and one of floats agree
    when they hold the same numbers: a parameter given as ``200`` in one run and ``200.0`` in
    another is one value (``shiv.app.run_identity.normal_numbers``: the same run; a run
    adopted from another directory keeps the other's spelling)."""
    if a.equals(b):
        return True
    numbers = all(
        pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s) for s in (a, b)
    )
    if not numbers or len(a) != len(b) or a.dtype == b.dtype:
        return False
    return bool(np.array_equal(a.to_numpy(float), b.to_numpy(float), equal_nan=True))


@dataclass
class Comparison:
    """What agreed and what did not between two output directories."""

    identical: list[Path] = field(default_factory=list)
    same_but_times: list[Path] = field(default_factory=list)
    different: list[Path] = field(default_factory=list)
    only_a: list[Path] = field(default_factory=list)
    only_b: list[Path] = field(default_factory=list)

    @property
    def agree(self) -> bool:
        return not (self.different or self.only_a or self.only_b)


def compare(a: str | Path, b: str | Path, ignored: tuple[str, ...] = ()) -> Comparison:
    """Compare the result files below ``a`` and ``b`` (see the module docstring); CSV columns
    named in ``ignored`` are set aside too."""
    a, b = Path(a), Path(b)
    for root in (a, b):
        if not root.is_dir():
            raise FileNotFoundError(f"{root} is not a directory")
    files_a, files_b = compared_files(a), compared_files(b)
    out = Comparison(only_a=sorted(files_a - files_b), only_b=sorted(files_b - files_a))
    for rel in sorted(files_a & files_b):
        if (a / rel).read_bytes() == (b / rel).read_bytes():
            out.identical.append(rel)
        elif rel.suffix == ".csv" and same_values(a / rel, b / rel, ignored):
            out.same_but_times.append(rel)
        else:
            out.different.append(rel)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print the comparison; exit 0 when the two directories hold the same results."""
    parser = argparse.ArgumentParser(
        prog="python -m shiv.experiments.compare", description=__doc__.splitlines()[0]
    )
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument(
        "--ignore-column",
        action="append",
        default=[],
        metavar="NAME",
        help="also set aside this CSV column (repeatable), e.g. a parameter one side lacks",
    )
    args = parser.parse_args(argv)
    try:
        result = compare(args.a, args.b, tuple(args.ignore_column))
    except FileNotFoundError as err:
        print(f"compare: {err}", file=sys.stderr)
        return 2
    for label, paths in (
        ("differs", result.different),
        (f"only in {args.a}", result.only_a),
        (f"only in {args.b}", result.only_b),
    ):
        for path in paths:
            print(f"{label}: {path}")
    total = len(result.identical) + len(result.same_but_times) + len(result.different)
    print(
        f"{total} files compared: {len(result.identical)} byte-identical, "
        f"{len(result.same_but_times)} equal but for time and code-hash columns, "
        f"{len(result.different)} different; {len(result.only_a)} only in {args.a}, "
        f"{len(result.only_b)} only in {args.b}"
    )
    return 0 if result.agree else 1


if __name__ == "__main__":
    raise SystemExit(main())
