"""A run is identified by its resolved config, so finished runs are never recomputed.

The fingerprint hashes every resolved config value that can change a result (bookkeeping
such as the output directory or the progress bar excluded) together with the source of the
code that computes a run's results (the library and the application), so a code change
re-runs too. ``results.csv`` carries it in a
``config_hash`` column. A run is *finished* only when its manifest (``manifest.json``,
written atomically as the run's very last step, after the results and the pictures) names
the same config hash, the row count and the SHA-256 of the ``results.csv`` beside it, and
why the run ended (``iterations``, ``stop_cost`` or ``single_rollout``). A results file
without a manifest, or one whose bytes, rows or hash differ from it (truncated, edited,
corrupted), is not trusted: the run is recomputed and one log line says why.
"""

from __future__ import annotations

import hashlib
import json
import logging
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from omegaconf import DictConfig, OmegaConf

from shiv.app.bookkeeping import BOOKKEEPING
from shiv.app.code_identity import NOT_RUN_CODE as NOT_RUN_CODE  # re-exported
from shiv.app.code_identity import code_fingerprint
from shiv.app.code_identity import run_code_files as run_code_files  # re-exported
from shiv.app.results import RESULTS_FILE
from shiv.atomic import write_text_atomic

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)

MANIFEST_FILE = "manifest.json"
#: Why a run ended: all its iterations, the stop rule (cost <= stop_cost), or Fig. 6's
#: single roll-out.
ENDINGS = ("iterations", "stop_cost", "single_rollout")

#: Touched in a run directory each time a later invocation reuses its finished results, so
#: that a progress display can count reused runs without reading the launchers' state
#: (the results file itself is never rewritten: its modification time proves it).
REUSED_FILE = ".reused"

#: The learner's checkpoint in a run directory is ``checkpoint-<config hash>.pkl``: only the
#: same config and code continue from it; it is deleted once the run is finished.
CHECKPOINT_PREFIX = "checkpoint-"

#: The OmegaConf resolver naming a run directory after its config: ``${shiv_run_id:}``.
RUN_ID_RESOLVER = "shiv_run_id"


