"""Every interval of the reproduction is a ``scipy.stats.bootstrap`` percentile interval drawn
from a generator of its own, and a measure undefined on some resample gets none."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from shiv.experiments.measures import (
    N_BOOT,
    bootstrap_mean,
    bootstrap_rng,
    reduction_table,
    seed_bootstrap,
)


def test_bootstrap_mean_is_scipys_percentile_interval():
    values = np.array([3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0])
    ours = bootstrap_mean(values, np.random.default_rng(7))
    reference = stats.bootstrap(
        (values,), np.mean, n_resamples=N_BOOT, method="percentile", rng=np.random.default_rng(7)
    ).confidence_interval
    assert ours == (reference.low, reference.high)


def test_a_hand_checkable_interval():
    # Two values 0 and 1: a resample's mean is 0, 0.5 or 1 with chances 1/4, 1/2, 1/4, so the
    # 2.5th and 97.5th percentiles of a thousand resamples are 0 and 1.
    assert bootstrap_mean([0.0, 1.0], bootstrap_rng("two")) == (0.0, 1.0)
    # A constant sample has a constant mean on every resample.
    assert bootstrap_mean([2.0, 2.0, 2.0], bootstrap_rng("constant")) == (2.0, 2.0)


def test_intervals_are_deterministic_per_quantity_and_independent_across_quantities():
    values = np.random.default_rng(0).normal(size=30)
    first = bootstrap_mean(values, bootstrap_rng("fig6_miss_rate_shiv"))
    assert bootstrap_mean(values, bootstrap_rng("fig6_miss_rate_shiv")) == first
    assert bootstrap_mean(values, bootstrap_rng("fig6_miss_rate_mmd")) != first


def test_undefined_resamples_count_against_both_bounds_and_too_many_leave_no_interval():
    values = np.array([0.0, 1.0, 2.0, 3.0, 4.0])

    def mean_where_max_reaches(level: float):
        def statistic(picked: np.ndarray) -> np.ndarray:
            drawn = values[picked]
            return np.array([drawn.mean(), drawn.mean() if drawn.max() >= level else np.nan])

        return statistic

    # Undefined when every drawn seed is 0 or 1: (2/5)^5, about 1 % of resamples. Counted
    # below everything for the lower bound and above everything for the upper one, they
    # widen the interval of the same means (the first value, defined everywhere).
    low, high, defined = seed_bootstrap(mean_where_max_reaches(2), 5, bootstrap_rng("a"))
    assert defined[0] == 1.0 and low[0] < values.mean() < high[0]
    assert defined[1] == pytest.approx(1 - 0.4**5, abs=0.01)
    assert low[1] <= low[0] and high[1] >= high[0]
    assert np.isfinite([low[1], high[1]]).all()
    # Undefined when every drawn seed is below 3: (3/5)^5, about 8 %, more than the 2.5 % a
    # bound may lose: no interval, and the share says why.
    low, high, defined = seed_bootstrap(mean_where_max_reaches(3), 5, bootstrap_rng("a"))
    assert math.isnan(low[1]) and math.isnan(high[1])
    assert defined[1] == pytest.approx(1 - 0.6**5, abs=0.02)
    assert all(np.isnan(seed_bootstrap(mean_where_max_reaches(2), 1, bootstrap_rng("x"))[0]))


def rising(method: str, labels_per_iter: float, perf: list[float], seeds: range) -> list[dict]:
    """Runs whose cost falls from 10 (D0) to 10 - 9 perf (supervisor cost 1), per seed."""
    return [
        {
            "method": method,
            "seed": s,
            "iteration": k,
            "states_labeled": k * labels_per_iter,
            "cost": 10.0 - 9.0 * p * (1 + 0.02 * (s % 3 - 1)),
            "supervisor_cost": 1.0,
        }
        for s in seeds
        for k, p in enumerate(perf)
    ]


def test_the_headline_interval_chooses_its_level_on_every_resample():
    seeds = range(6)
    frame = pd.DataFrame(
        rising("dagger", 100, [0.0, 0.5, 0.8, 0.9, 0.93], seeds)
        + rising("shiv", 40, [0.0, 0.6, 0.85, 0.92, 0.92], seeds)
    )
    table = reduction_table(frame, thresholds=(0.5, 0.93), rng=bootstrap_rng("t"))
    head, easy, top = table.iloc[0], table.iloc[1], table.iloc[2]
    # The level (0.92, SHIV's peak) is one that some resampled SHIV curves fall short of,
    # yet the headline is defined on every resample: its level moves with them.
    assert head["boot_defined"] == 1.0
    assert head["ci_low"] <= head["reduction"] <= head["ci_high"]
    assert easy["boot_defined"] == 1.0 and np.isfinite(easy["ci_low"])
    # 0.93: DAgger reaches it, SHIV never does: no point estimate and no interval.
    assert math.isnan(top["reduction"]) and math.isnan(top["ci_low"])
    same = reduction_table(frame, thresholds=(0.5, 0.93), rng=bootstrap_rng("t"))
    pd.testing.assert_frame_equal(table, same)
