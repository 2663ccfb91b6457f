"""``shiv-aggregate ARTIFACT RESULTS_DIR [--out DIR]``: re-draw a paper artifact from saved runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shiv.experiments.artifacts import aggregate
from shiv.experiments.io import UnfinishedRunError
from shiv.experiments.registry import NAMES


def main(argv: list[str] | None = None) -> int:
    """Aggregate the results below RESULTS_DIR into ARTIFACT's CSV and PNG."""
    parser = argparse.ArgumentParser(prog="shiv-aggregate", description=__doc__)
    parser.add_argument("artifact", choices=sorted(NAMES))
    parser.add_argument("results_dir", type=Path, help="a sweep directory with results.csv files")
    parser.add_argument("--out", type=Path, default=None, help="default: RESULTS_DIR")
    parser.add_argument(
        "--skip-unfinished",
        action="store_true",
        help="leave out (with a warning) results that are not finished runs, instead of failing",
    )
    args = parser.parse_args(argv)
    try:
        summary = aggregate(
            args.artifact, args.results_dir, args.out or args.results_dir, args.skip_unfinished
        )
    except (FileNotFoundError, UnfinishedRunError) as err:
        print(f"shiv-aggregate: {err}", file=sys.stderr)
        return 2
    except (KeyError, ValueError) as err:
        print(
            f"shiv-aggregate: {args.results_dir} does not hold {args.artifact} runs that can be "
            f"aggregated ({type(err).__name__}: {err})",
            file=sys.stderr,
        )
        return 2
    print(summary.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