@cache
def exact_floats() -> dict[str, str]:
    """``read_csv`` keywords that give back the very floats a run wrote, so a reused run
    returns them bit for bit: pandas >= 3 reads them exactly by default (and deprecates
    ``float_precision``); older pandas' default parser can be off in the last bit."""
    import pandas as pd

    return {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def __getattr__(name: str) -> dict[str, str]:
    """``EXACT_FLOATS``, the keywords of :func:`exact_floats`, computed when first read (its
    pandas import is not paid by ``shiv-run --help``)."""
    if name == "EXACT_FLOATS":
        return exact_floats()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: The config nodes whose schema is derived from the constructor their ``_target_`` names
#: (:mod:`shiv.app.config`): the selector's and the environment's.
CONSTRUCTOR_NODES = (("method",), ("domain", "env"))


def normal_numbers(resolved: dict[str, Any]) -> dict[str, Any]:
    """``resolved`` (a resolved config, changed in place and returned) with one form for each
    number a constructor takes as a float: an int given for a parameter annotated as a float
    (and no int) becomes that float, as OmegaConf turns ``method.nu=1`` into 1.0 for a float
    field. Such parameters are typed ``Any`` in the schema only because they also take a
    string (``sigma`` takes ``auto``, ``eps`` ``median``), so ``method.sigma=200`` composes as
    the int 200 where the domain's default is the float 200.0: the same run, which must have
    one fingerprint (Table I's sigma 200 is Fig. 3's SHIV run). Only the nodes of
    :data:`CONSTRUCTOR_NODES` and only their float parameters
    (:func:`shiv.app.signatures.float_parameters`) are touched: elsewhere an int and a float
    may mean different things (a scikit-learn estimator's ``max_features=1`` is one feature,
    ``1.0`` all of them)."""
    from shiv.app.signatures import float_parameters

    for path in CONSTRUCTOR_NODES:
        node: Any = resolved
        for key in path:
            node = node.get(key) if isinstance(node, dict) else None
        if not (isinstance(node, dict) and isinstance(node.get("_target_"), str)):
            continue
        for key in float_parameters(node["_target_"]) & node.keys():
            if type(node[key]) is int:
                node[key] = float(node[key])
    return resolved


def config_fingerprint(cfg: DictConfig) -> str:
    """A short stable hash of the result-relevant resolved config and of the code (Hydra's
    own ``hydra`` node, present while Hydra resolves the run directory, left out), numbers
    in their normal form (:func:`normal_numbers`: ``method.sigma=200`` is the domain's
    200.0)."""
    keys = [k for k in cfg if k not in BOOKKEEPING and k != "hydra"]
    resolved = OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)
    config = normal_numbers(resolved)
    text = json.dumps({"config": config, "code": code_fingerprint()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_id(*, _root_: DictConfig) -> str:
    """The first 8 characters of the whole config's fingerprint: a run directory named with
    it (``hydra.run.dir``) is the same for the same command, so that command resumes an
    interrupted run, and differs for another config or code version."""
    return config_fingerprint(_root_)[:8]


def register_run_id_resolver() -> None:
    """Make ``${shiv_run_id:}`` available to configs (idempotent)."""
    if not OmegaConf.has_resolver(RUN_ID_RESOLVER):
        OmegaConf.register_new_resolver(RUN_ID_RESOLVER, run_id, use_cache=False)


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_manifest(out_dir: str | Path, fingerprint: str, rows: int, ended_by: str) -> Path:
    """Declare the run in ``out_dir`` finished: call it after everything else is written."""
    if ended_by not in ENDINGS:
        raise ValueError(f"ended_by={ended_by!r} is not one of {ENDINGS}")
    out = Path(out_dir)
    manifest = {
        "config_hash": fingerprint,
        "results": RESULTS_FILE,
        "rows": int(rows),
        "sha256": file_digest(out / RESULTS_FILE),
        "ended_by": ended_by,
    }
    return write_text_atomic(json.dumps(manifest, indent=1) + "\n", out / MANIFEST_FILE)


def read_manifest(out_dir: str | Path) -> dict | None:
    """The manifest of ``out_dir`` if it is readable JSON with the expected keys, else None."""
    try:
        manifest = json.loads((Path(out_dir) / MANIFEST_FILE).read_text())
    except (OSError, ValueError):
        return None
    keys = {"config_hash", "rows", "sha256", "ended_by"}
    return manifest if isinstance(manifest, dict) and keys <= set(manifest) else None


def why_unfinished(out_dir: str | Path, fingerprint: str | None = None) -> str | None:
    """None if ``out_dir`` holds a finished, intact run (of ``fingerprint`` if given), else
    the reason it does not, in a few words."""
    out = Path(out_dir)
    path = out / RESULTS_FILE
    if not path.is_file():
        return f"no {RESULTS_FILE}"
    manifest = read_manifest(out)
    if manifest is None:
        return f"no readable {MANIFEST_FILE} (the run did not finish)"
    if fingerprint is not None and manifest["config_hash"] != fingerprint:
        return "another config or code version"
    if file_digest(path) != manifest["sha256"]:
        return f"{RESULTS_FILE} differs from the one the manifest recorded (truncated or changed)"
    return None


def finished_results(out_dir: str | Path, fingerprint: str) -> pd.DataFrame | None:
    """The results already in ``out_dir`` if they are a finished, intact run of
    ``fingerprint``; otherwise None, after logging why a results file there is not reused."""
    import pandas as pd

    out = Path(out_dir)
    reason = why_unfinished(out, fingerprint)
    if reason is None:
        try:
            frame = read_results(out / RESULTS_FILE)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError):
            reason = f"{RESULTS_FILE} is unreadable"
        else:
            rows = read_manifest(out)["rows"]
            if len(frame) == rows and "config_hash" in frame:
                return frame
            reason = f"{RESULTS_FILE} has {len(frame)} rows, the manifest {rows}"
    if (out / RESULTS_FILE).exists():
        log.info("%s: recomputing the run: %s", out, reason)
    return None


def read_results(path: Path) -> pd.DataFrame:
    """A results.csv with the very floats that were written (:func:`exact_floats`)."""
    import pandas as pd

    return pd.read_csv(path, **exact_floats())


def mark_reused(out_dir: str | Path, fingerprint: str) -> None:
    """Record that the finished run in ``out_dir`` was reused (see ``REUSED_FILE``)."""
    (Path(out_dir) / REUSED_FILE).write_text(fingerprint + "\n")
