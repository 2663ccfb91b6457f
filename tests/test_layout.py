"""The library stands apart from the Hydra application: importing it loads no ``shiv.app``
module, and importing it changes no global setting."""

from __future__ import annotations

import subprocess
import sys

LIBRARY = [
    "shiv",
    "shiv.atomic",
    "shiv.learner",
    "shiv.rounds",
    "shiv.rollout",
    "shiv.supervisor",
    "shiv.seeding",
    "shiv.policies",
    "shiv.policies.gram_svm",
    "shiv.policies.losses",
    "shiv.selectors",
    "shiv.kernels",
    "shiv.domains.driving",
    "shiv.domains.grasping",
    "shiv.domains.needle",
]


def test_the_library_imports_nothing_of_the_application():
    code = (
        "import importlib, sys\n"
        f"for name in {LIBRARY!r}:\n"
        "    importlib.import_module(name)\n"
        "app = sorted(m for m in sys.modules if m == 'shiv.app' or m.startswith('shiv.app.'))\n"
        "print(','.join(app))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"library modules import the application: {out.stdout}"
