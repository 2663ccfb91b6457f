"""``python -m shiv.experiments.reproduce``: every figure and table of the paper, resumably.

The command line of :mod:`shiv.experiments.pipeline.driver` (``make reproduce-paper`` calls
it); ``--help`` lists its options.
"""

from __future__ import annotations

import sys

from shiv.experiments.pipeline.driver import main

if __name__ == "__main__":
    sys.exit(main())
