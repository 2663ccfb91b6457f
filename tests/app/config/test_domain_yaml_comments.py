"""The domain YAMLs' comments that list their environment's constructor defaults say what the
constructor does: each ``name value`` they give is checked against its signature."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest
import yaml
from hydra.utils import get_class

CONF = Path(__file__).resolve().parents[3] / "conf" / "domain"
#: The comment line that opens a list of the constructor's defaults.
OPENS = "Every other parameter is the constructor's default"
#: A listed default: ``#   name value`` (then ``, name value``... or its description).
ITEM = re.compile(r"^\s*#   (?=\S)(?P<items>.*)$")
PAIR = re.compile(r"([a-z_][a-z0-9_]*) (\S+?)(,\s*|\s|$)")


def listed_defaults(text: str) -> list[tuple[str, str]]:
    """Every ``(name, value)`` the comment block after :data:`OPENS` lists."""
    found, inside = [], False
    for line in text.splitlines():
        if OPENS in line:
            inside = True
            continue
        if not inside:
            continue
        if not line.lstrip().startswith("#"):
            break
        match = ITEM.match(line)
        if match is None:
            continue  # a description's continuation line
        rest = match["items"]
        while (pair := PAIR.match(rest)) is not None:
            found.append((pair[1], pair[2]))
            if not pair[3].startswith(","):
                break
            rest = rest[pair.end() :]
    return found


def test_a_listed_default_is_parsed_with_its_neighbours():
    text = (
        f"    # {OPENS} (X):\n"
        "    #   a 1.0, b true   a description\n"
        "    #                           that continues\n"
        "    #   c car_north ||c||: text\n"
        "  iterations: 6\n"
        "    #   d 3\n"
    )
    assert listed_defaults(text) == [("a", "1.0"), ("b", "true"), ("c", "car_north")]


@pytest.mark.parametrize("path", sorted(CONF.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_listed_default_is_the_constructors(path):
    text = path.read_text()
    listed = listed_defaults(text)
    if OPENS not in text:
        pytest.skip(f"{path.name} lists no constructor defaults")
    assert listed, f"{path.name}: no default found below '{OPENS}'"
    target = yaml.safe_load(text)["domain"]["env"]["_target_"]
    parameters = inspect.signature(get_class(target)).parameters
    for name, value in listed:
        assert name in parameters, f"{path.name}: {name} is no parameter of {target}"
        assert parameters[name].default == yaml.safe_load(value), (
            f"{path.name} says {name} defaults to {value}; "
            f"{target} says {parameters[name].default!r}"
        )
