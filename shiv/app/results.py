"""A run's results: the tidy CSV's name, its row schema, and the PNG drawn from that CSV
(both written atomically through :mod:`shiv.atomic`).

Every row, of a learning run (one per iteration) or of the query-selection experiment (one
per selector), is built from the same pieces in the same order: who ran
(:func:`identity_columns`), what was measured, what the selector flagged and chose
(:func:`selector_columns`), the domain's dimensions (:func:`env_columns`) and where the row
comes from (:func:`provenance_columns`: the config hash and every config value).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from shiv.app.bookkeeping import BOOKKEEPING
from shiv.atomic import save_figure_atomic

if TYPE_CHECKING:  # pandas and matplotlib load with the first frame or figure, not here
    import pandas as pd
    from matplotlib.figure import Figure

RESULTS_FILE = "results.csv"

#: The picture of cost against labels each run draws from its own results.csv.
RUN_PICTURE = "cost_vs_labels.png"

#: Diagnostic columns every results.csv has (NaN where the selector does not define them).
DIAGNOSTIC_COLUMNS = ("eps", "d_r_size", "d_r_fraction")

#: The supervisor's burden in results.csv: ``time_labelling_s`` is a person's seconds
#: labelling iteration k's ``n_queried`` states in the window (supervisor=human, summed over
#: the sessions of a resumed run); 0 for the scripted supervisor, whose labels cost nobody's
#: time (its compute time is ``time_supervisor_s``). ``time_labelling_cum_s`` is the seconds
#: behind ``states_labeled`` (the sum over the iterations before k): plot cost against it as
#: against ``states_labeled``. ``time_demonstration_s``: a person's seconds giving D0
#: (demonstrator=human), else 0.


def parameter_columns(cfg: DictConfig) -> dict[str, Any]:
    """Every scalar config value as a dotted column, so any swept value is in the CSV."""
    flat: dict[str, Any] = {}

    def walk(node: Any, prefix: str) -> None:
        for key, value in node.items():
            name = f"{prefix}{key}"
            if any(name == skip or name.startswith(skip) for skip in BOOKKEEPING):
                continue
            if isinstance(value, dict):
                walk(value, f"{name}.")
            elif isinstance(value, list):
                flat[name] = str(value)
            else:
                flat[name] = value

    container = OmegaConf.to_container(
        OmegaConf.masked_copy(cfg, [k for k in cfg if k != "output_dir"]), resolve=True
    )
    walk(container, "")
    return flat


def identity_columns(cfg: DictConfig, *, method: bool = True) -> dict[str, Any]:
    """The columns naming the run: domain, method (a learning run's), policy, seed, scale."""
    named = {"domain": cfg.domain.name}
    if method:
        named["method"] = cfg.method.name
    return {
        **named,
        "policy": cfg.policy.name,
        "seed": int(cfg.seed),
        "scale": cfg.scale.name,
    }


def selector_columns(
    reasons: Iterable[str], flags: Mapping[str, float], diagnostics: Mapping[str, float]
) -> dict[str, float]:
    """``flag_<reason>`` for each of the selector's reasons, then the diagnostics: those of
    :data:`DIAGNOSTIC_COLUMNS` always (NaN where the selector has none), then any other."""
    return {
        **{f"flag_{reason}": flags.get(reason, float("nan")) for reason in reasons},
        **{key: diagnostics.get(key, float("nan")) for key in DIAGNOSTIC_COLUMNS},
        **{k: v for k, v in diagnostics.items() if k not in DIAGNOSTIC_COLUMNS},
    }


def env_columns(env: Any) -> dict[str, int]:
    """The domain's feature and observation sizes."""
    return {
        "feature_dim": env.feature_dim,
        "observation_dim": int(np.prod(env.observation_space.shape)),
    }


def provenance_columns(fingerprint: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """The config hash (:func:`shiv.app.run_identity.config_fingerprint`) and every config
    value (:func:`parameter_columns`), last in every row."""
    return {"config_hash": fingerprint, **params}


@dataclass(frozen=True)
class RunFacts:
    """What a learning run measured or chose once, written into each of its rows: |D0|, the
    supervisor's cost on the learning roll-out's start state and over the evaluation
    episodes (C_sup), a person's seconds giving D0, the selector's flag reasons, the query
    budget (NaN: the selector's own rule) and the bandwidths ``method.sigma=auto`` chose."""

    d0_size: int
    supervisor_cost: float
    demonstration_s: float
    flag_reasons: tuple[str, ...]
    budget: float = float("nan")
    supervisor_eval_cost: float = float("nan")
    chosen: Mapping[str, float] = field(default_factory=dict)


#: The bandwidth columns a run with ``method.sigma=auto`` fills (NaN otherwise).
CHOSEN_COLUMNS = ("sigma_chosen", "sigma_r_chosen")


def iteration_rows(
    cfg: DictConfig,
    env: Any,
    history: Sequence[Any],
    facts: RunFacts,
    fingerprint: str,
    params: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """One results.csv row per :class:`shiv.learner.IterationResult` of a learning run.

    ``params``: :func:`parameter_columns` of ``cfg`` if the caller has them (resolving the
    config takes tens of milliseconds, and results.csv is rewritten after every iteration).
    """
    params = parameter_columns(cfg) if params is None else params
    labelling_before = np.concatenate([[0.0], np.cumsum([h.labelling_s for h in history])])
    return [
        {
            **identity_columns(cfg),
            "iteration": h.iteration,
            "states_labeled": h.states_labeled,
            "d0_size": facts.d0_size,
            "n_train": h.n_train,
            "cost": h.cost,
            "supervisor_cost": facts.supervisor_cost,
            "supervisor_eval_cost": facts.supervisor_eval_cost,
            **h.measures,
            "train_error": h.train_error,
            "query_rate": h.query_rate,
            "n_queried": h.n_queried,
            "n_skipped": h.n_skipped,
            "budget": facts.budget,
            **selector_columns(facts.flag_reasons, h.flags, h.diagnostics),
            **{key: facts.chosen.get(key, float("nan")) for key in CHOSEN_COLUMNS},
            **env_columns(env),
            "wall_time_s": h.wall_time_s,
            **{f"time_{phase}_s": seconds for phase, seconds in h.timings.items()},
            "time_labelling_s": h.labelling_s,
            "time_labelling_cum_s": labelling_before[i],
            "time_demonstration_s": facts.demonstration_s,
            **provenance_columns(fingerprint, params),
        }
        for i, h in enumerate(history)
    ]


def selection_row(
    cfg: DictConfig,
    env: Any,
    measured: Mapping[str, Any],
    selector_part: Mapping[str, float],
    trailing: Mapping[str, Any],
    fingerprint: str,
    params: Mapping[str, Any],
) -> dict[str, Any]:
    """One row of the query-selection experiment (one selector): ``measured`` (selector,
    counts, rates), ``selector_part`` (:func:`selector_columns`), ``trailing`` (|D0|, the
    roll-out's cost), then the columns every row ends with."""
    return {
        **identity_columns(cfg, method=False),
        **measured,
        **selector_part,
        **trailing,
        **env_columns(env),
        **provenance_columns(fingerprint, params),
    }


def cost_unit(frame: pd.DataFrame) -> str | None:
    """The unit of the domain's cost: its env class's ``cost_unit`` (None if it has none)."""
    target = frame["domain.env._target_"].iloc[0] if "domain.env._target_" in frame else None
    if not isinstance(target, str):
        return None
    try:
        from hydra.utils import get_class

        unit = getattr(get_class(target), "cost_unit", None)
    except (ImportError, ValueError, AttributeError):
        return None
    return unit if isinstance(unit, str) and unit else None


def _measured(frame: pd.DataFrame, column: str, fallback: str) -> str:
    """``column`` where the run measured it (evaluation episodes), else ``fallback``."""
    return column if column in frame and frame[column].notna().any() else fallback


def run_figure(frame: pd.DataFrame) -> Figure:
    """Cost of each iteration's policy against the states labelled so far.

    The cost is the evaluation episodes' mean (``eval_cost``) where the run measured it,
    else the roll-out's; the y-axis names the cost's unit and that lower is better.
    """
    cost = _measured(frame, "eval_cost", "cost")
    reference = _measured(frame, "supervisor_eval_cost", "supervisor_cost")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 3.8))
    ax = fig.subplots()
    ax.plot(frame["states_labeled"], frame[cost], marker="o", label=str(frame["method"].iloc[0]))
    ax.axhline(frame[reference].iloc[0], color="k", ls="--", lw=1, label="supervisor")
    ax.set_xlabel("states labelled (online queries)")
    what = "mean cost of the evaluation episodes" if cost == "eval_cost" else "cost of the roll-out"
    unit = cost_unit(frame)
    ax.set_ylabel(f"{what}{f' [{unit}]' if unit else ''}\n(lower is better)")
    ax.set_title(f"{frame['domain'].iloc[0]}, seed {frame['seed'].iloc[0]}")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_run(csv_path: Path, png_path: Path) -> Path:
    """Draw :func:`run_figure` of the run's ``results.csv`` into ``png_path``."""
    import pandas as pd

    return save_figure_atomic(run_figure(pd.read_csv(csv_path)), png_path)


def run_summary(cfg: DictConfig, frame: pd.DataFrame, unit: str = "cost") -> str:
    """The closing line of a learning run: its final cost against the supervisor's on the
    same measure, the normalised performance, the labels, and which C_sup that is.

    Two supervisor costs are written, measured on different start states: ``supervisor_cost``
    (the supervisor driving ``domain.supervisor_episodes`` roll-outs itself, from the first
    learning roll-outs' starts; the "supervisor" beside each iteration's roll-out cost in the
    log) and ``supervisor_eval_cost`` (the supervisor on the evaluation episodes' own starts,
    the ones each policy is scored on; the run's figure and the reproduction normalise by
    it). Where evaluation episodes were run, the line compares the final policy's
    evaluation cost with the latter, as the figure does.
    """
    from shiv.normalise import can_normalise

    evaluated = "eval_cost" in frame and frame["eval_cost"].notna().any()
    cost, sup = ("eval_cost", "supervisor_eval_cost") if evaluated else ("cost", "supervisor_cost")
    suffix = "" if unit == "cost" else f" {unit}"
    final, base = float(frame[cost].iloc[-1]), float(frame[cost].iloc[0])
    c_sup = float(frame[sup].iloc[0])
    if evaluated:
        episodes = int(cfg.eval_episodes)
        plural = "s" if episodes != 1 else ""
        measured = (
            f"(supervisor_eval_cost: both on the same {episodes} evaluation episode{plural}, "
            f"as in the run's figure; the 'supervisor "
            f"{float(frame['supervisor_cost'].iloc[0]):.4g}' of the iteration lines is "
            "supervisor_cost, the supervisor driving from the learning roll-outs' start)"
        )
    else:
        measured = (
            "(supervisor_cost: the supervisor driving from the learning roll-outs' start; no "
            "evaluation episodes, so both are single roll-outs)"
        )
    if can_normalise(base, c_sup):
        performance = (
            f"normalised performance {(base - final) / (base - c_sup):.3f} "
            f"((C_base - C) / (C_base - C_sup), C_base {base:.4g}{suffix}: the D0 policy's)"
        )
    else:
        performance = (
            f"normalised performance undefined: the D0 policy ({base:.4g}{suffix}) already "
            "matches the supervisor, so there is nothing to learn or compare here"
        )
    return (
        f"{frame['domain'].iloc[0]}/{frame['method'].iloc[0]} seed {int(frame['seed'].iloc[0])}: "
        f"final cost {final:.4g}{suffix}, the supervisor's {c_sup:.4g}{suffix} "
        f"{measured}; {performance}; {int(frame['states_labeled'].iloc[-1])} states labelled "
        f"online (|D0| = {int(frame['d0_size'].iloc[0])})"
    )
