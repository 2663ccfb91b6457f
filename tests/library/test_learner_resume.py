"""A learner checkpoint: an interrupted run continues to the results of an uninterrupted one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge
from sklearn.svm import LinearSVC

from shiv import SHIV, AskAlways, KernelEngine, OnlineLearner, RandomQuery, collect_demonstrations
from shiv.domains.driving import DrivingEnv
from shiv.domains.needle import NeedleEnv


class Interrupt(Exception):
    """Stands in for Ctrl-C between two iterations."""


def needle_shiv():
    env = NeedleEnv(trial_seed=5000, horizon=30, demo_horizon=30)
    selector = SHIV(sigma=2.0, sigma_r=1.0, eps="median", engine=KernelEngine(min_scale=0.005))
    return env, KernelRidge(kernel="rbf"), selector, (2, 30), 30, 4


def needle_random():
    env = NeedleEnv(trial_seed=5001, horizon=30, demo_horizon=30)
    return env, KernelRidge(kernel="rbf"), RandomQuery(rate=0.3, random_state=7), (2, 30), 30, 4


def driving_shiv():
    env = DrivingEnv(trial_seed=5000)
    engine = KernelEngine(feature_weights=env.feature_weights)
    selector = SHIV(sigma=200.0, sigma_r=200.0, engine=engine)
    return env, LinearSVC(C=0.01, random_state=3), selector, (1, 300), 80, 2


class ByDistance:
    """Scores a needle state by its tip's distance from the origin (ties impossible)."""

    def fit(self, X, U, policy):
        return self

    def score(self, X):
        return np.linalg.norm(np.asarray(X)[:, [3, 7, 11]], axis=1) - 2.5

    def is_risky(self, X):
        return self.score(X) > 0


def needle_budget_audit_eval():
    env = NeedleEnv(trial_seed=5002, horizon=30, demo_horizon=30)
    settings = {"budget": 0.2, "audit": True, "eval_episodes": 2, "eval_horizon": 10}
    return env, KernelRidge(kernel="rbf"), ByDistance(), (2, 30), 30, 4, settings


def learn(make, checkpoint=None, stop_after=None, seen=None, every_s=0.0):
    env, estimator, selector, demos, horizon, iterations, *settings = make()
    X0, U0 = collect_demonstrations(env, *demos, 5000)
    learner = OnlineLearner(
        env,
        estimator,
        selector,
        iterations=iterations,
        horizon=horizon,
        seed=5000,
        progress=False,
        **(settings[0] if settings else {}),
    )

    def on_iteration(result):
        if seen is not None:
            seen.append(result.iteration)
        if result.iteration == stop_after:
            raise Interrupt

    history = learner.learn(
        X0, U0, on_iteration=on_iteration, checkpoint=checkpoint, checkpoint_every_s=every_s
    )
    return history, learner, X0


def values(history):
    """Every value of the results but the clocks (which no two runs share)."""
    rows = []
    for h in history:
        row = dataclasses.asdict(dataclasses.replace(h, trajectory=None))
        del row["wall_time_s"], row["timings"]
        row["features"] = h.trajectory.features
        rows.append(row)
    return rows


@pytest.mark.parametrize(
    "make", [needle_shiv, needle_random, driving_shiv, needle_budget_audit_eval]
)
def test_a_resumed_run_equals_an_uninterrupted_one(make, tmp_path):
    full, full_learner, X0 = learn(make)
    checkpoint = tmp_path / "learner.pkl"
    with pytest.raises(Interrupt):
        learn(make, checkpoint, stop_after=1)
    seen: list[int] = []
    resumed, learner, _ = learn(make, checkpoint, seen=seen)
    assert seen == list(range(2, len(full)))  # iterations 0 and 1 were not recomputed
    np.testing.assert_equal(values(resumed), values(full))
    np.testing.assert_array_equal(learner.X_, full_learner.X_)
    np.testing.assert_array_equal(learner.policy_.predict(X0), full_learner.policy_.predict(X0))
    assert resumed[-1].states_labeled == full[-1].states_labeled > 0


