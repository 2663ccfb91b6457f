"""``shiv-aggregate ARTIFACT RESULTS_DIR [--out DIR]``: re-draw a paper artifact from saved runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shiv.experiments.artifacts import ARTIFACTS, aggregate


def main(argv: list[str] | None = None) -> int:
    """Aggregate the results below RESULTS_DIR into ARTIFACT's CSV and PNG."""
    parser = argparse.ArgumentParser(prog="shiv-aggregate", description=__doc__)
    parser.add_argument("artifact", choices=sorted(ARTIFACTS))
    parser.add_argument("results_dir", type=Path, help="a sweep directory with results.csv files")
    parser.add_argument("--out", type=Path, default=None, help="default: RESULTS_DIR")
    args = parser.parse_args(argv)
    try:
        summary = aggregate(args.artifact, args.results_dir, args.out or args.results_dir)
    except FileNotFoundError as err:
        print(f"shiv-aggregate: {err}", file=sys.stderr)
        return 2
    print(summary.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
