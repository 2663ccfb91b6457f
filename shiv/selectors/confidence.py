"""Confidence: distance from the policy's decision boundary (paper Sec. VI-B, Fig. 2a)."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, is_classifier

from shiv.policies.losses import as_class_labels
from shiv.selectors.base import QuerySelector, check_states, check_training_data, signed_score


class Confidence(QuerySelector):
    """Risky where x is closer to the policy's decision boundary than the mistakes of D.

    Distance of x from the boundary: for a binary classifier |decision_function(x)| / ||w||
    when the policy is linear (has ``coef_``, e.g. LinearSVC), else |decision_function(x)|;
    for more classes the gap between the two highest decision values. The threshold is the
    mean distance of the misclassified states of the training data (D0 in the paper's
    Fig. 6, where the selector is fitted on D0); strictly closer = risky.

    Defined degenerate cases: no misclassified training state gives threshold 0, so
    nothing is risky (the policy is never wrong on D, confidence has no scale); one
    misclassified state gives its own distance. A policy with a single class has no boundary,
    so nothing is risky either. Only classifiers with ``decision_function`` are accepted: a
    regression policy raises ``TypeError``.

    The risk score is threshold - distance(x) (> 0 exactly where closer than the threshold);
    a policy with a single class scores -1 everywhere (nothing risky, no order).

    The fitted policy is kept and used at scoring time.
    """

    flag_reasons = ("low_margin",)
    flag_labels = ("low margin",)
    policy_kinds = ("classifier",)  # a decision boundary: no regressor has one

    def fit(self, X: np.ndarray, U: np.ndarray, policy: BaseEstimator) -> Confidence:
        """Compute the threshold from the misclassified training states."""
        X, U = check_training_data(X, U, policy)
        if not is_classifier(policy):
            raise TypeError(
                f"Confidence needs a classifier policy (distance to a decision boundary); got "
                f"{type(policy).__name__}, a regressor (continuous controls): use any other "
                "selector (SHIV, NoveltyOCSVM, MMD, QueryByCommittee, EnsembleVariance, "
                "SafetyClassifier, NearestNeighbourDistance, RandomQuery or AskAlways)"
            )
        classes = getattr(policy, "classes_", None)
        self.policy_ = policy
        self.n_features_in_ = X.shape[1]
        self.single_class_ = classes is not None and len(classes) < 2
        if self.single_class_:
            self.n_misclassified_ = 0
            self.threshold_ = 0.0
            return self
        if not hasattr(policy, "decision_function"):
            raise TypeError(
                f"Confidence needs a policy with decision_function(); {type(policy).__name__} "
                "has none"
            )
        n = X.shape[0]
        wrong = as_class_labels(policy.predict(X), n, "policy.predict(X)") != as_class_labels(
            U, n, "U"
        )
        self.n_misclassified_ = int(wrong.sum())
        self.threshold_ = float(self._distance(X[wrong]).mean()) if wrong.any() else 0.0
        return self

    def distance(self, X: np.ndarray) -> np.ndarray:
        """Distance (m,) of each state from the policy's decision boundary."""
        self._check_fitted("threshold_")
        return self._distance(check_states(X, "X", self.n_features_in_))

    def _distance(self, X: np.ndarray) -> np.ndarray:
        if self.single_class_:
            return np.full(X.shape[0], np.inf)
        scores = np.asarray(self.policy_.decision_function(X), dtype=np.float64)
        if scores.ndim == 1 or scores.shape[1] == 1:
            return np.abs(scores.reshape(-1)) / self._weight_norm()
        top_two = np.sort(scores, axis=1)[:, -2:]
        return top_two[:, 1] - top_two[:, 0]

    def score(self, X: np.ndarray) -> np.ndarray:
        """threshold_ - distance(x) (m,): > 0 exactly where distance(x) < threshold_."""
        distance = self.distance(X)
        if self.single_class_:
            return np.full(distance.shape[0], -1.0)
        return signed_score(distance < self.threshold_, self.threshold_ - distance)

    def _weight_norm(self) -> float:
        coef = getattr(self.policy_, "coef_", None)
        if coef is None:
            return 1.0
        norm = float(np.linalg.norm(np.asarray(coef, dtype=np.float64)))
        return norm if norm > 0 else 1.0
