"""Which code computed a run: a hash of the sources that compute its results.

It lives apart from :mod:`shiv.app.run_identity` so that the modules a run's identity reads
(the constructor signatures of :mod:`shiv.app.signatures`, which the normal form of its
numbers needs) can key their own caches on the code without importing the run identity.
"""

from __future__ import annotations

import hashlib
from functools import cache
from pathlib import Path

#: Subpackages of ``shiv`` that compute no run's results: the configs (their values enter the
#: fingerprint resolved, :func:`shiv.app.run_identity.config_fingerprint`) and the
#: reproduction layer, which launches and aggregates runs. A wheel ships both inside
#: ``shiv/``; an editable install maps them from ``conf/`` and ``experiments/``. Leaving them
#: out gives the same fingerprint either way.
NOT_RUN_CODE = ("conf", "experiments")
#: The package directory (``shiv/``), found from this file rather than by importing the
#: package: ``shiv/__init__`` is the public facade, which no module imports
#: (``tests/test_structure.py``).
PACKAGE_DIR = Path(__file__).parent.parent


def run_code_files(root: Path) -> list[Path]:
    """The Python sources below the package directory ``root`` that compute a run's results:
    all but those of :data:`NOT_RUN_CODE`, in a fixed order."""
    return sorted(
        path for path in root.rglob("*.py") if path.relative_to(root).parts[0] not in NOT_RUN_CODE
    )


@cache
def code_fingerprint() -> str:
    """A hash of the source of the code that computes a run's results (the library and the
    application, :func:`run_code_files`), the same in an editable and in a wheel install."""
    root = PACKAGE_DIR
    digest = hashlib.sha256()
    for path in run_code_files(root):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()
