"""ROC / AUC / ACC against scikit-learn on random and tied scores."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import accuracy_score, roc_auc_score
from sklearn.metrics import roc_curve as sk_roc_curve

from agents.evaluation import EvaluationError, accuracy, auc, confusion, roc_curve


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("tied", [False, True])
def test_roc_and_auc_equal_sklearn(seed: int, tied: bool) -> None:
    rng = np.random.default_rng(seed)
    n = 500
    labels = rng.random(n) < 0.3
    scores = rng.normal(labels * 0.8, 1.0)
    if tied:
        scores = np.round(scores, 1)  # many ties, across both classes
    curve = roc_curve(scores, labels)
    fpr, tpr, thr = sk_roc_curve(labels, scores, drop_intermediate=False)
    np.testing.assert_allclose(curve.fpr, fpr, atol=1e-15)
    np.testing.assert_allclose(curve.tpr, tpr, atol=1e-15)
    np.testing.assert_array_equal(curve.thresholds[1:], thr[1:])
    assert curve.thresholds[0] == np.inf
    assert auc(scores, labels) == pytest.approx(roc_auc_score(labels, scores), abs=1e-12)


def test_all_tied_scores_give_half() -> None:
    labels = np.array([0, 1, 0, 1, 1], dtype=bool)
    assert auc(np.ones(5), labels) == pytest.approx(0.5)


def test_accuracy_and_confusion() -> None:
    rng = np.random.default_rng(3)
    labels = rng.random(300) < 0.4
    scores = rng.random(300) + 0.3 * labels
    for thr in (0.2, 0.5, 0.8):
        assert accuracy(scores, labels, thr) == pytest.approx(accuracy_score(labels, scores >= thr))
    c = confusion(np.array([0.1, 0.4, 0.4, 0.9]), np.array([False, True, False, True]), 0.4)
    assert (c.true_positive, c.false_positive, c.true_negative, c.false_negative) == (2, 1, 1, 0)


def test_evaluation_rejects_bad_input() -> None:
    with pytest.raises(EvaluationError):
        roc_curve(np.array([0.1, np.nan]), np.array([True, False]))
    with pytest.raises(EvaluationError):
        roc_curve(np.array([0.1, 0.2]), np.array([True, True]))
    with pytest.raises(EvaluationError):
        auc(np.array([0.1, 0.2]), np.array([True]))
