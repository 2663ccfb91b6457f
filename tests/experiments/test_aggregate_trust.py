"""Aggregation trusts only whole runs: manifests, stop-rule padding, clear errors."""

from __future__ import annotations

import pandas as pd
import pytest

from shiv.app.run_identity import write_manifest
from shiv.experiments.io import UnfinishedRunError, load_results
from shiv.experiments.measures import can_normalise, pad_runs
from shiv.experiments.pipeline.cli import main as aggregate_main


def write_run(directory, method, seed, costs, ended_by="iterations"):
    rows = [
        {
            "domain": "needle",
            "method": method,
            "policy": "kernel_ridge",
            "seed": seed,
            "scale": "quick",
            "iteration": k,
            "states_labeled": 10 * k,
            "cost": c,
            "supervisor_cost": 1.0,
            "query_rate": 0.5,
        }
        for k, c in enumerate(costs)
    ]
    directory.mkdir(parents=True)
    pd.DataFrame(rows).to_csv(directory / "results.csv", index=False)
    write_manifest(directory, "x", len(rows), ended_by)


@pytest.fixture
def sweep(tmp_path):
    for method in ("dagger", "shiv"):
        for seed in range(3):
            write_run(tmp_path / method / f"seed{seed}", method, seed, [10, 6, 3, 2 + 0.1 * seed])
    return tmp_path


def test_whole_runs_load_with_why_they_ended(sweep):
    frame = load_results(sweep)
    assert len(frame) == 24 and set(frame["ended_by"]) == {"iterations"}


@pytest.mark.parametrize("damage", ["truncate", "garbage", "no_manifest"])
def test_a_damaged_run_is_an_error_naming_the_file_or_skipped_on_request(sweep, damage):
    csv = sweep / "shiv" / "seed1" / "results.csv"
    if damage == "truncate":
        csv.write_text("".join(csv.read_text().splitlines(keepends=True)[:3]))
    elif damage == "garbage":
        csv.write_bytes(b"\x00\xff" * 50)
    else:
        (csv.parent / "manifest.json").unlink()
    with pytest.raises(UnfinishedRunError, match=str(csv)):
        load_results(sweep)
    with pytest.warns(UserWarning, match="skipping"):
        frame = load_results(sweep, skip_unfinished=True)
    assert frame.attrs["skipped_runs"] == [str(csv)]
    assert frame.groupby("method")["seed"].nunique().to_dict() == {"dagger": 3, "shiv": 2}


def test_only_runs_the_stop_rule_ended_are_padded(tmp_path):
    write_run(tmp_path / "a", "shiv", 0, [5, 3, 2, 1])
    write_run(tmp_path / "b", "shiv", 1, [5, 0], ended_by="stop_cost")
    padded = pad_runs(load_results(tmp_path))
    assert padded.groupby("seed")["iteration"].max().to_dict() == {0: 3, 1: 3}
    write_run(tmp_path / "c", "shiv", 2, [5, 3])  # short, but not by the stop rule
    with pytest.raises(ValueError, match="did not stop by the stop rule"):
        pad_runs(load_results(tmp_path))


def test_too_small_a_span_is_not_normalised():
    assert can_normalise(10.0, 1.0)
    assert not can_normalise(1.370, 1.356)
    assert not can_normalise(1.0, 1.2)


def test_shiv_aggregate_gives_one_line_for_bad_directories(sweep, tmp_path, capsys):
    (sweep / "shiv" / "seed0" / "manifest.json").unlink()
    assert aggregate_main(["fig5_needle", str(sweep)]) == 2
    assert "not a finished run" in capsys.readouterr().err
    assert aggregate_main(["fig5_needle", str(sweep), "--skip-unfinished"]) == 0
    assert (sweep / "fig5_needle.png").is_file()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("hello")
    assert aggregate_main(["fig5_needle", str(foreign)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no results.csv" in err


def test_no_verdict_against_the_paper_below_paper_scale():
    from shiv.experiments.report.wording import verdict

    row = {"quantity": "needle_query_reduction", "unit": "fraction", "paper": 67.0, "ours": 60.0}
    quick = pd.Series({**row, "ci_low": 50.0, "ci_high": 70.0, "scale": "quick"})
    paper = pd.Series({**row, "ci_low": 50.0, "ci_high": 70.0, "scale": "paper"})
    assert verdict(quick) == "not comparable at quick scale"
    assert verdict(paper) == "paper within our 95 % interval"


def test_cost_against_a_persons_seconds_is_drawn_when_a_person_labelled(tmp_path):
    from shiv.experiments.artifacts import aggregate

    for method in ("dagger", "shiv"):
        for seed in range(2):
            write_run(tmp_path / method / f"seed{seed}", method, seed, [10, 6, 3, 2])
            csv = tmp_path / method / f"seed{seed}" / "results.csv"
            frame = pd.read_csv(csv)
            frame["time_labelling_cum_s"] = [0.0, 30.0, 55.0, 70.0]
            frame.to_csv(csv, index=False)
            write_manifest(csv.parent, "x", len(frame), "iterations")
    aggregate("fig5_needle", tmp_path, tmp_path / "out")
    curves = pd.read_csv(tmp_path / "out" / "fig5_needle.csv")
    assert curves["supervisor_seconds_mean"].max() == 70.0
    assert (tmp_path / "out" / "fig5_needle_vs_supervisor_seconds.png").is_file()


def test_report_warns_when_the_headline_lies_outside_its_interval(tmp_path):
    from shiv.experiments.artifacts.learning_curve import reduction_sentence

    csv = tmp_path / "fig5_needle_reduction.csv"
    pd.DataFrame(
        [
            {
                "kind": "headline",
                "threshold": 0.89,
                "labels_shiv": 1327.0,
                "labels_dagger": 1546.0,
                "reduction": 0.142,
                "ci_low": 0.196,
                "ci_high": 0.622,
                "boot_defined": 0.884,
            },
        ]
    ).to_csv(csv, index=False)
    row = pd.Series(
        {
            "quantity": "needle_query_reduction",
            "unit": "fraction",
            "paper": 67.0,
            "ours": 14.2,
            "ci_low": 19.6,
            "ci_high": 62.2,
            "scale": "paper",
        }
    )
    text = reduction_sentence(row, csv, None)
    assert "outside its interval" in text and "88 %" in text
    inside = row.copy()
    inside["ci_low"] = 10.0
    assert "outside its interval" not in reduction_sentence(inside, csv, None)
