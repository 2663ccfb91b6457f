"""The paper's reported numbers (``paper_values.yaml``), kept apart from anything we compute."""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Any

import yaml


@cache
def paper_values() -> dict[str, Any]:
    """The contents of ``paper_values.yaml``, shipped inside the package."""
    text = resources.files("shiv.experiments").joinpath("paper_values.yaml").read_text()
    return yaml.safe_load(text)
