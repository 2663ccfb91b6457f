"""The shared-work cache: the same results with and without it, read by a second method on
the same seed, missed when a setting it depends on changes, recomputed when damaged."""

from __future__ import annotations

import logging
import pickle
import threading

import numpy as np
import pandas as pd
import pytest

from shiv.app.cache import SharedWork, dumps, shared_key, shared_work
from shiv.app.config import ConfigError
from shiv.app.run import run
from shiv.app.run_identity import config_fingerprint
from shiv.app.validation import validate

NEEDLE = ["domain=needle", "scale=quick", "iterations=2", "progress=false", "pictures=false"]
DRIVING = [
    "domain=driving",
    "scale=quick",
    "iterations=1",
    "horizon=30",
    "eval_horizon=20",
    "progress=false",
    "pictures=false",
]
PARTS = ("start", "iteration0_rollout", "iteration0_eval", "iteration0_audit_labels")


def _values(frame: pd.DataFrame) -> pd.DataFrame:
    """Every value column (the times, which no two runs share, left out)."""
    return frame[[c for c in frame.columns if not c.startswith("time_") and c != "wall_time_s"]]


def _reads(caplog) -> list[str]:
    return [
        r.getMessage().split()[2]
        for r in caplog.records
        if r.getMessage().startswith("shared work:") and "read from the cache" in r.getMessage()
    ]


def _run(compose_cfg, overrides, out):
    return run(compose_cfg(overrides), output_dir=out)


@pytest.mark.parametrize("base", [NEEDLE, DRIVING], ids=["needle", "driving"])
def test_cached_runs_equal_uncached_ones_and_a_second_method_reads_the_cache(
    compose_cfg, tmp_path, caplog, base
):
    cache = f"cache_dir={tmp_path / 'cache'}"
    shiv_off = _run(compose_cfg, [*base, "method=shiv"], tmp_path / "shiv_off")
    dagger_off = _run(compose_cfg, [*base, "method=dagger"], tmp_path / "dagger_off")
    with caplog.at_level(logging.INFO, logger="shiv.app.cache"):
        shiv_on = _run(compose_cfg, [*base, "method=shiv", cache], tmp_path / "shiv_on")
        assert _reads(caplog) == []
        caplog.clear()
        dagger_on = _run(compose_cfg, [*base, "method=dagger", cache], tmp_path / "dagger_on")
    assert sorted(_reads(caplog)) == sorted(PARTS)
    pd.testing.assert_frame_equal(_values(shiv_on), _values(shiv_off))
    pd.testing.assert_frame_equal(_values(dagger_on), _values(dagger_off))
    assert (dagger_on["config_hash"] == dagger_off["config_hash"]).all()


def test_a_damaged_entry_is_recomputed_with_one_log_line(compose_cfg, tmp_path, caplog):
    overrides = [*NEEDLE, "method=dagger", f"cache_dir={tmp_path / 'cache'}"]
    first = _run(compose_cfg, overrides, tmp_path / "first")
    store = shared_work(compose_cfg(overrides))
    store.path("iteration0_rollout").write_bytes(b"not a pickle")
    other = pickle.loads(store.path("start").read_bytes())
    other["key"] = "another"
    store.path("start").write_bytes(pickle.dumps(other))
    with caplog.at_level(logging.INFO, logger="shiv.app.cache"):
        again = _run(compose_cfg, [*overrides, "resume=false"], tmp_path / "again")
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 2
    assert any("unreadable" in w and "iteration0_rollout" in w for w in warnings)
    assert any("another entry" in w and "start" in w for w in warnings)
    assert sorted(_reads(caplog)) == ["iteration0_audit_labels", "iteration0_eval"]
    pd.testing.assert_frame_equal(_values(again), _values(first))
    assert pickle.loads(store.path("start").read_bytes())["key"] == store.key


@pytest.mark.parametrize(
    "override",
    [
        "seed=1",
        "domain.env.episode_start_std=0.2",
        "+policy.estimator.alpha=0.5",
        "demo_episodes=3",
        "horizon=12",
        "eval_episodes=3",
        "eval_horizon=7",
        "scale.d_dtype=float32",
    ],
)
def test_a_changed_domain_policy_or_d0_setting_misses(compose_cfg, override):
    assert shared_key(compose_cfg([*NEEDLE, override])) != shared_key(compose_cfg(NEEDLE))


@pytest.mark.parametrize(
    "override",
    [
        "method=dagger",
        "method.sigma=3",
        "iterations=5",
        "cache_dir=/elsewhere",
        "resume=false",
        # What only the selectors read: the kernel engine and SHIV's domain defaults.
        "domain.kernel.standardise=frozen",
        "domain.kernel.min_scale=0.5",
        "domain.sigma=3",
        "domain.eps=quantile:0.9",
        # Iteration 0 is evaluated whichever iterations are, and its audit labels are the
        # supervisor's whoever reads them.
        "eval_iterations=ends",
        "audit=false",
    ],
)
def test_the_method_iterations_and_bookkeeping_share_the_key(compose_cfg, override):
    assert shared_key(compose_cfg([*NEEDLE, override])) == shared_key(compose_cfg(NEEDLE))


