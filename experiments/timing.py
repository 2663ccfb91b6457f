"""``python -m shiv.experiments.timing <out>``: where a reproduction's time went.

The command line of :mod:`shiv.experiments.pipeline.timing`; ``--help`` lists its options.
"""

from __future__ import annotations

import sys

from shiv.experiments.pipeline.timing import main

if __name__ == "__main__":
    sys.exit(main())
