"""The Fig. 6 experiment: every selector scored against the supervisor on one roll-out."""

from __future__ import annotations

import numpy as np
import pytest

from shiv.app.config import ConfigError
from shiv.app.query_selection import BUDGETS, budget_column
from shiv.app.query_selection.experiment import (
    budget_flags,
    miss_rate,
    misses_at_budgets,
    run_query_selection,
)
from shiv.app.validation import validate


def test_query_selection_scores_every_selector(compose_cfg, tmp_path):
    cfg = compose_cfg(
        [
            "domain=needle",
            "scale=quick",
            "experiment=query_selection",
            "query_selection.methods=[mmd,qbc,novelty,shiv]",
        ]
    )
    validate(cfg)
    results = run_query_selection(cfg, output_dir=tmp_path)
    assert list(results["selector"]) == ["mmd", "qbc", "novelty", "shiv"]
    assert (tmp_path / "results.csv").is_file()
    assert results["n_states"].nunique() == 1 and results["n_truly_risky"].nunique() == 1
    assert ((results["query_rate"] >= 0) & (results["query_rate"] <= 100)).all()
    finite = results["miss_rate"].dropna()
    assert ((finite >= 0) & (finite <= 100)).all()
    flagged = results["n_flagged"].to_numpy()
    np.testing.assert_allclose(results["query_rate"], 100 * flagged / results["n_states"])
    budgets = results[[budget_column(q) for q in BUDGETS]]
    assert ((budgets >= 0) & (budgets <= 100)).all().all()
    assert (budgets[budget_column(100)] == 0).all()  # asking every state misses none
    assert (budgets.diff(axis=1).iloc[:, 1:] <= 1e-12).all().all()  # more asked, fewer missed


def test_miss_rate_on_a_hand_built_roll_out():
    # Eight states; states 1, 2, 5 and 6 are truly risky. The selector flags 0, 1 and 5.
    risky = np.array([0, 1, 1, 0, 0, 1, 1, 0], dtype=bool)
    flagged = np.array([1, 1, 0, 0, 0, 1, 0, 0], dtype=bool)
    assert miss_rate(risky, flagged) == pytest.approx(50.0)
    assert miss_rate(risky, np.ones(8, dtype=bool)) == 0.0
    assert miss_rate(risky, np.zeros(8, dtype=bool)) == 100.0
    assert np.isnan(miss_rate(np.zeros(8, dtype=bool), flagged))
    with pytest.raises(ValueError, match="same states"):
        miss_rate(risky, flagged[:4])


def test_budgets_flag_the_highest_scores_and_break_ties_by_the_seed():
    risky = np.array([0, 1, 1, 0, 0, 1, 1, 0], dtype=bool)
    scores = np.array([0.9, 0.8, -1.0, -2.0, -3.0, 0.5, 0.1, 0.3])
    rng = np.random.default_rng(0)
    # 25 % of 8 states: the two highest scores, states 0 and 1; one of four risky found.
    assert np.flatnonzero(budget_flags(scores, 25, rng)).tolist() == [0, 1]
    assert np.flatnonzero(budget_flags(scores, 50, rng)).tolist() == [0, 1, 5, 7]
    misses = misses_at_budgets(risky, scores, seed=3, name="shiv")
    assert list(misses) == [budget_column(q) for q in BUDGETS]
    assert misses[budget_column(10)] == pytest.approx(100.0)  # round(0.8) = 1: state 0 only
    assert misses[budget_column(50)] == pytest.approx(50.0)  # states 0, 1, 5, 7
    assert misses[budget_column(100)] == 0.0
    tied = np.zeros(8)
    draws = {
        tuple(np.flatnonzero(budget_flags(tied, 50, np.random.default_rng(s)))) for s in range(20)
    }
    assert len(draws) > 1  # ties go by the generator, not by position
    assert misses_at_budgets(risky, tied, 3, "shiv") == misses_at_budgets(risky, tied, 3, "shiv")


def test_confidence_needs_a_classifier_in_the_comparison(compose_cfg):
    cfg = compose_cfg(["domain=needle", "experiment=query_selection"])
    with pytest.raises(ConfigError, match="classifier"):
        validate(cfg)


def test_unknown_selector_name_is_refused(compose_cfg):
    cfg = compose_cfg(
        ["domain=driving", "experiment=query_selection", "query_selection.methods=[shiv,oracle]"]
    )
    with pytest.raises(ConfigError, match="query_selection.methods='oracle'"):
        validate(cfg)


def test_method_overrides_reach_the_selector_method_names(compose_cfg, tmp_path):
    base = ["domain=needle", "scale=quick", "experiment=query_selection"]
    base.append("query_selection.methods=[novelty,shiv]")
    default = run_query_selection(compose_cfg(base), output_dir=tmp_path / "default")
    wide = run_query_selection(compose_cfg([*base, "method.sigma=50"]), output_dir=tmp_path / "w")
    by_name = {name: frame.set_index("selector") for name, frame in [("d", default), ("w", wide)]}
    columns = ["n_flagged", "query_rate", "miss_rate"]
    assert by_name["d"].loc["novelty", columns].equals(by_name["w"].loc["novelty", columns])
    assert not by_name["d"].loc["shiv", columns].equals(by_name["w"].loc["shiv", columns])
    assert (wide["method.sigma"] == 50).all()


def test_selector_for_builds_the_named_method_from_the_config(compose_cfg):
    from shiv.app.query_selection.experiment import selector_for

    cfg = compose_cfg(["domain=driving", "experiment=query_selection", "method.sigma=50"])
    assert selector_for(cfg, "shiv", engine=None).sigma == 50
    assert selector_for(cfg, "novelty", engine=None).sigma == cfg.domain.sigma


def test_overrides_of_a_method_outside_the_comparison_are_refused(compose_cfg, tmp_path):
    cfg = compose_cfg(
        ["domain=driving", "experiment=query_selection", "method=random", "method.rate=0.5"]
    )
    with pytest.raises(ConfigError, match=r"^method\.rate=0\.5 is not allowed"):
        run_query_selection(cfg, output_dir=tmp_path / "run")
    assert not (tmp_path / "run").exists()
