"""Config directories of your own: ``shiv-run --config-dir DIR domain=<yours>``.

A directory given with ``--config-dir DIR`` (``-cd DIR``) or ``hydra.searchpath=[file://DIR]``
may hold ``domain/<name>.yaml`` (your environment, the way ``conf/domain/*.yaml`` hold
ours) and ``method/<name>.yaml`` (a selector of your own). Before Hydra composes the config,
:func:`register_user_configs`

- puts ``DIR`` first on Python's import path (and on ``PYTHONPATH``, for the processes of a
  parallel sweep), so that ``_target_: my_env.MyEnv`` finds ``DIR/my_env.py``;
- registers the schema ``schema/env/<name>`` of each domain's environment class (its
  constructor's parameters with their defaults, as for the packaged domains), so a domain YAML
  can pull it in with ``- /schema/env/<name>@domain.env`` and a mistyped ``domain.env`` key
  fails when the config is composed;
- and the schema of each method YAML's selector (``schema/method/<name>``).

A chosen domain whose environment cannot be imported is one line naming the file, the class
and the import error (:func:`register_user_configs` returns it).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path


def _searchpath_dirs(value: str) -> list[str]:
    """The ``file://`` (or plain) entries of a ``hydra.searchpath=[...]`` override."""
    entries = [e.strip().strip("'\"") for e in value.strip().strip("[]").split(",")]
    dirs = []
    for entry in entries:
        if entry.startswith("file://"):
            dirs.append(entry.removeprefix("file://"))
        elif entry and "://" not in entry:
            dirs.append(entry)
    return dirs


def config_dirs(argv: Sequence[str]) -> list[Path]:
    """The existing config directories a command line adds to Hydra's search path."""
    found: list[str] = []
    args = list(argv)
    for i, arg in enumerate(args):
        if arg in ("--config-dir", "-cd") and i + 1 < len(args):
            found.append(args[i + 1])
        elif arg.startswith("--config-dir="):
            found.append(arg.partition("=")[2])
        elif arg.lstrip("+").startswith("hydra.searchpath="):
            found += _searchpath_dirs(arg.partition("=")[2])
    dirs = []
    for name in found:
        path = Path(name).expanduser().absolute()
        if path.is_dir() and path not in dirs:
            dirs.append(path)
    return dirs


def chosen_options(argv: Sequence[str], group: str) -> set[str]:
    """The options of ``group`` a command line chooses (``domain=a`` or ``domain=a,b``)."""
    chosen: set[str] = set()
    for arg in argv:
        key, sep, value = arg.lstrip("+").partition("=")
        if sep and key == group:
            chosen |= {v.strip() for v in value.split(",") if v.strip()}
    return chosen


def _on_import_path(folder: Path) -> None:
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    if str(folder) not in paths:
        os.environ["PYTHONPATH"] = os.pathsep.join([str(folder), *paths])


def register_user_configs(argv: Sequence[str]) -> str | None:
    """Register the schemas of the domains and methods in the command line's config
    directories; return one line naming what is wrong with a chosen one (None: nothing)."""
    dirs = config_dirs(argv)
    if not dirs:
        return None
    from hydra.core.config_store import ConfigStore

    from shiv.app import config

    for folder in dirs:
        _on_import_path(folder)
    method_dirs = [d / "method" for d in dirs if (d / "method").is_dir()]
    if method_dirs:
        try:
            config.register_configs(method_dirs=method_dirs)
        except config.ConfigError as err:
            return str(err)
        except (ImportError, AttributeError) as err:
            return f"a method of {', '.join(map(str, method_dirs))} cannot be imported: {err}"
    chosen = chosen_options(argv, "domain")
    store = ConfigStore.instance()
    for folder in (d / "domain" for d in dirs):
        if not folder.is_dir():
            continue
        try:
            targets = config.domain_targets(folder)
        except config.ConfigError as err:
            return f"{folder}: {err}"
        for name, target in targets.items():
            problem = import_problem(target)
            if problem is None:
                try:
                    store.store(group="schema/env", name=name, node=config.env_schema(target))
                    continue
                except Exception as err:  # a constructor the schema cannot read
                    problem = f"{type(err).__name__}: {_first_line(err)}"
            if name in chosen:
                return (
                    f"domain={name} ({folder / (name + '.yaml')}): domain.env._target_="
                    f"{target!r} cannot be imported ({problem}); put its module in "
                    f"{folder.parent} or install it"
                )
    return None


def _first_line(err: BaseException) -> str:
    return next((line for line in str(err).splitlines() if line.strip()), "")


def import_problem(target: str) -> str | None:
    """Why the class ``target`` names cannot be imported, in one line (None: it can)."""
    import importlib

    module, _, name = target.rpartition(".")
    try:
        found = getattr(importlib.import_module(module), name)
    except Exception as err:  # the import of a user's module may raise anything
        return f"{type(err).__name__}: {_first_line(err)}"
    return None if isinstance(found, type) else f"{target} is not a class"
    return None
