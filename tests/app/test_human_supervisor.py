"""A person as the supervisor, without a person: a headless window and a scripted person who
presses keys through pygame's event queue, on whole quick-scale SHIV runs."""

from __future__ import annotations

import importlib.util
import json
import shutil

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra

from shiv.app.config import ConfigError, register_configs
from shiv.app.run import build_env, run
from shiv.app.run_identity import MANIFEST_FILE
from shiv.app.validation import validate
from shiv.human import availability_problem
from shiv.human.person import ScriptedPerson
from shiv.human.store import LABELS_FILE, LabelStore, StoreMismatch
from shiv.supervisor import collect_demonstrations

DRIVING = [
    "domain=driving",
    "method=shiv",
    "scale=quick",
    "progress=false",
    "pictures=false",
    "supervisor=human",
    "supervisor.replay_frames=3",
    "supervisor.replay_fps=500",
]
TIMING = ["wall_time_s", "time_"]


@pytest.fixture(autouse=True)
def headless(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")


def composed(overrides):
    register_configs()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
            return compose("config", overrides=list(overrides))
    finally:
        GlobalHydra.instance().clear()


def person(**kwargs) -> ScriptedPerson:
    return ScriptedPerson(None, reaction_s=0.002, think_s=0.003, **kwargs)


def without_timing(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=[c for c in frame if any(c.startswith(t) for t in TIMING)])


def online_labels(store: LabelStore, iteration: int) -> list:
    return [r.get("control") for r in store.effective(iteration)]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted driving SHIV run labelled by the scripted person with the keys."""
    import os

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    out = tmp_path_factory.mktemp("reference")
    who = person()
    results = run(composed(DRIVING), output_dir=out, person=who)
    return results, LabelStore(out), who, out


def test_the_labels_recorded_are_the_keys_pressed(reference):
    results, store, who, _ = reference
    online = results[results["n_queried"] > 0]
    assert len(online) == 2  # quick scale: two labelled iterations, then the evaluation
    for row in online.itertuples():
        k = row.iteration
        recorded = online_labels(store, k)
        pressed = [who.pressed[(k, pos)] for pos in range(row.n_queried)]
        assert recorded == pressed
        assert all(r["input"] == "keys" for r in store.effective(k))
        assert store.confirmed(k)
    assert results["states_labeled"].tolist() == [0, *np.cumsum(online["n_queried"]).tolist()]
    # only the flagged states were shown: one presentation per query
    assert who.shown == int(results["n_queried"].sum())


def test_a_person_answering_as_the_program_does_gives_the_same_run(reference, tmp_path):
    results, *_ = reference
    scripted = run(composed([*DRIVING[:5], "supervisor=scripted"]), output_dir=tmp_path)
    for column in ("cost", "states_labeled", "n_train", "train_error", "n_queried"):
        assert results[column].tolist() == scripted[column].tolist()
    # a program's labels cost nobody's time; its compute time is time_supervisor_s
    assert (scripted["time_labelling_s"] == 0).all()
    assert (scripted["time_labelling_cum_s"] == 0).all()
    assert (scripted["time_demonstration_s"] == 0).all()
    assert (scripted.loc[scripted["n_queried"] > 0, "time_supervisor_s"] > 0).all()


def test_the_seconds_spent_labelling_are_in_results(reference):
    results, store, who, _ = reference
    for row in results.itertuples():
        assert row.time_labelling_s == pytest.approx(store.seconds(row.iteration))
    before = np.concatenate([[0.0], np.cumsum(results["time_labelling_s"])[:-1]])
    np.testing.assert_allclose(results["time_labelling_cum_s"], before)
    # every second the person waited before pressing is counted
    assert results["time_labelling_s"].sum() >= sum(who.delays)
    assert results["time_labelling_s"].iloc[-1] == 0.0  # the last iteration is evaluated only
    assert (results["n_skipped"] == 0).all()
    assert results["supervisor.name"].iloc[0] == "human"


@pytest.mark.parametrize(
    ("quit_mode", "quit_after"), [("key", 20), ("close", 70), ("interrupt", 5)]
)
def test_a_quit_session_resumes_and_gives_the_uninterrupted_result(
    reference, tmp_path, quit_mode, quit_after
):
    results, ref_store, _, _ = reference
    cfg = composed(DRIVING)
    with pytest.raises(SystemExit, match="run the same command again"):
        run(cfg, output_dir=tmp_path, person=person(quit_after=quit_after, quit_mode=quit_mode))
    assert not (tmp_path / MANIFEST_FILE).exists()
    saved = LabelStore(tmp_path).records
    assert sum(r["kind"] == "label" for r in saved) == quit_after
    second = person()
    again = run(cfg, output_dir=tmp_path, person=second)
    total = int(results["n_queried"].sum())
    assert second.shown == total - quit_after  # nothing asked twice
    pd.testing.assert_frame_equal(without_timing(again), without_timing(results))
    store = LabelStore(tmp_path)
    for k in (0, 1):
        assert online_labels(store, k) == online_labels(ref_store, k)
    assert {r["session"] for r in store.records} == {1, 2}
    assert again["time_labelling_s"].iloc[0] == pytest.approx(store.seconds(0))


def test_labels_of_another_roll_out_are_refused(reference, tmp_path):
    *_, out = reference
    lines = (out / LABELS_FILE).read_text().splitlines()
    record = json.loads(lines[3])
    record["digest"] = "0" * 16
    lines[3] = json.dumps(record)
    (tmp_path / LABELS_FILE).write_text("\n".join(lines) + "\n")
    with pytest.raises(StoreMismatch, match="label 4 of iteration 0"):
        run(composed(DRIVING), output_dir=tmp_path, person=person())


def test_grasping_by_gamepad_with_undo_skip_and_a_human_demonstration(tmp_path):
    cfg = composed(
        [
            "domain=grasping",
            "method=shiv",
            "scale=quick",
            "seed=1",
            "iterations=1",
            "domain.stop_cost=null",  # its D0 policy may grasp at once: ask all the same
            "progress=false",
            "pictures=false",
            "supervisor=human",
            "demonstrator=human",
            "supervisor.replay_frames=2",
            "supervisor.replay_fps=500",
            "supervisor.demo_fps=2000",
        ]
    )
    who = person(device="gamepad", mistakes={(0, 3)}, skips={(0, 5)})
    results = run(cfg, output_dir=tmp_path, person=who)
    store = LabelStore(tmp_path)
    # D0: the person held the stick where the demonstrator would have: the same D0, but for
    # the close button, which a person presses or not where the demonstrator's close ramps
    # between 0 and 1 (the arm closes at >= 0.5 either way, so the roll-out is the same)
    env = build_env(cfg)
    _, U0 = collect_demonstrations(env, cfg.demo_episodes, cfg.demo_horizon, int(cfg.seed))
    demo = np.array(store.demo_controls(0))
    np.testing.assert_array_equal(demo[:, :2], U0[:, :2])
    np.testing.assert_array_equal(demo[:, 2], (U0[:, 2] >= 0.5).astype(float))
    assert results["time_demonstration_s"].iloc[0] == pytest.approx(store.demo_seconds())
    # the online labels: the mistake at position 3 undone, position 5 skipped
    standing = store.effective(0)
    n = int(results["n_queried"].iloc[0])
    assert len(standing) == n
    assert [r["kind"] for r in standing].count("skip") == 1 and standing[5]["kind"] == "skip"
    assert sum(r["kind"] == "undo" for r in store.records) == 1
    for pos, record in enumerate(standing):
        if record["kind"] == "label":
            np.testing.assert_array_equal(record["control"], who.pressed[(0, pos)])
            assert record["input"] == "gamepad"
    assert results["n_skipped"].iloc[0] == 1
    assert results["states_labeled"].iloc[1] == n - 1


def test_grasping_keys_step_the_velocity_and_toggle_close():
    import pygame

    from shiv.human.ui import GraspingUI, key

    ui = GraspingUI.__new__(GraspingUI)
    pending = {"v": [0.0, 0.0], "close": 0.0}
    for k in (pygame.K_LEFT, pygame.K_UP, pygame.K_UP, pygame.K_LEFT, pygame.K_RIGHT):
        assert ui.edit(key(k), pending) is None
    assert ui.edit(key(pygame.K_SPACE), pending) is None
    np.testing.assert_array_equal(ui.edit(key(pygame.K_RETURN), pending), [0.0, 1.0, 1.0])


def test_the_needle_keeps_its_scripted_supervisor():
    with pytest.raises(ConfigError, match="domain=needle keeps its scripted supervisor"):
        validate(composed(["domain=needle", "supervisor=human"]))
    with pytest.raises(ConfigError, match="demonstrator"):
        validate(composed(["domain=needle", "demonstrator=human"]))
    validate(composed(["domain=driving", "supervisor=human"]))


def test_without_a_display_one_line_says_how_to_run(shiv_run, monkeypatch):
    for name in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(name, raising=False)
    proc = shiv_run("domain=driving", "supervisor=human", "scale=quick")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "SDL_VIDEODRIVER=dummy" in lines[0] and "supervisor=scripted" in lines[0]


def test_without_the_extra_one_line_names_the_install_command(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "pygame" else real(name, *a)
    )
    assert "pip install -e '.[human]'" in availability_problem()
    with pytest.raises(ConfigError, match=r"pip install -e '\.\[human\]'"):
        validate(composed(["domain=grasping", "supervisor=human"]))


def test_the_same_command_resumes_in_the_same_directory(shiv_run, tmp_path):
    args = [
        "domain=driving",
        "scale=quick",
        "supervisor=human",
        "supervisor.person=scripted",
        "supervisor.person_delay_s=0.002",
        "supervisor.replay_fps=500",
        "supervisor.screenshot=window.png",
        "progress=false",
    ]
    first = shiv_run(*args)
    assert first.returncode == 0, first.stderr
    # the run directory is named by the overrides, less the scripted person's and progress
    name = "domain=driving,scale=quick,supervisor.replay_fps=500,supervisor=human"
    run_dir = tmp_path / "outputs" / "human" / name
    assert (run_dir / LABELS_FILE).is_file() and (run_dir / MANIFEST_FILE).is_file()
    assert (tmp_path / "window.png").stat().st_size > 10_000
    again = shiv_run(*reversed(args))
    assert again.returncode == 0
    assert "already holds a finished run" in again.stdout + again.stderr
    shutil.rmtree(run_dir)
