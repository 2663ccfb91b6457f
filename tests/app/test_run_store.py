"""One run, one computation: a finished run of a fingerprint in one directory is adopted by
another directory that needs it (through the shared-work directory's index), never from a
damaged source, never with ``resume=false``, never for a person's run."""

from __future__ import annotations

import json
import logging

import pandas as pd
import pytest

from shiv.app.results import RESULTS_FILE
from shiv.app.run import run
from shiv.app.run_identity import (
    config_fingerprint,
    read_results,
    why_unfinished,
)
from shiv.app.run_store import ADOPTED_FILE, FinishedRuns, find_finished, finished_runs

QUICK = [
    "domain=needle",
    "method=shiv",
    "scale=quick",
    "iterations=2",
    "progress=false",
    "pictures=false",
]


def test_a_second_directory_adopts_the_finished_run_instead_of_computing_it(
    compose_cfg, tmp_path, caplog
):
    cache = f"cache_dir={tmp_path / 'cache'}"
    first = run(compose_cfg([*QUICK, "method.sigma=2", cache]), output_dir=tmp_path / "a")
    cfg = compose_cfg([*QUICK, cache])
    with caplog.at_level(logging.INFO):
        second = run(cfg, output_dir=tmp_path / "b")
    messages = [r.getMessage() for r in caplog.records]
    assert any("adopted, not recomputed" in m for m in messages)
    assert not any("run finished in" in m for m in messages)
    assert (tmp_path / "b" / RESULTS_FILE).read_bytes() == (
        tmp_path / "a" / RESULTS_FILE
    ).read_bytes()
    assert why_unfinished(tmp_path / "b", config_fingerprint(cfg)) is None
    note = json.loads((tmp_path / "b" / ADOPTED_FILE).read_text())
    assert note["source"] == str((tmp_path / "a").resolve())
    pd.testing.assert_frame_equal(second, read_results(tmp_path / "a" / RESULTS_FILE))
    assert len(first) == len(second)


def test_a_damaged_source_is_not_adopted_and_resume_false_never_adopts(compose_cfg, tmp_path):
    cache = f"cache_dir={tmp_path / 'cache'}"
    run(compose_cfg([*QUICK, cache]), output_dir=tmp_path / "a")
    csv = tmp_path / "a" / RESULTS_FILE
    csv.write_text(csv.read_text().replace("needle", "needle ", 1))
    run(compose_cfg([*QUICK, cache]), output_dir=tmp_path / "b")
    assert not (tmp_path / "b" / ADOPTED_FILE).exists()
    run(compose_cfg([*QUICK, cache, "resume=false"]), output_dir=tmp_path / "c")
    assert not (tmp_path / "c" / ADOPTED_FILE).exists()


def test_the_index_and_the_walk_find_a_finished_run_and_nothing_else(compose_cfg, tmp_path):
    cfg = compose_cfg(QUICK)
    run(cfg, output_dir=tmp_path / "runs" / "x")
    fp = config_fingerprint(cfg)
    assert find_finished(fp, [tmp_path / "runs"]) == tmp_path / "runs" / "x"
    assert find_finished(fp, [tmp_path / "runs"], besides=tmp_path / "runs" / "x") is None
    assert find_finished("0" * 16, [tmp_path / "runs"]) is None
    index = FinishedRuns(tmp_path / "cache")
    assert index.find(fp) is None
    index.record(fp, tmp_path / "runs" / "x")
    assert index.find(fp) == (tmp_path / "runs" / "x").resolve()
    assert index.find("0" * 16) is None
    (tmp_path / "runs" / "x" / "manifest.json").unlink()
    assert index.find(fp) is None


@pytest.mark.parametrize("who", ["supervisor=human", "demonstrator=human"])
def test_a_persons_run_has_no_index(compose_cfg, tmp_path, who):
    assert finished_runs(compose_cfg([*QUICK, f"cache_dir={tmp_path}"])) is not None
    assert finished_runs(compose_cfg([*QUICK, f"cache_dir={tmp_path}", who])) is None
