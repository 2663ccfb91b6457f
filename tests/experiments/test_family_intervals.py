"""The family-wise (simultaneous) intervals: on a family where every true difference is zero,
they claim a difference in at most 5 % of experiments, where per-comparison intervals claim
one in most; and the bookkeeping around them (seeds shared across comparisons, comparisons on
fewer seeds, undefined resamples, one generator per family)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from shiv.experiments.measures import (
    _resample_positions,
    bootstrap_rng,
    paired_difference,
    simultaneous_intervals,
)

#: The null family of the coverage test: comparisons x seeds, repeated experiments.
COMPARISONS, SEEDS, REPETITIONS = 20, 20, 200


def null_family(rng: np.random.Generator, k: int = COMPARISONS, n: int = SEEDS) -> dict:
    """``k`` comparisons on the same ``n`` seeds whose true differences are all zero: each
    seed's cost gap is N(0, 1); C_base varies by seed (N(10, 1)), C_sup is 1."""
    base = 10 + rng.normal(0, 1, n)
    return {
        f"c{j}": pd.DataFrame(
            {
                "seed": np.arange(n),
                "cost_gap": rng.normal(0, 1, n),
                "base_cost": base,
                "supervisor_cost": np.ones(n),
            }
        )
        for j in range(k)
    }


def claims_any(low: pd.Series, high: pd.Series) -> bool:
    """Whether any interval of a family excludes zero: a claimed difference."""
    return bool(((low > 0) | (high < 0)).any())


def test_on_a_null_family_the_family_wise_intervals_claim_nothing_in_95_percent_of_runs():
    """20 comparisons on 20 seeds, every true difference zero, 200 experiments (seeds 0-199).
    Family-wise: no claim in at least 95 % of them (here 191 of 200; over 1,000 experiments
    the rate of any claim is 3.9 %). The same criterion on each comparison's own percentile
    interval, from the same resamples, fails: one claim or more in 157 of the 200, as 20
    intervals at 95 % each must (1 - 0.95^20 = 64 %; more with 20 seeds' percentile
    intervals, which are a little narrow). About 4 s on one core of this project's machine."""
    family_silent = alone_silent = 0
    for repetition in range(REPETITIONS):
        rng = np.random.default_rng(repetition)
        out = simultaneous_intervals(null_family(rng), rng)
        assert out["in_family"].all() and (out["family_size"] == COMPARISONS).all()
        family_silent += not claims_any(out["family_low"], out["family_high"])
        alone_silent += not claims_any(out["alone_low"], out["alone_high"])
    assert family_silent >= 0.95 * REPETITIONS
    assert alone_silent < 0.95 * REPETITIONS  # per-comparison intervals fail the same test
    assert alone_silent < 0.5 * REPETITIONS


def test_a_real_difference_is_still_found_family_wise():
    rng = np.random.default_rng(1)
    family = null_family(rng)
    family["c0"] = family["c0"].assign(cost_gap=family["c0"]["cost_gap"] + 3.0)
    out = simultaneous_intervals(family, rng).set_index("comparison")
    assert out.loc["c0", "family_low"] > 0
    assert not claims_any(out["family_low"].drop("c0"), out["family_high"].drop("c0"))
    # simultaneous intervals are wider than each one alone
    width = out["family_high"] - out["family_low"]
    assert (width > out["alone_high"] - out["alone_low"]).all()
    assert out["critical"].iloc[0] > 2.5


def test_the_estimate_is_the_per_comparison_one_and_each_family_has_its_own_generator():
    family = null_family(np.random.default_rng(2), k=3)
    first = simultaneous_intervals(family, bootstrap_rng("family:x"))
    again = simultaneous_intervals(family, bootstrap_rng("family:x"))
    pd.testing.assert_frame_equal(first, again)
    other = simultaneous_intervals(family, bootstrap_rng("family:y"))
    assert not np.allclose(first["family_low"], other["family_low"])
    for name, table in family.items():
        assert first.set_index("comparison").loc[name, "estimate"] == paired_difference(table)
    # one comparison alone: the critical value of a single 95 % interval, about 2
    single = simultaneous_intervals({"c0": family["c0"]}, bootstrap_rng("family:z"))
    assert 1.7 < single["critical"].iloc[0] < 2.6


def test_a_comparison_on_fewer_seeds_draws_an_ordinary_resample_of_its_own():
    rng = np.random.default_rng(3)
    draws = rng.integers(0, 40, size=(1000, 160))
    own = np.full(40, -1)
    own[:10] = np.arange(10)  # its seeds are the union's first 10
    picked = _resample_positions(draws, own, 10, rng)
    assert picked.shape == (1000, 10) and picked.min() == 0 and picked.max() == 9
    # the first of each row's draws among its own seeds, in order: shared with the others
    row = draws[0][draws[0] < 10][:10]
    np.testing.assert_array_equal(picked[0], row)
    # every seed drawn about equally often
    counts = np.bincount(picked.ravel(), minlength=10) / picked.size
    assert np.allclose(counts, 0.1, atol=0.01)
    everyone = _resample_positions(draws, np.arange(40), 40, rng)
    np.testing.assert_array_equal(everyone, draws[:, :40])
    family = {
        "all": null_family(rng, k=1, n=40)["c0"],
        "first ten": null_family(rng, k=1, n=10)["c0"],
    }
    out = simultaneous_intervals(family, rng).set_index("comparison")
    assert out["in_family"].all() and list(out["n_seeds"]) == [40, 10]
    assert np.isfinite(out["family_low"]).all()


def test_undefined_comparisons_are_left_out_and_too_few_seeds_give_no_interval():
    rng = np.random.default_rng(4)
    family = null_family(rng, k=3)
    # C_base - C_sup too small to normalise by: no estimate, no claim, not in the family
    family["c2"] = family["c2"].assign(supervisor_cost=family["c2"]["base_cost"] - 0.01)
    out = simultaneous_intervals(family, rng).set_index("comparison")
    assert not out.loc["c2", "in_family"] and np.isnan(out.loc["c2", "estimate"])
    assert np.isnan(out.loc["c2", "family_low"])
    assert (out["family_size"] == 2).all() and np.isfinite(out.loc["c0", "family_low"])
    # three seeds: one resample in nine draws one seed three times, whose standard error is
    # zero, so its studentised deviation is undefined; more than 5 % of such: no interval
    small = null_family(rng, k=2, n=3)
    out = simultaneous_intervals(small, rng)
    assert out["in_family"].all() and np.isinf(out["critical"]).all()
    assert out["family_low"].isna().all() and out["family_high"].isna().all()


@pytest.mark.parametrize("n", [1, 0])
def test_a_comparison_without_two_seeds_has_no_interval(n):
    table = pd.DataFrame(
        {"seed": range(n), "cost_gap": [1.0] * n, "base_cost": [10.0] * n, "supervisor_cost": 1.0}
    )
    out = simultaneous_intervals({"one": table}, np.random.default_rng(0))
    assert not out["in_family"].iloc[0] and np.isnan(out["family_low"].iloc[0])
