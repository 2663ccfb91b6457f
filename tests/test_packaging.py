"""The package list in pyproject.toml ships every subpackage, configs included."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_subpackage_is_listed():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    listed = set(project["tool"]["setuptools"]["packages"])
    found = {
        ".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "shiv").rglob("__init__.py")
    }
    assert found <= listed, f"add to pyproject.toml packages: {sorted(found - listed)}"
    assert {"shiv.conf", "shiv.experiments"} <= listed


def test_configs_ship_inside_the_package():
    from importlib import resources

    conf = resources.files("shiv.conf")
    assert conf.joinpath("config.yaml").is_file()
    assert conf.joinpath("domain").joinpath("needle.yaml").is_file()
