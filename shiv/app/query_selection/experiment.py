"""The query-selection comparison of paper Sec. VI-B.1 (Fig. 6), as one run per trial.

Every selector is fitted on D0 with the policy trained on D0; that policy is rolled out once;
the supervisor labels every state of the roll-out (for the measure only: these labels are not
queries of any learner). A state is *truly risky* where the policy's control differs from the
supervisor's (0-1 loss; for continuous controls, where the L2 error exceeds the median
training error). Per selector we report the share of truly risky states it calls safe (the
paper's metric) and the share of all states it flags (a selector that flags everything misses
nothing, so the two belong together), and, per reason the selector has (SHIV: outside g_s,
inside g_r, both), the share of states it flagged for that reason: the ``flag_*`` columns,
in percent like ``query_rate``.

Selectors are also compared at equal budgets: at each query budget q of :data:`BUDGETS` (percent
of the roll-out's T states), the round(q x T) highest-scoring states (``score(X)``, higher =
riskier; ties in a random order from the run's seed) are flagged whatever the selector's own
rule says, and ``miss_at_budget_<q>`` is the share of truly risky states left unflagged
(percent). A random selector asking q % of the states misses 100 - q % in expectation, so
these columns say whether a selector's *ranking* finds risky states better than chance, which
its own-rule miss rate alone cannot (a selector that flags more misses less).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig
from sklearn.base import is_classifier

from shiv.app.builders import build_engine, build_env, build_policy, make_selector
from shiv.app.query_selection import BUDGETS, budget_column
from shiv.app.results import RESULTS_FILE, parameter_columns, selection_row, selector_columns
from shiv.app.run_identity import (
    config_fingerprint,
    finished_results,
    mark_reused,
    write_manifest,
)
from shiv.app.validation import check_method_overrides, schema_method
from shiv.atomic import write_csv_atomic
from shiv.policies import fit_policy
from shiv.policies.losses import paper_allowable_loss, surrogate_loss
from shiv.rollout import policy_controller, rollout
from shiv.rounds import explain, top_scores
from shiv.seeding import derive_seed
from shiv.supervisor import Supervisor, collect_demonstrations, stack_controls


def miss_rate(truly_risky: np.ndarray, flagged: np.ndarray) -> float:
    """Percent of the truly risky states that ``flagged`` leaves unflagged (paper Fig. 6's
    metric); NaN where no state is truly risky (nothing to miss)."""
    truly_risky = np.asarray(truly_risky, dtype=bool)
    flagged = np.asarray(flagged, dtype=bool)
    if truly_risky.shape != flagged.shape:
        raise ValueError(
            f"truly_risky has shape {truly_risky.shape} but flagged has {flagged.shape}; "
            "they must mark the same states"
        )
    n_risky = int(truly_risky.sum())
    missed = int((truly_risky & ~flagged).sum())
    return 100.0 * missed / n_risky if n_risky else float("nan")


def budget_flags(scores: np.ndarray, budget: int, rng: np.random.Generator) -> np.ndarray:
    """Boolean mask of the round(``budget`` % x T) highest ``scores`` of T states, ties in a
    random order from ``rng`` (round half to even, as the learner's ``method.budget``)."""
    scores = np.asarray(scores, dtype=np.float64)
    flagged = np.zeros(scores.size, dtype=bool)
    flagged[top_scores(scores, int(round(budget / 100 * scores.size)), rng)] = True
    return flagged


def misses_at_budgets(
    truly_risky: np.ndarray, scores: np.ndarray, seed: int, name: str
) -> dict[str, float]:
    """``miss_at_budget_<q>`` for every q of :data:`BUDGETS`: the miss rate when the selector
    ``name`` flags the states it scores highest; each budget's ties are broken by a generator
    of its own, derived from the run's ``seed``, the selector and the budget."""
    return {
        budget_column(q): miss_rate(
            truly_risky,
            budget_flags(scores, q, np.random.default_rng(derive_seed(seed, f"budget:{name}", q))),
        )
        for q in BUDGETS
    }


def selector_for(cfg: DictConfig, name: str, engine: Any) -> Any:
    """Selector ``name``: from ``cfg.method`` (with its overrides) when ``method=`` names it,
    else from its schema defaults with bandwidths taken from ``cfg.domain``."""
    method = cfg.method if cfg.method.name == name else schema_method(cfg, name)
    return make_selector(method, engine, int(cfg.seed))


def run_query_selection(cfg: DictConfig, output_dir: str | Path | None = None) -> pd.DataFrame:
    """Fig. 6 for trial ``cfg.seed``: one row per selector in ``cfg.query_selection.methods``.

    The selector ``method=`` names is built from ``cfg.method``, so ``method.sigma=50`` (with
    the default ``method=shiv``) changes SHIV's row; the others keep their defaults.
    """
    check_method_overrides(cfg)
    out = Path(output_dir if output_dir is not None else cfg.output_dir)
    fingerprint = config_fingerprint(cfg)
    if cfg.resume and (done := finished_results(out, fingerprint)) is not None:
        mark_reused(out, fingerprint)
        return done
    out.mkdir(parents=True, exist_ok=True)
    seed = int(cfg.seed)
    env = build_env(cfg)
    X0, U0 = collect_demonstrations(env, cfg.demo_episodes, cfg.demo_horizon, seed)
    policy = fit_policy(build_policy(cfg), X0, U0, name="D0")
    trajectory = rollout(
        env, policy_controller(policy), cfg.horizon, derive_seed(seed, "rollout", 0)
    )
    supervised = stack_controls(Supervisor(env).label(trajectory.snapshots))
    eps = paper_allowable_loss(surrogate_loss(policy, X0, U0), is_classifier(policy))
    risky_truth = surrogate_loss(policy, trajectory.features, supervised) > eps
    engine = build_engine(cfg, env)
    params = parameter_columns(cfg)
    rows = []
    for name in cfg.query_selection.methods:
        selector = selector_for(cfg, name, engine).fit(X0, U0, policy)
        reasons = explain(selector, trajectory.features)
        flagged = np.logical_or.reduce(list(reasons.values()))
        measured = {
            "selector": name,
            "n_states": len(trajectory),
            "n_truly_risky": int(risky_truth.sum()),
            "n_flagged": int(flagged.sum()),
            "miss_rate": miss_rate(risky_truth, flagged),
            "query_rate": 100.0 * float(flagged.mean()),
        }
        scores = selector.score(trajectory.features)
        budgets = misses_at_budgets(risky_truth, scores, seed, name)
        shares = {r: 100.0 * float(mask.mean()) for r, mask in reasons.items()}
        rows.append(
            selection_row(
                cfg,
                env,
                measured,
                selector_columns(reasons, shares, selector.diagnostics()),
                {"d0_size": len(X0), "rollout_cost": trajectory.cost, **budgets},
                fingerprint,
                params,
            )
        )
    env.close()
    results = pd.DataFrame(rows)
    write_csv_atomic(results, out / RESULTS_FILE)
    write_manifest(out, fingerprint, len(results), "single_rollout")
    return results
