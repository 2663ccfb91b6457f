"""A run's files: trusted only when whole (manifest), results before pictures, clean temps."""

from __future__ import annotations

import json
import logging
import os
import stat

import pandas as pd
import pytest

from shiv.app.run import run
from shiv.app.run_identity import MANIFEST_FILE, why_unfinished
from shiv.atomic import write_csv_atomic

QUICK = ["domain=needle", "method=shiv", "scale=quick", "progress=false", "seed=1"]


@pytest.fixture
def finished(compose_cfg, tmp_path):
    cfg = compose_cfg(QUICK)
    out = tmp_path / "run"
    first = run(cfg, output_dir=out)
    return cfg, out, first


def test_a_finished_run_has_a_manifest_of_its_results(finished):
    _, out, first = finished
    manifest = json.loads((out / MANIFEST_FILE).read_text())
    assert manifest["rows"] == len(first) and manifest["ended_by"] == "iterations"
    assert manifest["config_hash"] == first["config_hash"].iloc[0]
    assert why_unfinished(out, manifest["config_hash"]) is None


@pytest.mark.parametrize("damage", ["two_rows", "mid_row", "garbage", "header_only", "manifest"])
def test_a_damaged_run_is_recomputed_and_the_log_says_why(finished, damage, caplog):
    cfg, out, first = finished
    csv = out / "results.csv"
    text = csv.read_text()
    lines = text.splitlines(keepends=True)
    if damage == "two_rows":
        csv.write_text("".join(lines[:3]))
    elif damage == "mid_row":
        csv.write_text(text[: len(text) - 40])
    elif damage == "garbage":
        csv.write_bytes(os.urandom(300))
    elif damage == "header_only":
        csv.write_text(lines[0])
    else:
        (out / MANIFEST_FILE).unlink()
    with caplog.at_level(logging.INFO):
        again = run(cfg, output_dir=out)
    assert "recomputing the run" in caplog.text
    pd.testing.assert_frame_equal(
        again.drop(columns=[c for c in again if c.startswith("time_") or c == "wall_time_s"]),
        first.drop(columns=[c for c in first if c.startswith("time_") or c == "wall_time_s"]),
    )
    assert why_unfinished(out, first["config_hash"].iloc[0]) is None


def test_an_intact_run_is_reused_and_its_missing_picture_redrawn(finished):
    cfg, out, first = finished
    before = (out / "results.csv").read_bytes()
    (out / "cost_vs_labels.png").unlink()
    run(cfg, output_dir=out)
    assert (out / "results.csv").read_bytes() == before  # timings too: not recomputed
    assert (out / "cost_vs_labels.png").is_file()


def test_a_picture_that_cannot_be_written_does_not_lose_the_run(compose_cfg, tmp_path, caplog):
    out = tmp_path / "run"
    (out / "cost_vs_labels.png").mkdir(parents=True)  # a directory in the way
    with caplog.at_level(logging.WARNING):
        results = run(compose_cfg(QUICK), output_dir=out)
    assert "could not be written" in caplog.text
    assert why_unfinished(out, results["config_hash"].iloc[0]) is None


def test_files_have_ordinary_permissions_and_no_temporary_is_left(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_csv_atomic(pd.DataFrame({"a": [1]}), tmp_path / "x.csv")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644

    class Unwritable:
        def to_csv(self, handle, index):
            handle.write("half")
            raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_csv_atomic(Unwritable(), tmp_path / "y.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv"]
