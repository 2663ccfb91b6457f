"""``shiv-run -m`` as one sweep of a reproduction, its workers killed with it.

The reproduction starts each sweep as the leader of its own process group, and asks the
kernel to send it SIGTERM when the reproduction dies, however it dies (even ``kill -9``).
A launcher's workers (joblib's loky processes) outlive their launcher when only the
launcher is terminated: they are re-parented and keep computing. So here SIGTERM (and
SIGHUP) kill the whole process group, workers included, at once; a reproduction then leaves
nothing running behind it, and its finished runs stay on disk for the next attempt.
"""

from __future__ import annotations

import os
import signal
import sys


def _kill_group(signum: int, _frame: object) -> None:
    os.killpg(os.getpgrp(), signal.SIGKILL)


def main() -> None:
    """Install the group-killing handlers, then run ``shiv-run`` with this process's argv."""
    if os.getpgrp() == os.getpid():  # only as a group leader: never kill a caller's group
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, _kill_group)
    from shiv.app.main import main as shiv_run

    sys.argv[0] = "shiv-run"
    shiv_run()


if __name__ == "__main__":
    main()