def test_a_finished_checkpoint_returns_its_results_without_work(tmp_path):
    checkpoint = tmp_path / "learner.pkl"
    first, _, _ = learn(needle_random, checkpoint)
    seen: list[int] = []
    again, learner, X0 = learn(needle_random, checkpoint, seen=seen)
    assert seen == []
    np.testing.assert_equal(values(again), values(first))
    assert learner.policy_.predict(X0).shape == (len(X0), 6)


@pytest.mark.parametrize("every_s, saves", [(0.0, 5), (1e9, 0)])
def test_checkpoints_are_written_at_most_once_per_interval(every_s, saves, tmp_path, monkeypatch):
    """0 writes one after each of the 5 iterations; an interval longer than the run, none:
    a stop then costs the run's iterations so far, not its results."""
    import shiv.learner

    written = []
    save = shiv.learner.save_checkpoint
    monkeypatch.setattr(shiv.learner, "save_checkpoint", lambda *a: written.append(save(*a)))
    full, _, _ = learn(needle_random)
    checkpoint = tmp_path / "learner.pkl"
    history, _, _ = learn(needle_random, checkpoint, every_s=every_s)
    assert len(written) == saves and checkpoint.exists() == (saves > 0)
    np.testing.assert_equal(values(history), values(full))


def test_a_negative_checkpoint_interval_is_refused(tmp_path):
    with pytest.raises(ValueError, match="checkpoint_every_s"):
        learn(needle_random, tmp_path / "learner.pkl", every_s=-1.0)


