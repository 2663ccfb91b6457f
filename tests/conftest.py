"""Shared fixtures: Hydra's compose API on the packaged configs, and the CLI as a subprocess."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from threadpoolctl import threadpool_limits

from shiv.app.config import register_configs

# One BLAS thread per process: the tests' matrices are small, and on a 2-core machine that
# other jobs share, two BLAS threads per process made the small-domain tests 2x slower
# (oversubscription). The subprocesses (shiv-run smoke runs) inherit the variables.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
threadpool_limits(1)

sys.path.insert(0, str(Path(__file__).parent))

# The labelling-window tests need the optional extra (pip install -e '.[human]').
collect_ignore = [] if importlib.util.find_spec("pygame") else ["app/test_human_supervisor.py"]
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))


@pytest.fixture
def compose_cfg():
    """compose(overrides) -> the composed config, as shiv-run would see it."""
    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):

        def _compose(overrides=(), hydra_cfg: bool = False):
            return compose("config", overrides=list(overrides), return_hydra_config=hydra_cfg)

        yield _compose
    GlobalHydra.instance().clear()


def shiv_run_command() -> list[str]:
    """The installed ``shiv-run`` beside this interpreter (or the module as a fallback)."""
    script = Path(sys.executable).parent / "shiv-run"
    return [str(script)] if script.exists() else [sys.executable, "-m", "shiv.app.main"]


@pytest.fixture
def shiv_run(tmp_path):
    """Run ``shiv-run`` with ``args`` in a scratch working directory; return the process."""

    def _run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
        env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
        env.pop("HYDRA_FULL_ERROR")
        return subprocess.run(
            [*shiv_run_command(), *args],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env,
        )

    return _run
