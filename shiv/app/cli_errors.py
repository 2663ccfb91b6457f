"""One line for each error a user's command line or folders cause, instead of a traceback.

``shiv-run`` refuses a bad config before any work with one line naming the key, the value
and what is allowed, and exit status :data:`CONFIG_ERROR` whoever found the problem: our
:func:`shiv.app.config.validate` (a :class:`shiv.app.config.ConfigError`), or Hydra while
composing the config (a mistyped key, an unknown option, a value of the wrong type, an
override it cannot parse). Hydra's own text for a mistyped key advises ``+key=value``,
which would only add the typo; :func:`explain` lists the keys that exist instead. A run
folder that cannot be made or written gets one line naming the folder and the reason (a
permission, a file in its path, a read-only or special file system such as ``/proc``), with
the same status.
"""

from __future__ import annotations

import difflib
import errno
import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from hydra.errors import (
    HydraException,
    MissingConfigException,
    OverrideParseException,
)
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import (
    ConfigAttributeError,
    ConfigKeyError,
    OmegaConfBaseException,
    ValidationError,
)

from shiv.app.config import ConfigError
from shiv.app.leftovers import output_folders

#: The exit status of every refused config, whoever refused it (ours or Hydra's).
CONFIG_ERROR = 2

#: ``errno`` values that mean "this folder cannot be written" (read-only, no permission).
UNWRITABLE = (errno.EACCES, errno.EPERM, errno.EROFS)

#: What to do about a folder that cannot be written.
_WRITE_HINT = "choose a writable folder with hydra.run.dir=DIR (hydra.sweep.dir=DIR with -m)"


def _causes(err: BaseException) -> Iterator[BaseException]:
    """``err`` and the exceptions it was raised from or during, outermost first."""
    seen: set[int] = set()
    current: BaseException | None = err
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        yield current
        current = current.__cause__ or current.__context__


def _first_line(text: str) -> str:
    return next((line.strip() for line in str(text).splitlines() if line.strip()), "")


def _nearest_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return path


def unwritable_folder(err: BaseException) -> str | None:
    """One line naming the folder ``err`` (or what it was raised from) could not write, or
    the output folder it could not make (:func:`unmakeable_folder`)."""
    for cause in _causes(err):
        if isinstance(cause, OSError) and cause.errno in UNWRITABLE and cause.filename:
            target = Path(str(cause.filename))
            folder = _nearest_existing(target.absolute())
            reason = cause.strerror or "not writable"
            return f"cannot write to the folder {folder} ({reason}: {target}); {_WRITE_HINT}"
        if isinstance(cause, OSError) and (line := unmakeable_folder(cause)) is not None:
            return line
    return None


#: File systems of the kernel's own files, where no results folder can be made.
SPECIAL_FILE_SYSTEMS = ("proc", "sysfs", "devtmpfs", "devpts", "cgroup", "cgroup2", "debugfs")


def _file_system_type(path: Path) -> str | None:
    """The type of the file system ``path`` is on (from /proc/self/mounts; None elsewhere)."""
    try:
        mounts = Path("/proc/self/mounts").read_text().splitlines()
    except OSError:
        return None
    best, kind = -1, None
    for line in mounts:
        fields = line.split()
        if len(fields) < 3:
            continue
        point = Path(fields[1].replace("\\040", " "))
        if (point == path or point in path.parents) and len(point.parts) > best:
            best, kind = len(point.parts), fields[2]
    return kind


def _is_on_path_of(path: Path, folders: list[Path]) -> bool:
    """Whether ``path`` is one of ``folders``, a folder above one, or a file inside one."""
    return any(path == f or path in f.parents or f in path.parents for f in folders)


def _why_not_made(err: OSError, path: Path) -> str | None:
    """Why the folder ``path`` could not be made, from ``err``'s errno (None: not a folder
    problem we can name)."""
    code = err.errno
    existing = _nearest_existing(path.parent)
    if code == errno.ENOTDIR:
        blocker = next((p for p in (path, *path.parents) if p.exists() and not p.is_dir()), None)
        return f"{blocker or existing} is a file, not a folder"
    if code == errno.EEXIST:
        return f"{path} exists and is not a folder"
    if code == errno.ENOENT and existing == path.parent:
        kind = _file_system_type(existing)
        if kind in SPECIAL_FILE_SYSTEMS:
            return f"{existing} is on the kernel's {kind} file system, where no folder can be made"
        return f"{existing} does not let a folder be made in it"
    reasons = {
        errno.ENOSPC: "no space is left on the device",
        errno.EDQUOT: "the disk quota is exceeded",
        errno.ENAMETOOLONG: "a name in the path is too long",
        errno.ELOOP: "the path has a loop of symbolic links",
    }
    return reasons.get(code)


def unmakeable_folder(err: OSError) -> str | None:
    """One line naming the output folder ``err`` could not make and why (a file in its path,
    a special file system such as /proc, a full disk); None if ``err`` is about another
    file (a bug's, not the user's choice of folder)."""
    if not err.filename or err.errno in UNWRITABLE:
        return None
    path = Path(str(err.filename)).absolute()
    if not _is_on_path_of(path, output_folders):
        return None
    making = next((f for f in output_folders if f == path or path in f.parents), None)
    reason = _why_not_made(err, path)
    if reason is None:
        return None
    if making is None:  # a file inside an output folder (e.g. the disk filled up)
        inside = next(f for f in output_folders if f in path.parents)
        return f"cannot write to the folder {inside}: {reason} ({err.strerror}: {path})"
    return f"cannot make the folder {making}: {reason} ({err.strerror}); {_WRITE_HINT}"


