"""The application turns NumPy's huge-page hint off unless the user chose with the env var;
importing the library changes nothing."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

# numpy._core on NumPy 2, numpy.core on 1.26 (the lowest release pyproject.toml declares),
# where numpy._core can be an empty shim once scipy or scikit-learn imported it.
GET = (
    "next(m for m in (getattr(getattr(numpy, n, None), 'multiarray', None) "
    "for n in ('_core', 'core')) if hasattr(m, '_get_madvise_hugepage'))"
    "._get_madvise_hugepage()"
)
APP = f"import numpy, shiv.app.memory; shiv.app.memory.prefer_small_pages(); print({GET})"
LIBRARY = f"import numpy; before = {GET}; import shiv, shiv.app.run; print(before == {GET})"


def probe(code: str, env_value: str | None) -> str:
    env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    if env_value is not None:
        env["NUMPY_MADVISE_HUGEPAGE"] = env_value
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return out.stdout.strip()


@pytest.mark.parametrize(
    ("env_value", "expected"), [(None, "False"), ("1", "True"), ("0", "False")]
)
def test_huge_page_hint_is_off_in_the_app_unless_the_user_set_it(env_value, expected):
    assert probe(APP, env_value) == expected


def test_importing_the_library_changes_nothing_global():
    assert probe(LIBRARY, None) == "True"
