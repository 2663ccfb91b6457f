"""The constructor signatures the config schemas derive from, without importing the classes.

Every schema of ``shiv-run`` comes from a library class's constructor (a selector's for its
``method``, an environment's for ``domain.env``, the kernel engine's and the learner's for a
few defaults: :mod:`shiv.app.config`). Importing those classes loads scikit-learn, SciPy,
Gymnasium, OpenCV and pymunk, 2-3 s on this project's machine, which ``shiv-run --help``,
``--cfg job`` and a mistyped override would pay before saying anything. So the signatures
of shiv's own classes are kept in a cache file, keyed by a hash of every Python source file
of the installed package (:func:`shiv.app.code_identity.code_fingerprint`): any change to
the code gives another key, and the first command after it imports the classes and writes
the file again. :func:`class_stub` gives, for a cached class, a stand-in that answers
``inspect.signature``, ``typing.get_type_hints(cls.__init__)``, ``__name__`` and
``__doc__`` exactly as the class would, and builds the real class when called; anything it
cannot represent (a default that is no plain number, string, list or None; a class outside
the ``shiv`` package, such as a user's environment, whose source the key does not cover)
is simply imported, as before.

The file lives in ``$XDG_CACHE_HOME/shiv`` (default ``~/.cache/shiv``); a cache that cannot
be read or written is ignored.
"""

from __future__ import annotations

import collections.abc
import contextlib
import inspect
import json
import os
import sys
import types
import typing
from functools import cache
from pathlib import Path
from typing import Any

#: Keep at most this many cache files (one per code version; each a few tens of kB).
KEEP_FILES = 8


class _Unrepresentable(Exception):
    """A signature the cache cannot hold exactly: the class is imported instead."""


def cache_dir() -> Path | None:
    """Where the signature cache lives (None: no home to put it in)."""
    base = os.environ.get("XDG_CACHE_HOME")
    try:
        root = Path(base) if base else Path.home() / ".cache"
    except RuntimeError:
        return None
    return root / "shiv"


@cache
def _cache_file() -> Path | None:
    from shiv.app.code_identity import code_fingerprint

    folder = cache_dir()
    if folder is None:
        return None
    version = f"py{sys.version_info[0]}{sys.version_info[1]}"
    return folder / f"signatures-{version}-{code_fingerprint()[:16]}.json"


_entries: dict[str, Any] | None = None


def _load() -> dict[str, Any]:
    global _entries
    if _entries is None:
        _entries = {}
        path = _cache_file()
        if path is not None:
            try:
                content = json.loads(path.read_text())
            except (OSError, ValueError):
                content = None
            if isinstance(content, dict):
                _entries = content
    return _entries


def _store(target: str, entry: dict[str, Any]) -> None:
    entries = _load()
    entries[target] = entry
    path = _cache_file()
    if path is None:
        return
    try:
        from shiv.atomic import write_atomic

        text = json.dumps(entries, sort_keys=True)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, lambda handle: handle.write(text), durable=False)
        older = sorted(path.parent.glob("signatures-*.json"), key=lambda p: p.stat().st_mtime)
        for stale in older[:-KEEP_FILES]:
            stale.unlink(missing_ok=True)
    except Exception:  # noqa: BLE001 (a cache that cannot be written costs the next command
        pass  # the imports, never this one its run)


# -- types and values as JSON ------------------------------------------------------------

_PLAIN = {"int": int, "float": float, "str": str, "bool": bool}
_CONTAINERS = {"list": list, "tuple": tuple, "Sequence": collections.abc.Sequence}


def _encode_type(hint: Any) -> Any:
    """A type hint as JSON. Leaves other than plain types become ``Any``: the schemas turn
    every such hint into ``Any`` anyway (:func:`shiv.app.config._schema_type`), in a union
    or a list as on its own."""
    if hint is Any:
        return "Any"
    if hint is None or hint is type(None):
        return "None"
    for name, plain in _PLAIN.items():
        if hint is plain:
            return name
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        return ["Union", [_encode_type(a) for a in args]]
    for name, container in _CONTAINERS.items():
        if origin is container and args:
            return [name, ["..." if a is Ellipsis else _encode_type(a) for a in args]]
    return "Any"


def _decode_type(code: Any) -> Any:
    if code == "Any":
        return Any
    if code == "None":
        return type(None)
    if isinstance(code, str):
        return _PLAIN[code]
    name, args = code
    decoded = tuple(Ellipsis if a == "..." else _decode_type(a) for a in args)
    if name == "Union":
        return typing.Union[decoded]  # noqa: UP007 (a tuple of types, built at run time)
    container = _CONTAINERS[name]
    return container[decoded] if len(decoded) > 1 else container[decoded[0]]