def _key_list(keys: Any) -> str:
    return ", ".join(sorted(str(k) for k in keys if not str(k).startswith("_")))


def _group_label(path: str, parent: Any) -> str:
    """``method (shiv)``, ``domain.env (needle)``: the node and the option that filled it."""
    if not path:
        return "the config"
    try:
        root = parent._get_root()
        name = root[path.split(".")[0]].get("name")
    except Exception:  # a node without a name: the path alone says where
        name = None
    return f"{path} ({name})" if isinstance(name, str) else path


def _constructor_only_keys(parent: Any) -> tuple[str, set[str]]:
    """The class a free-form ``_target_`` node builds (``domain.env``, ``policy.estimator``)
    and its parameters the node does not set; nothing for a node with a schema, whose keys
    are all there is."""
    if not isinstance(parent, DictConfig) or OmegaConf.get_type(parent) is not dict:
        return "", set()
    target = parent.get("_target_")
    if not isinstance(target, str):
        return "", set()
    from shiv.app.config import constructor_keys

    keys = constructor_keys(target) or set()
    return target.rsplit(".", 1)[-1], keys - set(parent) - {"trial_seed"}


def unknown_key(err: HydraException, cause: OmegaConfBaseException) -> str | None:
    """The line for an override of a key the config does not have (``method.sigm=4``)."""
    full_key = str(getattr(cause, "full_key", "") or "")
    parent = getattr(cause, "parent_node", None)
    if not full_key or not isinstance(parent, DictConfig):
        return None
    path, _, key = full_key.rpartition(".")
    label = _group_label(path, parent)
    keys = [k for k in parent if not (path == "" and k == "hydra")]
    cls, settable = _constructor_only_keys(parent)
    appended = re.search(r"use \+(\S.*)$", str(err))
    given = appended.group(1) if appended else f"{full_key}=VALUE"
    if key in settable:
        return (
            f"{full_key} is not set in {label}, but {cls} takes it: add it with +{given} "
            f"(its keys are {_key_list(keys)})"
        )
    guess = did_you_mean(key, [*map(str, keys), *settable], path)
    line = f"{full_key} is not a key of {label}{guess}; its keys are {_key_list(keys)}"
    if settable:
        line += f" ({cls} also takes {_key_list(settable)}: add one with +{path}.KEY=VALUE)"
    return line


def did_you_mean(word: str, candidates: Iterable[str], prefix: str = "") -> str:
    """`` (did you mean method?)`` for the candidate closest to a misspelt ``word`` (none
    close enough: ""); ``prefix`` is the dotted path the candidate is shown under."""
    names = sorted({c for c in candidates if c and not c.startswith("_")})
    close = difflib.get_close_matches(word, names, n=1, cutoff=0.6)
    if not close:
        return ""
    shown = f"{prefix}.{close[0]}" if prefix else close[0]
    return f" (did you mean {shown}?)"


def explain_hydra(err: HydraException) -> str:
    """One line for an error Hydra raised while composing or launching the config."""
    if isinstance(err, MissingConfigException) and "/" in (err.missing_cfg_file or ""):
        group, _, option = err.missing_cfg_file.rpartition("/")
        if err.options:
            guess = did_you_mean(option, err.options)
            return (
                f"{group}={option} is not an option of {group}{guess}; its options are "
                f"{', '.join(err.options)}"
            )
    if isinstance(err, OverrideParseException):
        return f"cannot read the override {err.override!r}: {_first_line(err.message)}"
    cause = err.__cause__
    missing_key = isinstance(cause, (ConfigAttributeError, ConfigKeyError)) and not isinstance(
        cause, ValidationError
    )
    if missing_key and (line := unknown_key(err, cause)) is not None:
        return line
    head = _first_line(str(err)).rstrip(".")
    if isinstance(cause, OmegaConfBaseException):
        merging = re.fullmatch(r"Error merging override (.+)", head)
        head = f"{merging.group(1)} is not allowed" if merging else head
        return f"{head}: {_first_line(getattr(cause, 'msg', str(cause)))}"
    if cause is not None and _first_line(str(cause)):
        return f"{head}: {_first_line(str(cause))}"
    return head


def explain(err: BaseException) -> str | None:
    """The one line ``shiv-run`` prints for ``err`` if it is a user's config or folder
    problem (exit :data:`CONFIG_ERROR`); None for anything else (a bug: keep its traceback)."""
    if isinstance(err, ConfigError):
        return f"invalid config: {err}"
    if (line := unwritable_folder(err)) is not None:
        return line
    if isinstance(err, HydraException):
        return f"invalid config: {explain_hydra(err)}"
    if isinstance(err, OmegaConfBaseException):
        return f"invalid config: {_first_line(getattr(err, 'msg', str(err)))}"
    return None
