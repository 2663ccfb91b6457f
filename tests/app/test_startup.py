"""``shiv-run --help``, ``--cfg job`` and a mistyped override answer without loading the
science stack (issue 38: 3.8-9.7 s for --help, 2.7 s of it ``import shiv``): the config
schemas come from cached constructor signatures that must say exactly what the classes say,
and ``--help`` prints Hydra's own text without listing every config group first."""

from __future__ import annotations

import dataclasses
import inspect
import json
import os
import subprocess
import sys
import typing

import pytest
from hydra.utils import get_class
from omegaconf import OmegaConf

from shiv.app import config, signatures

#: Libraries no command that only reads the config needs.
HEAVY = ("sklearn", "scipy", "pandas", "matplotlib", "gymnasium", "cv2", "pymunk", "tqdm")


def _targets() -> list[str]:
    method_dir = config.resources.files("shiv.conf") / "method"
    methods = sorted(
        {
            content["_target_"]
            for path in method_dir.iterdir()
            if (content := config.read_yaml_mapping(path)) and "_target_" in content
        }
    )
    library = ["shiv.kernels.KernelEngine", "shiv.learner.OnlineLearner", "shiv.selectors.SHIV"]
    return [*library, *methods, *config.DOMAIN_TARGETS.values()]


def _round_trip(target: str) -> type:
    """The stand-in of ``target`` as a fresh process would build it from the cache file."""
    entry = json.loads(json.dumps(signatures.describe(get_class(target))))
    return signatures._stub(target, entry)


def _parameters(signature: inspect.Signature) -> list[tuple]:
    return [(p.name, p.kind, p.default) for p in signature.parameters.values()]


def _schema_hints(func) -> dict:
    try:
        hints = typing.get_type_hints(func)
    except (NameError, TypeError):
        return {"<failed>": True}
    return {k: config._schema_type(v) for k, v in hints.items()}


@pytest.mark.parametrize("target", _targets())
def test_a_stand_in_says_what_its_class_says(target):
    real, stub = get_class(target), _round_trip(target)
    assert (stub.__name__, stub.__doc__) == (real.__name__, real.__doc__)
    assert _parameters(inspect.signature(stub)) == _parameters(inspect.signature(real))
    assert _parameters(inspect.signature(stub.__init__)) == _parameters(
        inspect.signature(real.__init__)
    )
    assert _schema_hints(stub.__init__) == _schema_hints(real.__init__)


def _fields(schema: type) -> list[tuple]:
    rows = []
    for f in dataclasses.fields(schema):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        rows.append((f.name, str(f.type), repr(default)))
    return rows


def test_every_schema_is_the_same_from_the_stand_ins(monkeypatch):
    live = {n: _fields(s) for n, s in config.METHOD_SCHEMAS.items()}
    envs = {n: _fields(config.env_schema(t)) for n, t in config.DOMAIN_TARGETS.items()}
    monkeypatch.setattr(config, "class_stub", _round_trip)
    method_dir = config.resources.files("shiv.conf") / "method"
    assert {n: _fields(s) for n, s in config.method_schemas(method_dir).items()} == live
    assert {n: _fields(config.env_schema(t)) for n, t in config.DOMAIN_TARGETS.items()} == envs
    docs = {n: s.__doc__ for n, s in config.method_schemas(method_dir).items()}
    assert docs == {n: s.__doc__ for n, s in config.METHOD_SCHEMAS.items()}


def test_a_stand_in_builds_the_real_class():
    from shiv.selectors import SHIV

    stub = _round_trip("shiv.selectors.SHIV")
    built = stub(sigma=2.0, sigma_r=1.0)
    assert type(built) is SHIV and (built.sigma, built.sigma_r) == (2.0, 1.0)
    assert config.default_of(stub, "nu") == config.default_of(SHIV, "nu") == 0.1


def test_values_the_cache_cannot_hold_leave_the_class_to_be_imported():
    import numpy as np

    class Odd:
        def __init__(self, weights=np.ones(2)) -> None:  # noqa: B008
            self.weights = weights

    with pytest.raises(signatures._Unrepresentable):
        signatures.describe(Odd)


def _python(code: str, cache_home, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "XDG_CACHE_HOME": str(cache_home)}
    env.pop("HYDRA_FULL_ERROR", None)
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, timeout=300
    )


PROBE = """
import sys
from shiv.app.main import main
sys.argv = ["shiv-run", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
loaded = [m for m in {heavy!r} if m in sys.modules]
print("HEAVY", ",".join(loaded), file=sys.stderr)
"""


@pytest.fixture(scope="module")
def warm_cache(tmp_path_factory):
    """A signature cache of its own, filled by one cold ``--cfg job`` (whose output the warm
    runs must repeat)."""
    home = tmp_path_factory.mktemp("cache")
    cold = _python(PROBE.format(heavy=HEAVY), home, "--cfg", "job", "domain=driving")
    assert cold.returncode == 0, cold.stderr
    assert list((home / "shiv").glob("signatures-*.json"))
    return home, cold.stdout


@pytest.mark.parametrize(
    "args", [["--help"], ["--cfg", "job", "domain=driving"], ["metod=shiv"], ["method.sigm=4"]]
)
def test_reading_the_config_loads_no_science_library(warm_cache, args):
    home, cold_cfg = warm_cache
    warm = _python(PROBE.format(heavy=HEAVY), home, *args)
    heavy = warm.stderr.strip().splitlines()[-1]
    assert heavy == "HEAVY", warm.stderr
    if args[0] == "--cfg":
        assert warm.stdout == cold_cfg  # the composed config is the same from the stand-ins
    elif args[0] == "--help":
        assert "== Config groups ==" in warm.stdout
    else:
        assert "is not a key" in warm.stderr


def test_the_cache_file_is_named_after_the_code():
    from shiv.app.run_identity import code_fingerprint

    path = signatures._cache_file()
    assert path is None or code_fingerprint()[:16] in path.name


def test_help_prints_hydras_own_text(compose_cfg, capsys):
    """The template names no $APP_CONFIG_GROUPS: the text without the listings is the text."""
    from hydra._internal.hydra import Hydra

    from shiv.app.main import skip_unused_group_listings

    cfg = compose_cfg([], hydra_cfg=True)
    help_cfg = cfg.hydra.help
    assert "CONFIG_GROUPS" not in help_cfg.template
    original = Hydra.get_help
    skip_unused_group_listings()
    try:
        hydra = Hydra.__new__(Hydra)
        hydra.format_config_groups = lambda predicate, compact=True: pytest.fail("listed")
        parser = __import__("hydra._internal.utils", fromlist=["x"]).get_args_parser()
        clean = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
        ours = Hydra.get_help(hydra, help_cfg, clean, parser, False)
        hydra.format_config_groups = lambda predicate, compact=True: "LISTED"
        theirs = original(hydra, help_cfg, clean, parser, False)
    finally:
        Hydra.get_help = original
    assert ours == theirs and "shiv-run: online learning from demonstration" in ours


def test_the_library_loads_its_names_on_first_use():
    code = (
        "import sys, shiv; assert 'sklearn' not in sys.modules; "
        "from shiv import SHIV, OnlineLearner; import shiv.selectors; "
        "assert SHIV is shiv.selectors.SHIV and 'SHIV' in dir(shiv)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        import shiv

        shiv.nothing  # noqa: B018
