"""``shiv-run`` as a user runs it: a subprocess at scale=quick, bad input, determinism."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

REQUIRED_COLUMNS = [
    "domain",
    "method",
    "policy",
    "seed",
    "iteration",
    "states_labeled",
    "d0_size",
    "cost",
    "supervisor_cost",
    "train_error",
    "query_rate",
    "feature_dim",
    "wall_time_s",
]
TIMING_PHASES = [
    "policy_fit",
    "rollout",
    "selector_fit",
    "selector_score",
    "supervisor",
    "audit",
    "eval",
]
TIMING_COLUMNS = ["wall_time_s", *(f"time_{phase}_s" for phase in TIMING_PHASES)]


def results_files(root: Path) -> list[Path]:
    return sorted(root.rglob("results.csv"))


def test_quick_needle_run_writes_results_and_png(shiv_run, tmp_path):
    proc = shiv_run("domain=needle", "method=shiv", "scale=quick", "hydra.run.dir=out")
    assert proc.returncode == 0, proc.stderr
    csv = tmp_path / "out" / "results.csv"
    frame = pd.read_csv(csv)
    assert set(REQUIRED_COLUMNS) <= set(frame.columns)
    assert list(frame["iteration"]) == list(range(len(frame)))
    assert frame["states_labeled"].is_monotonic_increasing
    assert (frame["domain"] == "needle").all() and (frame["method"] == "shiv").all()
    assert frame["method.sigma"].iloc[0] == 2.0
    assert list((tmp_path / "out").glob("*.png"))


def test_default_output_goes_under_outputs(shiv_run, tmp_path):
    proc = shiv_run("scale=quick", "method=dagger", "iterations=1")
    assert proc.returncode == 0, proc.stderr
    found = results_files(tmp_path / "outputs")
    assert len(found) == 1


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["domain=nope"], "domain"),
        (["domain=needle", "method=shiv", "method.sigma=-1"], "method.sigma"),
        (["domain=needle", "method=shiv", "method.nu=1.5"], "method.nu"),
        (["domain=needle", "method=shiv", "iterations=0"], "iterations"),
        (["domain=needle", "method=shiv", "seed=abc"], "seed"),
        (["domain=needle", "method=confidence"], "classifier"),
        (["domain=needle", "method=shiv", "method.sigma=inf"], "method.sigma=inf"),
        (["domain=needle", "method=shiv", "method.sigma_r=inf"], "method.sigma_r=inf"),
        (["domain=needle", "method=shiv", "method.eps=inf"], "method.eps=inf"),
        (["domain=needle", "domain.supervisor_episodes=0"], "domain.supervisor_episodes"),
        (["domain=needle", "method=shiv", "+method.foo=1"], "method.foo"),
        (["domain=driving", "+domain.env.colour=2"], "domain.env.colour"),
        (["domain=needle", "method=random"], "method.rate"),
    ],
)
def test_bad_input_fails_with_a_short_message_and_no_results(shiv_run, tmp_path, args, expected):
    proc = shiv_run(*args, "scale=quick")
    assert proc.returncode != 0
    message = proc.stderr + proc.stdout
    assert expected in message
    assert "Traceback" not in message
    assert len(message.splitlines()) <= 25
    assert results_files(tmp_path) == []
    assert not list(tmp_path.rglob(".hydra")), "a run directory was left behind"


@pytest.mark.parametrize(("text", "expected"), [("", "is empty"), ("a: [\n b: :\n", "line 2")])
def test_a_broken_config_file_is_named_in_one_line(shiv_run, text, expected):
    from importlib import resources

    path = Path(str(resources.files("shiv.conf").joinpath("method", "zz_broken.yaml")))
    path.write_text(text)
    try:
        proc = shiv_run("method=zz_broken", "scale=quick")
    finally:
        path.unlink()
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "zz_broken.yaml" in proc.stderr and expected in proc.stderr


def test_same_seed_gives_identical_results(shiv_run, tmp_path):
    for name in ("a", "b"):
        proc = shiv_run(
            "domain=needle", "method=shiv", "scale=quick", "seed=7", f"hydra.run.dir={name}"
        )
        assert proc.returncode == 0, proc.stderr
    a = pd.read_csv(tmp_path / "a" / "results.csv").drop(columns=TIMING_COLUMNS)
    b = pd.read_csv(tmp_path / "b" / "results.csv").drop(columns=TIMING_COLUMNS)
    pd.testing.assert_frame_equal(a, b)


def test_other_seed_gives_other_results(shiv_run, tmp_path):
    costs = []
    for seed in (1, 2):
        proc = shiv_run("scale=quick", f"seed={seed}", f"hydra.run.dir=s{seed}")
        assert proc.returncode == 0, proc.stderr
        costs.append(pd.read_csv(tmp_path / f"s{seed}" / "results.csv")["cost"].tolist())
    assert costs[0] != costs[1]


def test_finished_run_is_not_recomputed_but_a_changed_one_is(shiv_run, tmp_path):
    args = ("domain=needle", "method=shiv", "scale=quick", "hydra.run.dir=r")
    assert shiv_run(*args).returncode == 0
    first = pd.read_csv(tmp_path / "r" / "results.csv")
    assert shiv_run(*args).returncode == 0
    again = pd.read_csv(tmp_path / "r" / "results.csv")
    pd.testing.assert_frame_equal(first, again)  # timings too: the file was not rewritten
    assert shiv_run(*args, "method.sigma=3").returncode == 0
    changed = pd.read_csv(tmp_path / "r" / "results.csv")
    assert changed["config_hash"].iloc[0] != first["config_hash"].iloc[0]
    assert changed["method.sigma"].iloc[0] == 3.0


def test_help_describes_the_app_and_lists_the_user_facing_groups(shiv_run):
    proc = shiv_run("--help")
    assert proc.returncode == 0
    text = proc.stdout
    assert text.startswith("shiv-run: online learning from demonstration")
    assert "schema/" not in text
    conf = Path(__file__).resolve().parents[2] / "conf"
    for group in ("domain", "method", "policy", "scale", "sweep"):
        line = " ".join(
            part for part in text.split("== Config groups ==")[1].split("Examples:")[0].split("\n")
        )
        for option in sorted(p.stem for p in (conf / group).glob("*.yaml")):
            assert option in line, f"--help does not list {group}={option}"


def test_every_run_prints_its_directory(shiv_run, tmp_path):
    proc = shiv_run("domain=needle", "scale=quick", "progress=false", "hydra.run.dir=r")
    assert proc.returncode == 0
    assert f"results in {tmp_path / 'r'}" in proc.stdout + proc.stderr
    assert "iteration 1/3" in proc.stdout + proc.stderr
