"""The README's "Use SHIV in your own loop" example runs, on a domain that is not one of ours."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_example_runs_on_the_example_domain(capsys, monkeypatch):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Use SHIV in your own loop", 1)[1].split("\n## ", 1)[0]
    (code,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    monkeypatch.chdir(ROOT / "examples")
    exec(compile(code, "README.md", "exec"), {"__name__": "readme_example"})
    out = capsys.readouterr().out
    labels = dict(re.findall(r"^(AskAlways|SHIV) labels: (\d+)", out, flags=re.M))
    assert set(labels) == {"AskAlways", "SHIV"}
    assert int(labels["SHIV"]) < int(labels["AskAlways"])
    assert out.count("round ") == 4
