"""What a non-editable install gets: a built wheel ships every module and config of the
source tree, and a run gets the same identity from it as from the editable install.

The wheel is built once per session (``pip wheel``, about half a minute with its build
environment); the run-identity test installs it into a fresh virtual environment that
borrows this one's dependencies, so it needs no download, and is ``slow``.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
IGNORED = shutil.ignore_patterns("__pycache__", "*.pyc")


@pytest.fixture(scope="session")
def wheel(tmp_path_factory) -> Path:
    """shiv built as a wheel from this checkout."""
    out = tmp_path_factory.mktemp("wheel")
    # A copy of the project's files, so that the build leaves no build/ in the checkout.
    source = tmp_path_factory.mktemp("source")
    for name in ("pyproject.toml", "README.md", "shiv", "conf", "experiments"):
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy2
        copy(ROOT / name, source / name, **({"ignore": IGNORED} if copy is shutil.copytree else {}))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(source)],
        check=True,
        capture_output=True,
    )
    (found,) = out.glob("shiv-*.whl")
    return found


def source_files() -> set[str]:
    """Every file the wheel must hold, by its path inside the wheel: the package's modules,
    the reproduction layer's under ``shiv/experiments/``, the configs under ``shiv/conf/``."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    mapped = project["tool"]["setuptools"]["package-dir"]
    expected = set()
    for package, folder in mapped.items():
        inside = Path(*package.split("."))
        suffixes = (".py", ".yaml") if package == "shiv.conf" else (".py",)
        for path in (ROOT / folder).rglob("*"):
            relative = path.relative_to(ROOT / folder)
            if path.suffix in suffixes and "__pycache__" not in relative.parts:
                if package == "shiv" and relative.parts[0] in ("conf", "experiments"):
                    continue
                expected.add((inside / relative).as_posix())
    return expected


def test_the_wheel_ships_every_module_and_config(wheel):
    shipped = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted(source_files() - shipped)
    assert not missing, f"not in the wheel (add the package to pyproject.toml): {missing}"
    assert "shiv/conf/domain/needle.yaml" in shipped
    assert "shiv/experiments/pipeline/driver.py" in shipped


def test_configs_ship_inside_the_package():
    from importlib import resources

    conf = resources.files("shiv.conf")
    assert conf.joinpath("config.yaml").is_file()
    assert conf.joinpath("domain").joinpath("needle.yaml").is_file()


def run_hash(python: Path, workdir: Path) -> str:
    """The ``config_hash`` of ``shiv-run domain=needle scale=quick seed=5000`` run by the
    interpreter ``python`` (its environment's shiv)."""
    workdir.mkdir()
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    command = [
        str(python),
        "-m",
        "shiv.app.main",
        "domain=needle",
        "scale=quick",
        "seed=5000",
        "pictures=false",
        "progress=false",
        "hydra.run.dir=run",
    ]
    subprocess.run(command, cwd=workdir, env=env, check=True, capture_output=True, timeout=600)
    return json.loads((workdir / "run" / "manifest.json").read_text())["config_hash"]


@pytest.mark.slow
def test_a_wheel_install_gives_the_editable_installs_run_identity(wheel, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # This environment's dependencies, after the new one's own site-packages, where the wheel
    # goes; its editable shiv is a finder hook that a path added this way does not run.
    (Path(purelib) / "borrowed.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", purelib, wheel],
        check=True,
        capture_output=True,
    )
    where = subprocess.run(
        [str(python), "-c", "import shiv.experiments as e; print(e.__file__)"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert where.returncode == 0, where.stderr
    where = where.stdout
    assert where.startswith(purelib), f"the fresh environment imports shiv from {where}"
    assert run_hash(python, tmp_path / "wheel") == run_hash(Path(sys.executable), tmp_path / "ed")
