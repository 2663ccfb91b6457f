"""Large-array allocation policy: NumPy's transparent-huge-page hint off by default.

NumPy asks the kernel for transparent huge pages (``madvise(MADV_HUGEPAGE)``) on every
large array. On the virtual machines these runs were measured on (2 cores, kernel with
``transparent_hugepage=madvise``) that makes each fresh large allocation many times slower,
nearly all of it system time (BENCHMARKS.md, "Figures that docstrings carried"). A driving
run allocates arrays the size of its data set at every iteration (the data set, Gram and
distance matrices), so the hint cost a paper-scale SHIV run a large share of its time.
NumPy's own switch is the ``NUMPY_MADVISE_HUGEPAGE`` environment variable, read when NumPy
is imported; :func:`prefer_small_pages` applies the same choice to an already imported NumPy
unless the user set that variable, whose value always wins. Only the application calls it
(``shiv-run``, the reproduction and its sweeps): importing the
library leaves NumPy as the importer set it.
"""

from __future__ import annotations

import os

import numpy as np

ENV_VAR = "NUMPY_MADVISE_HUGEPAGE"


def _multiarray():
    """NumPy's private multiarray module: ``numpy._core`` on NumPy 2, ``numpy.core`` on 1.26
    (where ``numpy._core`` can exist as an empty shim once a library imported it)."""
    for name in ("_core", "core"):
        multiarray = getattr(getattr(np, name, None), "multiarray", None)
        if hasattr(multiarray, "_set_madvise_hugepage"):
            return multiarray
    return None


def prefer_small_pages() -> bool:
    """Turn NumPy's huge-page hint off unless ``NUMPY_MADVISE_HUGEPAGE`` is set; True if off."""
    multiarray = _multiarray()
    getter = getattr(multiarray, "_get_madvise_hugepage", None)
    setter = getattr(multiarray, "_set_madvise_hugepage", None)
    if getter is None or setter is None:
        return False
    if ENV_VAR not in os.environ:
        setter(False)
    return not getter()