def test_a_truncated_checkpoint_starts_the_run_afresh(tmp_path, caplog):
    """The checkpoint is written without fsync, so a crash of the machine may truncate it:
    the run then starts from iteration 0, with a warning, and ends as an uninterrupted one."""
    full, _, _ = learn(needle_random)
    checkpoint = tmp_path / "learner.pkl"
    with pytest.raises(Interrupt):
        learn(needle_random, checkpoint, stop_after=1)
    data = checkpoint.read_bytes()
    checkpoint.write_bytes(data[: len(data) // 2])
    seen: list[int] = []
    resumed, _, _ = learn(needle_random, checkpoint, seen=seen)
    assert seen == list(range(len(full)))
    assert "unreadable" in caplog.text
    np.testing.assert_equal(values(resumed), values(full))


def test_a_checkpoint_of_other_settings_is_refused(tmp_path):
    env = PointReachEnv()
    X0, U0 = collect_demonstrations(env, 1, 10, 0)
    checkpoint = tmp_path / "learner.pkl"

    def learner(horizon):
        return OnlineLearner(
            env, KernelRidge(), AskAlways(), iterations=1, horizon=horizon, seed=0, progress=False
        )

    learner(10).learn(X0, U0, checkpoint=checkpoint)
    with pytest.raises(ValueError, match="written by another run"):
        learner(11).learn(X0, U0, checkpoint=checkpoint)
    with pytest.raises(ValueError, match="written by another run"):
        learner(10).learn(X0 + 1.0, U0, checkpoint=checkpoint)
    assert not list(tmp_path.glob(".*.tmp"))  # the atomic writes left nothing behind


def test_the_checkpoints_identity_is_the_settings_not_the_objects_addresses():
    from shiv.policies.gram_svm import GramCache, GramLinearSVC

    def fingerprint(min_scale=0.0):
        selector = SHIV(sigma=2.0, sigma_r=1.0, engine=KernelEngine(min_scale=min_scale))
        learner = OnlineLearner(
            PointReachEnv(),
            GramLinearSVC(C=0.01, gram_cache=GramCache()),
            selector,
            iterations=2,
            horizon=5,
            seed=0,
        )
        return learner._fingerprint(np.zeros((3, 2)), np.zeros(3))

    assert fingerprint() == fingerprint()  # fresh caches and engines: the same run
    assert fingerprint(0.5) != fingerprint()  # an engine setting is part of it


@pytest.fixture
def python_sigint():
    """Python's own Ctrl-C handler in this process (a worker or a background shell may have
    SIGINT ignored), restored afterwards."""
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _sigint_on_call(owner, name, call, monkeypatch, after=False):
    """Make ``owner.name`` send this process a real SIGINT on its ``call``-th call (before
    doing its work, or after it with ``after``)."""
    import signal

    real = getattr(owner, name)
    calls, completed = [], []

    def wrapped(*args, **kwargs):
        calls.append(1)
        if len(calls) == call and not after:
            signal.raise_signal(signal.SIGINT)
        value = real(*args, **kwargs)
        completed.append(len(calls))
        if len(calls) == call and after:
            signal.raise_signal(signal.SIGINT)
        return value

    monkeypatch.setattr(owner, name, wrapped)
    return completed


@pytest.mark.parametrize(
    ("make", "where"),
    [
        (needle_shiv, "rollout"),
        (needle_shiv, "policy_fit"),
        (needle_shiv, "selector_fit"),
        (needle_shiv, "labelling"),
        (needle_shiv, "after_aggregation"),
        (needle_random, "labelling"),  # a selector whose fit counts the iterations
        (needle_random, "selector_fit"),
    ],
)
def test_ctrl_c_inside_an_iteration_checkpoints_the_finished_ones_whatever_the_interval(
    make, where, tmp_path, monkeypatch, python_sigint, caplog
):
    """Issue 38: with an interval longer than the run no checkpoint is due, yet Ctrl-C in
    iteration 2 writes one of iterations 0 and 1 (the iteration under way dropped, D rewound
    to its size after iteration 1); the same call resumes at iteration 2 and ends with an
    uninterrupted run's results."""
    import logging

    import shiv.learner
    from shiv.rounds import LearningRounds

    caplog.set_level(logging.INFO, logger="shiv.learner")
    full, full_learner, _ = learn(make)
    with monkeypatch.context() as patch:
        if where == "rollout":
            completed = _sigint_on_call(shiv.learner, "rollout", 3, patch)
        elif where == "policy_fit":
            completed = _sigint_on_call(shiv.rounds, "fit_policy", 3, patch)
        elif where == "selector_fit":
            completed = _sigint_on_call(type(make()[2]), "fit", 3, patch)
        elif where == "labelling":
            completed = _sigint_on_call(shiv.learner.Supervisor, "label", 3, patch)
        else:
            completed = _sigint_on_call(LearningRounds, "aggregate", 3, patch, after=True)
        checkpoint = tmp_path / "learner.pkl"
        with pytest.raises(KeyboardInterrupt):
            learn(make, checkpoint, every_s=1e9)
    # A fit is never left half-done: the Ctrl-C waited for its end; anything else stops at once.
    assert (3 in completed) == (where in ("policy_fit", "selector_fit", "after_aggregation"))
    assert checkpoint.exists()
    assert "2 finished iterations checkpointed" in caplog.text
    seen: list[int] = []
    resumed, learner, _ = learn(make, checkpoint, seen=seen, every_s=1e9)
    assert seen == list(range(2, len(full)))
    np.testing.assert_equal(values(resumed), values(full))
    np.testing.assert_array_equal(learner.X_, full_learner.X_)


def test_ctrl_c_before_any_iteration_finished_writes_no_checkpoint(
    tmp_path, monkeypatch, python_sigint
):
    import shiv.learner

    _sigint_on_call(shiv.learner, "rollout", 1, monkeypatch)
    checkpoint = tmp_path / "learner.pkl"
    with pytest.raises(KeyboardInterrupt):
        learn(needle_shiv, checkpoint, every_s=1e9)
    assert not checkpoint.exists()
