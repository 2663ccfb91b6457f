"""Print pip constraints that hold every dependency at the lowest release the project declares.

Reads ``[project].dependencies`` (and the ``dev`` extra) from pyproject.toml, so the lower
bounds live in one place: ``name>=X.Y.Z`` becomes ``name==X.Y.Z``; a bound with fewer than
three parts (``numpy>=1.26``) becomes ``name==1.26.*``, the lowest declared release series
with its newest bug-fix release (``==1.26`` alone would exclude 1.26.4, and some packages,
e.g. opencv-python-headless 4.8.0.76, never publish the bare number). Used by
``make test-lowest`` and CI.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

LOWER = re.compile(r"^\s*([A-Za-z0-9_.\-]+)(?:\[[^\]]*\])?\s*[^#]*?>=\s*([0-9][0-9.]*)")


def lowest_pins(pyproject: Path) -> list[str]:
    """One ``name==version`` constraint per dependency with a lower bound."""
    project = tomllib.loads(pyproject.read_text())["project"]
    requirements = [*project["dependencies"], *project["optional-dependencies"]["dev"]]
    pins = []
    for requirement in requirements:
        match = LOWER.match(requirement)
        if match is None:
            continue
        name, version = match.groups()
        version = version.rstrip(".")
        pins.append(f"{name}=={version}" if version.count(".") >= 2 else f"{name}=={version}.*")
    return pins


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[1]
    print("\n".join(lowest_pins(root / "pyproject.toml")))
    sys.exit(0)