def _encode_value(value: Any) -> Any:
    if value is inspect.Parameter.empty:
        return {"empty": True}
    if value is None or type(value) in (bool, int, float, str):
        return {"value": value}
    if type(value) in (list, tuple):
        return {"items": [_encode_value(v) for v in value], "kind": type(value).__name__}
    raise _Unrepresentable(repr(value))


def _decode_value(code: dict[str, Any]) -> Any:
    if code.get("empty"):
        return inspect.Parameter.empty
    if "items" in code:
        items = [_decode_value(v) for v in code["items"]]
        return tuple(items) if code["kind"] == "tuple" else items
    return code["value"]


def _encode_signature(signature: inspect.Signature) -> list[Any]:
    return [[p.name, int(p.kind), _encode_value(p.default)] for p in signature.parameters.values()]


def _decode_signature(code: list[Any]) -> inspect.Signature:
    return inspect.Signature(
        [
            inspect.Parameter(name, inspect._ParameterKind(kind), default=_decode_value(default))
            for name, kind, default in code
        ]
    )


def describe(cls: type) -> dict[str, Any]:
    """What the schemas read of ``cls``, as JSON: its name and docstring, the signatures of
    the class and of its ``__init__``, and the type hints of ``__init__`` (None where
    ``typing.get_type_hints`` fails). Raises :class:`_Unrepresentable` for a default that is
    no plain value."""
    try:
        hints: dict[str, Any] | None = typing.get_type_hints(cls.__init__)
    except (NameError, TypeError):
        hints = None
    return {
        "name": cls.__name__,
        "doc": cls.__doc__,
        "signature": _encode_signature(inspect.signature(cls)),
        "init_signature": _encode_signature(inspect.signature(cls.__init__)),
        "hints": None if hints is None else {k: _encode_type(v) for k, v in hints.items()},
    }


def _stub(target: str, entry: dict[str, Any]) -> type:
    """A stand-in for the class ``target`` names, from its cache ``entry``."""

    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:  # never runs: see __new__
        raise TypeError(f"{target} stand-in")

    __init__.__signature__ = _decode_signature(entry["init_signature"])  # type: ignore[attr-defined]
    hints = entry["hints"]
    # None: get_type_hints failed on the class itself; an unknown name makes it fail here too.
    __init__.__annotations__ = (
        {"self": "_NoSuchName_"}
        if hints is None
        else {k: _decode_type(v) for k, v in hints.items()}
    )

    def __new__(cls: type, *args: Any, **kwargs: Any) -> Any:
        from hydra.utils import get_class

        return get_class(target)(*args, **kwargs)

    namespace = {
        "__init__": __init__,
        "__new__": __new__,
        "__doc__": entry["doc"],
        "__signature__": _decode_signature(entry["signature"]),
        "__module__": target.rpartition(".")[0],
        "shiv_target": target,
    }
    return type(entry["name"], (), namespace)


def class_stub(target: str) -> type:
    """The class ``target`` (a dotted name) names, for deriving a config schema from its
    constructor: a cached stand-in when its signature is in the cache (building it builds
    the real class), else the class itself, imported (and its signature cached)."""
    if target.startswith("shiv.") and (entry := _load().get(target)) is not None:
        return _stub(target, entry)
    from hydra.utils import get_class

    cls = get_class(target)
    if target.startswith("shiv."):
        with contextlib.suppress(_Unrepresentable):
            _store(target, describe(cls))
    return cls


def _admits(hint: Any, kind: type) -> bool:
    """Whether a value of type ``kind`` fits the annotation ``hint`` (``Any``: it does)."""
    if hint is Any or hint is kind:
        return True
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return any(_admits(arg, kind) for arg in typing.get_args(hint))
    return False


@cache
def float_parameters(target: str) -> frozenset[str]:
    """The constructor parameters of the class ``target`` names that take a float but no int
    (e.g. SHIV's ``sigma: float`` and ``eps: float | str | None``): an int given for one of
    them stands for that float, as an OmegaConf float field would convert it. Empty where the
    class cannot be found or has no type hints (a scikit-learn estimator: there ``1`` and
    ``1.0`` may mean different things, e.g. ``max_features``)."""
    try:
        cls = class_stub(target)
        hints = typing.get_type_hints(cls.__init__)
    except Exception:  # noqa: BLE001 - an unknown class has no float parameters to speak of
        return frozenset()
    return frozenset(
        name
        for name, hint in hints.items()
        if name != "return" and hint is not Any and _admits(hint, float) and not _admits(hint, int)
    )


#: The library classes :mod:`shiv.app.config` takes defaults from (and builds in ``validate``).
KernelEngine = class_stub("shiv.kernels.KernelEngine")
OnlineLearner = class_stub("shiv.learner.OnlineLearner")
SHIV = class_stub("shiv.selectors.SHIV")
