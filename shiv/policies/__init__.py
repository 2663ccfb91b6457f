"""Policies are scikit-learn estimators built from config; this module fits them (Eq. 6)."""

from __future__ import annotations

import logging
from functools import cache
from typing import Any

import numpy as np

log = logging.getLogger(__name__)


class SingleClassPolicy:
    """The policy of a D whose controls are all one class: it predicts that class.

    Most classifiers refuse such a D (``LinearSVC``: "This solver needs samples of at least
    2 classes"), yet it happens: a driving demonstration that steers one way only. Until D
    holds a second class the learner's policy is this one; like the committee's members of
    one class it has ``classes_`` (of length 1) and ``predict`` but no decision function, so
    the margin selectors see no boundary (nothing is low-margin) and rank nothing by it.

    ``sklearn.base.clone`` gives an unfitted copy whose ``fit`` takes a D of one class only.
    """

    def __init__(self, estimator: Any = None) -> None:
        self.estimator = estimator

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        return {"estimator": self.estimator}

    def set_params(self, **params: Any) -> SingleClassPolicy:
        for key, value in params.items():
            setattr(self, key, value)
        return self

    def __sklearn_tags__(self) -> Any:
        """A classifier's tags (``sklearn.base.is_classifier`` is True)."""
        return _classifier_tags()

    def fit(self, X: np.ndarray, y: np.ndarray) -> SingleClassPolicy:
        """Keep the one class of ``y``; a ``y`` of two or more classes is refused."""
        X, y = np.asarray(X), np.asarray(y)
        classes = np.unique(y)
        if classes.size != 1:
            raise ValueError(
                f"SingleClassPolicy fits a D of one control class; y holds {classes.size}"
            )
        self.classes_ = classes
        self.n_features_in_ = X.shape[1] if X.ndim == 2 else 1
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The one class, for every row of ``X``."""
        return np.repeat(self.classes_, np.asarray(X).shape[0])

    def __repr__(self) -> str:
        return f"SingleClassPolicy(estimator={self.estimator!r})"


@cache
def _classifier_tags() -> Any:
    # scikit-learn is imported when a policy is fitted, not with this module (shiv-run --help).
    from sklearn.base import BaseEstimator, ClassifierMixin

    class _Classifier(ClassifierMixin, BaseEstimator):
        pass

    return _Classifier().__sklearn_tags__()


def single_class(estimator: Any, U: np.ndarray) -> Any:
    """The one class of the controls ``U`` if ``estimator`` is a classifier and ``U`` holds
    a single class; None otherwise."""
    from sklearn.base import is_classifier

    U = np.asarray(U)
    if U.ndim != 1 or U.size == 0 or not is_classifier(estimator):
        return None
    first = U[0]
    return first if bool(np.all(first == U)) else None


def fit_policy(estimator: Any, X: np.ndarray, U: np.ndarray, name: str = "D") -> Any:
    """Step 1 of the learner (paper Eq. 6): a fresh clone of ``estimator`` fitted on D_k.

    A classifier on a D of a single control class gets one log line saying so (``name``:
    what the log calls the data, e.g. ``D0``); if it refuses such a D (``LinearSVC``
    raises ``ValueError``), the policy is a :class:`SingleClassPolicy` that predicts that
    class, until a fit on a D of two classes fits the estimator itself. A classifier that
    accepts one class (``GramLinearSVC``, a decision tree) is fitted as always.
    """
    from sklearn.base import clone

    only = single_class(estimator, U)
    if only is None:
        return clone(estimator).fit(X, U)
    try:
        policy = clone(estimator).fit(X, U)
    except ValueError as err:
        if "class" not in str(err):  # scikit-learn's refusals name the classes; others are bugs
            raise
        policy = SingleClassPolicy(clone(estimator)).fit(X, U)
    log.info(
        "%s has one action only (%r, all %d states): the policy predicts it until D holds two%s",
        name,
        only.item() if hasattr(only, "item") else only,
        len(U),
        f" ({type(estimator).__name__} cannot be fitted on a single class)"
        if isinstance(policy, SingleClassPolicy)
        else "",
    )
    return policy