@pytest.mark.parametrize("base", [NEEDLE, DRIVING], ids=["needle", "driving"])
def test_frozen_standardisation_reads_the_defaults_shared_work_and_equals_its_own_run(
    compose_cfg, tmp_path, caplog, base
):
    cache = f"cache_dir={tmp_path / 'cache'}"
    frozen = [*base, "method=shiv", "domain.kernel.standardise=frozen"]
    alone = _run(compose_cfg, frozen, tmp_path / "frozen_off")
    _run(compose_cfg, [*base, "method=shiv", cache], tmp_path / "default_on")
    with caplog.at_level(logging.INFO, logger="shiv.app.cache"):
        shared = _run(compose_cfg, [*frozen, cache], tmp_path / "frozen_on")
    assert sorted(_reads(caplog)) == sorted(PARTS)
    pd.testing.assert_frame_equal(_values(shared), _values(alone))


def test_an_unaudited_run_shares_the_audited_ones_parts(compose_cfg, tmp_path, caplog):
    cache = f"cache_dir={tmp_path / 'cache'}"
    alone = _run(compose_cfg, [*NEEDLE, "method=dagger", "audit=false"], tmp_path / "off")
    _run(compose_cfg, [*NEEDLE, "method=shiv", cache], tmp_path / "shiv_on")
    with caplog.at_level(logging.INFO, logger="shiv.app.cache"):
        shared = _run(
            compose_cfg, [*NEEDLE, "method=dagger", "audit=false", cache], tmp_path / "on"
        )
    assert sorted(_reads(caplog)) == ["iteration0_eval", "iteration0_rollout", "start"]
    pd.testing.assert_frame_equal(_values(shared), _values(alone))


def test_the_cache_dir_is_no_part_of_a_runs_identity(compose_cfg, tmp_path):
    on = compose_cfg([*NEEDLE, f"cache_dir={tmp_path}"])
    assert config_fingerprint(on) == config_fingerprint(compose_cfg(NEEDLE))
    assert shared_work(compose_cfg(NEEDLE)) is None
    assert shared_work(on) is not None


def test_an_empty_cache_dir_is_refused_in_one_line(compose_cfg):
    with pytest.raises(ConfigError, match="cache_dir"):
        validate(compose_cfg([*NEEDLE, "cache_dir=' '"]))


def test_float32_exact_arrays_are_stored_narrow_and_restored_bit_for_bit():
    rng = np.random.default_rng(0)
    exact = rng.standard_normal((64, 100)).astype(np.float32).astype(np.float64)
    exact[0, :3] = [np.nan, -0.0, np.inf]
    inexact = rng.standard_normal((64, 100))
    packed = dumps({"exact": exact, "inexact": inexact})
    back = pickle.loads(packed)
    assert back["exact"].dtype == np.float64 and back["inexact"].dtype == np.float64
    assert back["exact"].tobytes() == exact.tobytes()
    assert back["inexact"].tobytes() == inexact.tobytes()
    assert len(packed) < exact.nbytes * 0.5 + inexact.nbytes + 4096


def test_two_workers_wanting_one_part_at_once_compute_it_once(tmp_path):
    calls = []
    gate = threading.Event()

    def compute():
        calls.append(1)
        gate.wait(timeout=5)
        return np.arange(3.0)

    stores = [SharedWork(tmp_path, "k" * 24) for _ in range(2)]
    values = [None, None]

    def want(i):
        values[i] = stores[i]("part", compute)

    threads = [threading.Thread(target=want, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    gate.set()
    for t in threads:
        t.join(timeout=30)
    assert len(calls) == 1
    assert sorted(s.hits for s in stores) == [0, 1]
    assert all(np.array_equal(v, np.arange(3.0)) for v in values)
    assert not list(tmp_path.rglob("*.tmp"))


def test_compare_sets_the_cache_and_the_time_table_aside(tmp_path):
    from shiv.experiments.compare import compare

    for name, seconds in (("on", 1.0), ("off", 2.0)):
        out = tmp_path / name
        (out / "sweeps").mkdir(parents=True)
        (out / "sweeps" / "results.csv").write_text("cost\n1.0\n")
        pd.DataFrame({"stage": ["a"], "run_s": [seconds]}).to_csv(out / "timing.csv")
    (tmp_path / "on" / "cache" / "ab").mkdir(parents=True)
    (tmp_path / "on" / "cache" / "ab" / "ab-start.pkl").write_bytes(b"x")
    assert compare(tmp_path / "on", tmp_path / "off").agree
