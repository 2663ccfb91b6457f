"""What a run and the library tell their user (issue 38): the closing line of a run and which
supervisor cost it names, a sweep with nothing to compare, the library's logger and its
warnings reaching a shiv-run log, the refusal of a method that does not fit."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd
import pytest

from shiv.app.config import ConfigError
from shiv.app.results import run_summary
from shiv.app.validation import validate
from shiv.notices import LOGGER_NAME

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def frame(eval_cost, supervisor_eval_cost=0.5, supervisor_cost=0.4):
    rows = len(eval_cost)
    return pd.DataFrame(
        {
            "domain": "needle",
            "method": "shiv",
            "seed": 3,
            "cost": [9.0] * rows,
            "eval_cost": eval_cost,
            "supervisor_cost": supervisor_cost,
            "supervisor_eval_cost": supervisor_eval_cost,
            "states_labeled": [0, 40, 90][:rows],
            "d0_size": 80,
        }
    )


def test_the_closing_line_compares_like_with_like_and_names_both_supervisor_costs(compose_cfg):
    cfg = compose_cfg(["domain=needle", "eval_episodes=5"])
    line = run_summary(cfg, frame([2.5, 1.5, 1.0]), "cm")
    assert line.startswith("needle/shiv seed 3: final cost 1 cm, the supervisor's 0.5 cm")
    assert "supervisor_eval_cost: both on the same 5 evaluation episodes" in line
    assert "the 'supervisor 0.4' of the iteration lines is supervisor_cost" in line
    assert "normalised performance 0.750 " in line and "C_base 2.5 cm" in line
    assert line.endswith("90 states labelled online (|D0| = 80)")
    flat = run_summary(cfg, frame([0.51, 0.5, 0.5]), "cm")
    assert "normalised performance undefined: the D0 policy (0.51 cm) already matches" in flat


def test_a_run_ends_with_its_closing_line(compose_cfg, tmp_path, caplog):
    from shiv.app.run import run

    cfg = compose_cfg(["domain=needle", "scale=quick", "progress=false", "pictures=false"])
    with caplog.at_level(logging.INFO, logger="shiv.app.run"):
        run(cfg, output_dir=tmp_path / "run")
    last = [r.getMessage() for r in caplog.records if r.name == "shiv.app.run"][-1]
    assert last.startswith("needle/shiv seed 0: final cost ") and "states labelled online" in last


def test_a_sweep_whose_d0_policy_matches_the_supervisor_says_so(compose_cfg, tmp_path):
    from shiv.app.run import run
    from shiv.app.user_configs import register_user_configs
    from shiv.experiments.pipeline.sweep_notes import nothing_to_compare

    quick = ["scale=quick", "progress=false", "pictures=false", "method=dagger"]
    run(compose_cfg(["domain=needle", *quick]), output_dir=tmp_path / "flat" / "seed0")
    (line,) = nothing_to_compare(tmp_path / "flat")
    assert line.startswith("nothing to compare on needle: the D0 policy already matches")
    assert "scale=quick is a smoke test" in line
    register_user_configs(["--config-dir", str(EXAMPLES)])
    reach = compose_cfg([f"hydra.searchpath=[file://{EXAMPLES}]", "domain=point_reach", *quick])
    run(reach, output_dir=tmp_path / "steep" / "seed0")
    assert nothing_to_compare(tmp_path / "steep") == []


def test_every_library_logger_is_a_child_of_the_documented_one():
    import shiv.learner
    import shiv.selectors.random_query

    root = logging.getLogger(LOGGER_NAME)
    for module in (shiv.learner, shiv.selectors.random_query):
        assert module.log.name.startswith("shiv.") and module.log.parent is root


def test_a_notice_that_changes_a_result_reaches_the_runs_log(shiv_run, tmp_path):
    proc = shiv_run(
        "--config-dir",
        str(EXAMPLES),
        "domain=point_reach",
        "scale=quick",
        "method=random",
        "method.counts=[100,100,100]",
        f"hydra.run.dir={tmp_path / 'run'}",
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    log = (tmp_path / "run" / "shiv-run.log").read_text()
    warned = [line for line in log.splitlines() if "[shiv][WARNING]" in line]
    assert len(warned) == 3 and "iteration 0 asks all 30 roll-out states, 70 fewer" in warned[0]


def test_a_method_that_does_not_fit_the_domain_lists_every_one_that_does(compose_cfg):
    with pytest.raises(ConfigError) as caught:
        validate(compose_cfg(["domain=needle", "method=confidence"]))
    message = str(caught.value)
    fits = "dagger, ensemble, knn, mmd, novelty, qbc, random, safedagger, shiv or shiv_code_b"
    assert message.endswith(f"(choose method={fits})")
