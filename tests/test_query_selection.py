"""The Fig. 6 experiment: every selector scored against the supervisor on one roll-out."""

from __future__ import annotations

import numpy as np
import pytest

from shiv.app.config import ConfigError, validate
from shiv.app.query_selection import run_query_selection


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
