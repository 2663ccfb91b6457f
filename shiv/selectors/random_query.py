"""The random control: ask about states drawn at random, as often as another selector asks.

A query selector has shown something only if it beats asking the supervisor about as many
states picked at random (docs/configuration.md, "The random control"); the paper never ran
this control.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator

from shiv.notices import ShivWarning
from shiv.params import InvalidParameterError, check_int, check_real
from shiv.selectors.base import QuerySelector, check_states, check_training_data

log = logging.getLogger(__name__)


class RandomQuery(QuerySelector):
    """Flags a uniformly random subset of each roll-out, of a fixed share or fixed sizes.

    Parameters
    ----------
    rate : float in (0, 1] or None
        Share of the scored states to flag (rounded to the nearest count).
    counts : sequence of int >= 0 or None
        Number of states to flag at each online iteration k = 0, 1, ... (e.g. the queries a
        SHIV run made at each of its iterations: the matched control). Iteration k flags
        exactly counts[k] states whenever the roll-out has that many; a shorter roll-out
        (an episode that ended early) has all its states flagged, and a
        :class:`shiv.ShivWarning` says how many fewer than matched (the comparison is then
        not at equal labels). Beyond the end of the list the last count is used.
    budget : float in (0, 1] or None
        The share of each roll-out asked, as ``method=random method.budget=b`` on the
        command line: the same as ``rate=b`` (random at budget b is the reference of every
        selector's ``budget=b``). Exactly one of ``rate``, ``counts`` and ``budget`` must
        be given.
    random_state : int or None
        Seeds the draws; iteration k draws from ``default_rng([random_state, k])``, so
        scoring the same roll-out twice flags the same states.

    The k-th call of ``fit`` within a run prepares iteration k (the learner fits the
    selector once per labelled iteration, and D only grows within a run); a fit on a D that
    does not extend the previous one (fewer states, or a different first or last state of
    the previous D: new demonstrations) starts a new run at k = 0.

    The risk score is the iteration's own draw: the flagged states score in (0, 1], the
    others in (-1, 0], each ordered at random, so the top ``n_to_flag`` scores are the
    flagged states and ``is_risky(X) == (score(X) > 0)``. The top n scores, for any n, are
    therefore n states drawn uniformly at random: under the learner's ``budget_labels=n``
    (n labels per iteration, :class:`shiv.learner.OnlineLearner`) a RandomQuery asks
    min(n, T) random states whatever its own size; ``rate=1.0`` makes its flag reason
    ``random`` cover every state it asks.
    """

    flag_reasons = ("random",)
    flag_labels = ("at random",)

    def __init__(
        self,
        rate: float | None = None,
        counts: Sequence[int] | None = None,
        random_state: int | None = None,
        budget: float | None = None,
    ) -> None:
        self.rate = rate
        self.counts = counts
        self.random_state = random_state
        self.budget = budget

    def fit(self, X: np.ndarray, U: np.ndarray, policy: BaseEstimator) -> RandomQuery:
        """Check the parameters and D; advance to the next iteration's draw."""
        self.check_params()
        X, _ = check_training_data(X, U, policy)
        self.iteration_ = 0 if self._starts_a_run(X) else self.iteration_ + 1
        self.n_train_ = X.shape[0]
        self.n_features_in_ = X.shape[1]
        self._ends = (X[0].copy(), X[-1].copy())
        return self

    def _starts_a_run(self, X: np.ndarray) -> bool:
        """Whether ``X`` does not extend the D of the previous fit (a new run's D0)."""
        previous = getattr(self, "n_train_", None)
        if previous is None or X.shape[0] < previous or X.shape[1] != self.n_features_in_:
            return True
        first, last = getattr(self, "_ends", (None, None))
        if first is None:
            return False
        return not (np.array_equal(X[0], first) and np.array_equal(X[previous - 1], last))

    def n_to_flag(self, n_states: int) -> int:
        """How many of ``n_states`` scored states this iteration flags."""
        self._check_fitted("iteration_")
        return min(self._wanted(n_states), n_states)

    def _wanted(self, n_states: int) -> int:
        if self.counts is not None:
            counts = list(self.counts)
            return int(counts[min(self.iteration_, len(counts) - 1)])
        return int(round(float(self._share()) * n_states))

    def _share(self) -> float:
        """The share asked: ``rate``, or ``budget`` (the same thing, named as the CLI's)."""
        return self.rate if self.rate is not None else self.budget

    def score(self, X: np.ndarray) -> np.ndarray:
        """This iteration's draw (n,): ``n_to_flag(len(X))`` random states in (0, 1], the
        others in (-1, 0]; the same for the same iteration."""
        self._check_fitted("iteration_")
        X = check_states(X, "X", self.n_features_in_)
        n = X.shape[0]
        wanted = self._wanted(n)
        if wanted > n and getattr(self, "_short_logged", None) != self.iteration_:
            self._short_logged = self.iteration_
            warnings.warn(
                f"random control: iteration {self.iteration_} asks all {n} roll-out states, "
                f"{wanted - n} fewer than the {wanted} it matches (its roll-out is shorter: an "
                "episode that ended early), so it is not at equal labels there",
                ShivWarning,
                stacklevel=2,
            )
        seed = 0 if self.random_state is None else int(self.random_state)
        rng = np.random.default_rng([seed, self.iteration_])
        risky = np.zeros(n, dtype=bool)
        risky[rng.choice(n, size=min(wanted, n), replace=False)] = True
        order = rng.random(n)
        return np.where(risky, 1.0 - order, -order)

    def check_params(self) -> None:
        """Exactly one of rate and budget (a share in (0, 1]) and counts (a non-empty list of
        integers >= 0); :class:`shiv.params.InvalidParameterError` (ValueError) if not."""
        given = [k for k in ("rate", "counts", "budget") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "RandomQuery needs exactly one of rate (a share of states), budget (the same, "
                "as the command line's method.budget) and counts (states per iteration); got "
                f"rate={self.rate!r}, counts={self.counts!r}, budget={self.budget!r}"
            )
        if self.counts is None:
            name = given[0]
            check_real(getattr(self, name), name, low=0.0, high=1.0, closed="right")
            return
        counts = list(self.counts)
        allowed = "a non-empty list of integers >= 0"
        if not counts:
            raise InvalidParameterError("counts", counts, allowed)
        for count in counts:
            try:
                check_int(count, "counts", low=0)
            except InvalidParameterError as err:
                raise InvalidParameterError("counts", counts, allowed) from err
