"""Work shared across the runs of a seed, computed once: an exact, content-addressed cache.

Every method on a seed starts from the same D0 and the same D0-trained policy (paper
Sec. V: iteration 0 is the policy of D0 alone). So the demonstrations, the supervisor's
costs (C_sup, and C_sup over the evaluation episodes), and iteration 0's roll-out, its
evaluation episodes and the audit's labels of that roll-out are the same for DAgger, SHIV,
every random control, every budget and every bandwidth. Each is a *part* of an entry
addressed by a hash of everything it can depend on: the resolved config without the method,
the iteration count, which iterations are evaluated and whether they are audited, the
bandwidth search, Fig. 6's selector list, the domain's kernel settings and SHIV defaults
(only the selectors read them) and the bookkeeping keys, plus the source of the ``shiv``
package. Every domain reseeds its randomness at each
``reset(seed=...)``, so a part computed by one run is the value every other run of the key
would compute: results are identical with and without the cache.

The policy of D0 is not stored: each run refits it (deterministic, and cheap beside a
roll-out), so that it shares nothing with another run's objects. Entries are pickles written
atomically (temporary file and rename); a lock per part makes a second worker that wants it
at the same moment wait for the first instead of computing it twice; an unreadable entry
is recomputed with one log line. Arrays of float64 that hold float32 values exactly (the
driving domain's HOG features) are stored as float32 and restored bit for bit.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from filelock import FileLock
from omegaconf import DictConfig, OmegaConf

from shiv.app.bookkeeping import BOOKKEEPING
from shiv.app.run_identity import code_fingerprint
from shiv.atomic import write_atomic

log = logging.getLogger(__name__)

T = TypeVar("T")

#: Bumped when what a part holds changes meaning (an entry of another format is recomputed).
CACHE_FORMAT = 1
#: Top-level config keys the shared work does not depend on: what differs between the
#: methods of a seed (``method`` and the bandwidth search behind ``method.sigma=auto``),
#: how many iterations follow iteration 0, which of them are evaluated (iteration 0 always
#: is) and whether the roll-outs are audited (the audit's labels of iteration 0's roll-out
#: are the supervisor's, whoever reads them), and Fig. 6's selector list (another
#: experiment).
NOT_SHARED = (
    "method",
    "iterations",
    "eval_iterations",
    "audit",
    "tune",
    "query_selection",
    "hydra",
)
#: Keys of ``domain`` the shared work does not depend on: the selectors' kernel engine and
#: SHIV's defaults (read only through ``method``). D0 and C_sup are the demonstrator's and
#: the supervisor's, iteration 0's roll-out, evaluation episodes and audit labels those of
#: the policy fitted on D0, which sees no kernel: so a kernel setting (the standardise-frozen
#: ablations) reads the default's shared work.
NOT_SHARED_DOMAIN = ("kernel", "sigma", "sigma_r", "eps")
#: Smallest float64 array worth the float32 check.
_NARROW_MIN_SIZE = 1024


def shared_key(cfg: DictConfig) -> str:
    """The address of ``cfg``'s shared work: a hash of the resolved config outside
    :data:`NOT_SHARED`, :data:`NOT_SHARED_DOMAIN` and the bookkeeping keys (the scale's and
    the domain's iteration counts left out too), with the code's fingerprint."""
    keys = [k for k in cfg if k not in BOOKKEEPING and k not in NOT_SHARED]
    resolved = OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)
    domain = resolved.get("domain") or {}
    for key in NOT_SHARED_DOMAIN:
        domain.pop(key, None)
    for sizes in (resolved.get("scale"), domain, domain.get("quick")):
        if isinstance(sizes, dict):
            sizes.pop("iterations", None)
    text = json.dumps({"config": resolved, "code": code_fingerprint()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _widen(narrow: np.ndarray) -> np.ndarray:
    """A float32 array stored for a float64 one, back to float64 (exact)."""
    return narrow.astype(np.float64)


class _NarrowingPickler(pickle.Pickler):
    """Pickles a float64 array whose values are all float32 values as float32 (half the
    bytes), to be widened back exactly on loading."""

    def reducer_override(self, obj: Any) -> Any:
        if (
            type(obj) is np.ndarray
            and obj.dtype == np.float64
            and obj.size >= _NARROW_MIN_SIZE
            and obj.ndim >= 1
        ):
            narrow = obj.astype(np.float32)
            wide = np.ascontiguousarray(obj)
            if np.array_equal(narrow.astype(np.float64).view(np.int64), wide.view(np.int64)):
                return _widen, (narrow,)
        return NotImplemented


def dumps(value: Any) -> bytes:
    """``value`` pickled with float32-exact float64 arrays narrowed (see the module)."""
    buffer = io.BytesIO()
    _NarrowingPickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(value)
    return buffer.getvalue()


class SharedWork:
    """The shared parts of one key in ``directory``: ``shared(part, compute)`` returns the
    stored value of ``part``, or computes, stores and returns it.

    ``hits`` and ``misses`` count the parts read and computed by this object.
    """

    def __init__(self, directory: str | Path, key: str) -> None:
        self.directory = directory
        self.key = key
        self.hits = 0
        self.misses = 0

    def path(self, part: str) -> Path:
        """Where ``part`` of this key is kept: ``<directory>/<key[:2]>/<key>-<part>.pkl``."""
        return Path(self.directory) / self.key[:2] / f"{self.key}-{part}.pkl"

    def __call__(self, part: str, compute: Callable[[], T]) -> T:
        path = self.path(part)
        path.parent.mkdir(parents=True, exist_ok=True)
        with FileLock(str(path.with_suffix(".lock"))):
            found, value = self._read(path, part)
            if found:
                self.hits += 1
                log.info("shared work: %s read from the cache (%s)", part, path)
                return value
            value = compute()
            payload = dumps({"format": CACHE_FORMAT, "key": self.key, "part": part, "value": value})
            write_atomic(path, lambda handle: handle.write(payload), binary=True)
            self.misses += 1
            log.info("shared work: %s computed and stored in the cache (%s)", part, path)
            return value

    def _read(self, path: Path, part: str) -> tuple[bool, Any]:
        """(True, value) for an intact entry of this key and part; (False, None) otherwise,
        after one log line if a file was there but could not be used."""
        if not path.is_file():
            return False, None
        try:
            with path.open("rb") as handle:
                entry = pickle.load(handle)
        except Exception as err:  # any unreadable entry is recomputed, never trusted
            log.warning(
                "shared work: %s is unreadable (%s: %s); recomputing it",
                path,
                type(err).__name__,
                err,
            )
            return False, None
        expected = {"format": CACHE_FORMAT, "key": self.key, "part": part}
        if not isinstance(entry, dict) or any(entry.get(k) != v for k, v in expected.items()):
            log.warning("shared work: %s holds another entry; recomputing it", path)
            return False, None
        return True, entry["value"]


def shared_directory(cfg: DictConfig) -> Path | None:
    """Where ``cfg``'s shared work is kept (``cache_dir``), or None when the cache is off
    (``cache_dir: null``) or a person labels or demonstrates (their answers are never
    replayed to another run)."""
    directory = cfg.get("cache_dir")
    if directory is None:
        return None
    supervisor = (cfg.get("supervisor") or {}).get("name", "scripted")
    if supervisor != "scripted" or cfg.get("demonstrator", "scripted") != "scripted":
        return None
    return Path(str(directory))


def shared_work(cfg: DictConfig) -> SharedWork | None:
    """The cache of ``cfg``'s shared work, or None where :func:`shared_directory` is."""
    directory = shared_directory(cfg)
    return None if directory is None else SharedWork(directory, shared_key(cfg))


def compute_here(part: str, compute: Callable[[], T]) -> T:
    """No cache: compute ``part`` now (the stand-in for a :class:`SharedWork`)."""
    return compute()
