"""Choosing SHIV's bandwidths sigma and sigma_r by the paper's grid search (Sec. VI).

The paper: "We tuned sigma and sigma_r by performing a grid search over different values on
the surrogate loss for a single trial of SHIV for 3 iterations." This module is that
procedure for any :class:`shiv.domains.base.ShivEnv`, read as follows.

* **One trial per grid point.** For every (sigma, sigma_r) of the grid, SHIV runs
  ``iterations`` online iterations (3) from the same demonstrations D0, with the same seed,
  through :class:`shiv.OnlineLearner`: only the bandwidths differ between the trials. No
  stop rule ends a trial early (grasping's cost-0 rule included), so every grid point is
  judged after the same iterations. The seed should be a development seed, never one whose
  results you will report.
* **The loss.** The policy the trial ends with, pi_K (fitted on D_K), is rolled out once
  more, as the learner's last, evaluated-only iteration does: a roll-out on a start state
  of its own that nothing learns from. Every state of that roll-out is labelled by a
  separate supervisor (its labels count nowhere) and the loss is the mean surrogate loss of
  Eq. 3 over those states: ``l(pi_K(x), pi~(x))``, the L2 distance for continuous controls,
  0-1 for discrete ones. This is the objective the paper minimises, the expected surrogate
  loss on the states the policy itself visits, estimated on a held-out roll-out; the loss
  on D_K would reward the bandwidth that asks least (a small D is easy to fit).
* **The trade of labels against loss** (:func:`choose`). Every grid point whose loss is
  within ``tolerance`` of the best one's (``loss <= best * (1 + tolerance)``; a relative
  tolerance, 10 % by default, because a single trial's loss is noisy) is "as good"; among
  those the one that asked the supervisor fewest labels wins, ties going to the lower loss
  and then to the smaller bandwidth (the more cautious one, Sec. IV: a large sigma treats
  risky states as safe). With ``tolerance=0`` the choice is the lowest loss alone.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import is_classifier

from shiv.domains.base import ShivEnv
from shiv.learner import OnlineLearner
from shiv.notices import ShivWarning
from shiv.policies.losses import as_class_labels, as_control_matrix, l2_errors
from shiv.selectors import SHIV
from shiv.supervisor import Supervisor, stack_controls

#: The columns of a grid table, in order.
TABLE_COLUMNS = (
    "sigma",
    "sigma_r",
    "labels",
    "loss",
    "loss_se",
    "n_states",
    "cost",
    "within_tolerance",
    "chosen",
)

#: The paper's number of iterations for the single trial of each grid point.
PAPER_ITERATIONS = 3

#: The default seed of the tuning trial: the first development seed (5000-5999).
DEVELOPMENT_SEED = 5000


@dataclass(frozen=True)
class TuningResult:
    """What :func:`tune_bandwidths` measured: the grid table and the chosen bandwidths.

    ``flat``: every grid point's loss is within the tolerance of the best one's, so the loss
    told none apart and the choice rests on the labels alone (:func:`flat_loss_note`).
    """

    table: pd.DataFrame
    sigma: float
    sigma_r: float
    flat: bool = False


#: How the flat-loss notice begins (the application filters the library's warning by it, as
#: it reports the same note itself, also for a cached grid table).
FLAT_LOSS = "bandwidth grid search: the held-out loss is flat across the grid"


def flat_loss_note(table: pd.DataFrame) -> str | None:
    """The notice for a grid table (with :func:`choose`'s columns) whose every point is
    within the tolerance of the best loss, None otherwise (or for a grid of one point):
    the loss then cannot tell the bandwidths apart, and the chosen point is merely the one
    that asked fewest labels."""
    if len(table) < 2 or not bool(table["within_tolerance"].astype(bool).all()):
        return None
    loss = table["loss"].astype(float)
    row = table[table["chosen"].astype(bool)].iloc[0]
    return (
        f"{FLAT_LOSS} ({loss.min():.4g} to {loss.max():.4g} over {len(table)} points, every "
        f"one within the tolerance of the best): it cannot tell the bandwidths apart, so the "
        f"choice (sigma={row['sigma']:g}, sigma_r={row['sigma_r']:g}) is only the point that "
        "asked fewest labels; widen the grid, run more iterations or another trial, or keep "
        "the paper's values"
    )


def choose(table: pd.DataFrame, tolerance: float = 0.1) -> pd.DataFrame:
    """Mark the grid points within ``tolerance`` of the best loss and the chosen one.

    ``table`` needs the columns ``sigma``, ``sigma_r``, ``labels`` and ``loss``; returns a
    copy with ``within_tolerance`` (``loss <= min(loss) * (1 + tolerance)``) and ``chosen``
    (exactly one True row: the fewest labels among those within tolerance, then the lower
    loss, then the smaller sigma and sigma_r). Rows with a NaN loss are never chosen.
    """
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance={tolerance!r} is not allowed: a finite number >= 0")
    table = table.copy()
    finite = np.isfinite(table["loss"].to_numpy(dtype=float))
    if not finite.any():
        raise ValueError("no grid point has a finite loss: nothing to choose from")
    best = float(table.loc[finite, "loss"].min())
    table["within_tolerance"] = finite & (table["loss"] <= best * (1.0 + tolerance))
    ranked = table[table["within_tolerance"]].sort_values(
        ["labels", "loss", "sigma", "sigma_r"], kind="mergesort"
    )
    table["chosen"] = False
    table.loc[ranked.index[0], "chosen"] = True
    return table


def held_out_loss(env: ShivEnv, estimator: Any, trajectory: Any) -> np.ndarray:
    """Per-state surrogate loss of a roll-out's own controls against the supervisor's.

    ``trajectory.controls[t]`` is the policy's control at ``trajectory.snapshots[t]`` (beta
    = 0); a fresh :class:`shiv.Supervisor` labels every snapshot, so these labels are
    counted by no run. 0-1 loss if ``estimator`` is a classifier, else the L2 error.
    """
    labels = stack_controls(Supervisor(env).label(trajectory.snapshots))
    controls = stack_controls(trajectory.controls)
    n = len(trajectory.snapshots)
    if is_classifier(estimator):
        predicted = as_class_labels(controls, n, "the roll-out's controls")
        return (predicted != as_class_labels(labels, n, "the supervisor's labels")).astype(float)
    return l2_errors(as_control_matrix(controls, n), as_control_matrix(labels, n))


def grid_point(
    env: ShivEnv,
    estimator: Any,
    X0: np.ndarray,
    U0: np.ndarray,
    sigma: float,
    sigma_r: float,
    *,
    horizon: int,
    iterations: int = PAPER_ITERATIONS,
    seed: int = DEVELOPMENT_SEED,
    make_selector: Callable[[float, float], Any] | None = None,
) -> dict[str, float]:
    """One grid point's trial (the module docstring): SHIV with (``sigma``, ``sigma_r``) for
    ``iterations`` iterations from D0 = (``X0``, ``U0``), then the held-out loss of its final
    policy; its row of the grid table (before :func:`choose`).

    A trial depends on its arguments alone (every roll-out reseeds the domain from
    ``seed``), so the grid's points can be measured one at a time, in any order, in any
    process: :func:`tune_bandwidths` takes rows measured so (``done``).
    """
    build = make_selector or (lambda s, r: SHIV(sigma=s, sigma_r=r))
    learner = OnlineLearner(
        env,
        estimator,
        build(float(sigma), float(sigma_r)),
        iterations=iterations,
        horizon=horizon,
        seed=seed,
        progress=False,
        description=f"tuning sigma={sigma:g} sigma_r={sigma_r:g}",
    )
    last = learner.learn(X0, U0)[-1]
    loss = held_out_loss(env, estimator, last.trajectory)
    return {
        "sigma": float(sigma),
        "sigma_r": float(sigma_r),
        "labels": int(last.states_labeled),
        "loss": float(loss.mean()),
        "loss_se": float(loss.std(ddof=1) / math.sqrt(loss.size)) if loss.size > 1 else 0.0,
        "n_states": int(loss.size),
        "cost": float(last.cost),
    }


def tune_bandwidths(
    env: ShivEnv,
    estimator: Any,
    demonstrations: tuple[np.ndarray, np.ndarray] | Callable[[int], tuple[np.ndarray, np.ndarray]],
    sigmas: Sequence[float],
    sigma_rs: Sequence[float],
    *,
    horizon: int,
    iterations: int = PAPER_ITERATIONS,
    seed: int = DEVELOPMENT_SEED,
    tolerance: float = 0.1,
    make_selector: Callable[[float, float], Any] | None = None,
    on_trial: Callable[[dict[str, float]], None] | None = None,
    done: dict[tuple[float, float], dict[str, float]] | None = None,
) -> TuningResult:
    """The paper's grid search for (sigma, sigma_r): one SHIV trial per grid point.

    Parameters
    ----------
    env : ShivEnv
        Your task (its supervisor labels, its ``episode_cost`` is reported beside the loss).
    estimator : scikit-learn estimator
        The policy class (cloned for every fit).
    demonstrations : (X0, U0) or callable
        D0, or ``demonstrations(seed) -> (X0, U0)``, called once: every trial starts from
        the same D0.
    sigmas, sigma_rs : sequences of float > 0
        The grid is their product; give one value to hold a bandwidth fixed.
    horizon : int
        Steps per roll-out.
    iterations : int, default 3
        Online iterations of each trial (the paper: 3).
    seed : int, default 5000
        The trial's seed (roll-outs, the policy's and the selector's randomness): a
        development seed, never an evaluation seed.
    tolerance : float, default 0.1
        The relative loss tolerance of :func:`choose`.
    make_selector : callable, optional
        ``make_selector(sigma, sigma_r) -> selector``; default ``SHIV(sigma, sigma_r)``.
        Give one to set SHIV's other parameters (nu, nu_r, eps, an engine of your own).
    on_trial : callable, optional
        Called with each grid point's row as it is measured (progress, logging).
    done : dict, optional
        Rows of grid points already measured (:func:`grid_point`), by (sigma, sigma_r):
        they are taken as they are, and only the others are measured (D0 is collected only
        if one is missing).

    Returns
    -------
    TuningResult
        ``table`` (one row per grid point, :data:`TABLE_COLUMNS`), the chosen ``sigma`` and
        ``sigma_r``, and ``flat``. A loss flat across the grid (every point within the
        tolerance of the best) also gives a :class:`shiv.ShivWarning` saying so: the choice
        is then the point that asked fewest labels, not one the loss preferred.
    """
    if not sigmas or not sigma_rs:
        raise ValueError("sigmas and sigma_rs must each hold at least one bandwidth")
    done = done or {}
    points = list(itertools.product(sigmas, sigma_rs))
    missing = [p for p in points if (float(p[0]), float(p[1])) not in done]
    X0 = U0 = None
    if missing:
        X0, U0 = demonstrations(seed) if callable(demonstrations) else demonstrations
    rows = []
    for sigma, sigma_r in points:
        row = done.get((float(sigma), float(sigma_r)))
        if row is None:
            row = grid_point(
                env,
                estimator,
                X0,
                U0,
                sigma,
                sigma_r,
                horizon=horizon,
                iterations=iterations,
                seed=seed,
                make_selector=make_selector,
            )
            if on_trial is not None:
                on_trial(row)
        rows.append(dict(row))
    table = choose(pd.DataFrame(rows), tolerance)[list(TABLE_COLUMNS)]
    picked = table[table["chosen"]].iloc[0]
    note = flat_loss_note(table)
    if note is not None:
        warnings.warn(note, ShivWarning, stacklevel=2)
    return TuningResult(table, float(picked["sigma"]), float(picked["sigma_r"]), note is not None)


def log_grid(center: float, octaves: int = 2) -> list[float]:
    """``center * 2**j`` for j in -octaves..octaves: a log-scale grid around a value."""
    return [float(center) * 2.0**j for j in range(-octaves, octaves + 1)]
