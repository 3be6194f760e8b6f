"""Detection metrics from abnormality scores: ROC curve, AUC, accuracy (eq8-eq9).

Convention: a sample is declared abnormal when its score is >= the threshold. The ROC threshold
sweep is every distinct score, in decreasing order, preceded by +inf (nothing declared abnormal),
so tied scores enter the curve together (one diagonal segment) and the trapezoidal AUC equals the
Mann-Whitney probability P(s_abnormal > s_normal) + ½ P(equal), as scikit-learn computes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class EvaluationError(ValueError):
    """Scores or labels are not what the metrics expect."""


@dataclass(frozen=True)
class RocCurve:
    """A ROC curve.

    Attributes
    ----------
    fpr, tpr : (K + 1,) float arrays
        False / true positive rates (eq8) at each threshold, starting at (0, 0).
    thresholds : (K + 1,) float array
        +inf then the K distinct scores, decreasing.
    """

    fpr: FloatArray
    tpr: FloatArray
    thresholds: FloatArray


@dataclass(frozen=True)
class Confusion:
    """Counts of a thresholded detector."""

    true_positive: int
    false_positive: int
    true_negative: int
    false_negative: int

    @property
    def accuracy(self) -> float:
        """(TP + TN) / (TP + TN + FP + FN), eq9."""
        total = self.true_positive + self.true_negative + self.false_positive + self.false_negative
        return (self.true_positive + self.true_negative) / total


def _check(scores: FloatArray, labels: NDArray[np.bool_]) -> tuple[FloatArray, NDArray[np.bool_]]:
    s = np.asarray(scores, dtype=np.float64)
    y = np.asarray(labels)
    if s.ndim != 1 or y.shape != s.shape or s.size == 0:
        raise EvaluationError(
            f"expected 1-D scores and labels of equal length, got {s.shape}, {y.shape}"
        )
    if not np.all(np.isfinite(s)):
        raise EvaluationError("expected finite scores (drop unobserved steps first)")
    if y.dtype != bool:
        if not np.all((y == 0) | (y == 1)):
            raise EvaluationError("expected boolean or 0/1 labels")
        y = y.astype(bool)
    return s, y


def roc_curve(scores: FloatArray, labels: NDArray[np.bool_]) -> RocCurve:
    """ROC curve over every distinct score.

    Parameters
    ----------
    scores : (T,) float array
        Abnormality scores, higher = more abnormal.
    labels : (T,) bool array
        True for abnormal samples; both classes must be present.

    Returns
    -------
    RocCurve
    """
    s, y = _check(scores, labels)
    n_pos = int(np.count_nonzero(y))
    n_neg = y.size - n_pos
    if n_pos == 0 or n_neg == 0:
        raise EvaluationError("expected both abnormal and normal samples")
    order = np.argsort(-s, kind="stable")
    s_sorted = s[order]
    y_sorted = y[order]
    last_of_tie = np.flatnonzero(np.diff(s_sorted) != 0.0)
    ends = np.concatenate([last_of_tie, [s.size - 1]])
    tp = np.cumsum(y_sorted)[ends]
    fp = (ends + 1) - tp
    return RocCurve(
        fpr=np.concatenate([[0.0], fp / n_neg]),
        tpr=np.concatenate([[0.0], tp / n_pos]),
        thresholds=np.concatenate([[np.inf], s_sorted[ends]]),
    )


def auc(scores: FloatArray, labels: NDArray[np.bool_]) -> float:
    """Trapezoidal area under :func:`roc_curve`."""
    curve = roc_curve(scores, labels)
    return float(np.trapezoid(curve.tpr, curve.fpr))


def confusion(scores: FloatArray, labels: NDArray[np.bool_], threshold: float) -> Confusion:
    """Counts when samples with ``score >= threshold`` are declared abnormal."""
    s, y = _check(scores, labels)
    pred = s >= threshold
    return Confusion(
        true_positive=int(np.count_nonzero(pred & y)),
        false_positive=int(np.count_nonzero(pred & ~y)),
        true_negative=int(np.count_nonzero(~pred & ~y)),
        false_negative=int(np.count_nonzero(~pred & y)),
    )


def accuracy(scores: FloatArray, labels: NDArray[np.bool_], threshold: float) -> float:
    """ACC (eq9) at ``threshold``."""
    return confusion(scores, labels, threshold).accuracy
