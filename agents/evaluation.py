"""Detection metrics from abnormality scores, the one home of every detection figure.

ROC curve, AUC, accuracy (eq8-eq9), TPR at a false positive rate, balanced accuracy, alarms of m
consecutive samples, detection delay and false alarms per minute, evaluation windows. Pure
NumPy: the co-simulation only maps its records onto score series (`cosim.awareness.evaluation`).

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


def tpr_at_fpr(curve: RocCurve, max_fpr: float) -> float:
    """Largest true positive rate of ``curve`` at a point with false positive rate ≤ ``max_fpr``.

    Only the curve's vertices count (no interpolation along a tied segment), so this is a TPR
    some threshold actually achieves.
    """
    return float(np.max(curve.tpr[curve.fpr <= max_fpr]))


def balanced_accuracy(counts: Confusion) -> float:
    """Mean of the true positive and true negative rates (needs both classes)."""
    pos = counts.true_positive + counts.false_negative
    neg = counts.true_negative + counts.false_positive
    if pos == 0 or neg == 0:
        raise EvaluationError("expected both abnormal and normal samples")
    return 0.5 * (counts.true_positive / pos + counts.true_negative / neg)


def alarm_indices(scores: FloatArray, threshold: float, consecutive: int) -> NDArray[np.int64]:
    """Indices at which an alarm is raised: the m-th consecutive sample with score ≥ threshold.

    A run of ``k`` samples at or above the threshold raises one alarm, at its ``m``-th sample,
    if ``k ≥ m`` (``m = consecutive``); a run shorter than m raises none.
    """
    if consecutive < 1:
        raise EvaluationError(f"expected consecutive >= 1, got {consecutive}")
    above = np.asarray(scores) >= threshold
    edges = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    long_enough = (ends - starts) >= consecutive
    return (starts[long_enough] + consecutive - 1).astype(np.int64)


def alarm_state(scores: FloatArray, threshold: float, consecutive: int) -> NDArray[np.bool_]:
    """The alarm a detector with the m-consecutive rule declares at each sample, (T,) bool.

    The alarm is on from the sample that raises it (:func:`alarm_indices`: the m-th of a run
    at or above ``threshold``) to the end of that run; off elsewhere. It is the decision rule
    behind the detection delay and the false alarms per minute, per sample.
    """
    if consecutive < 1:
        raise EvaluationError(f"expected consecutive >= 1, got {consecutive}")
    above = np.asarray(scores) >= threshold
    # run length so far: index minus the index of the last sample below the threshold
    index = np.arange(above.size)
    last_below = np.maximum.accumulate(np.where(above, -1, index))
    return np.asarray(above & (index - last_below >= consecutive), dtype=np.bool_)


@dataclass(frozen=True)
class Detection:
    """When an abnormal interval was detected, and the false alarms of normal driving.

    Attributes
    ----------
    delay_s : float or None
        Time of the detecting sample minus the label onset, s; None when not detected.
    detected_at_s : float or None
        Time of the detecting sample, s.
    false_alarms : int
        Alarms raised at normal samples (before the onset or after the interval).
    false_alarms_before_onset : int
    normal_minutes : float
        Normal driving scored, minutes.
    """

    delay_s: float | None
    detected_at_s: float | None
    false_alarms: int
    false_alarms_before_onset: int
    normal_minutes: float

    @property
    def false_alarms_per_minute(self) -> float | None:
        """False alarms per minute of normal driving (None without normal samples)."""
        return self.false_alarms / self.normal_minutes if self.normal_minutes > 0 else None


def detect(
    time_s: FloatArray,
    scores: FloatArray,
    labels: NDArray[np.bool_],
    threshold: float,
    consecutive: int,
    known_s: FloatArray | None = None,
) -> Detection:
    """Detection delay and false alarms of a thresholded score series with one abnormal interval.

    The interval is detected at the ``consecutive``-th consecutive sample at or above
    ``threshold`` counted from its onset (samples before the onset do not count towards it),
    provided that sample is still labelled abnormal; otherwise it is not detected. Alarms (see
    :func:`alarm_indices`) raised at normal samples are false alarms.

    Parameters
    ----------
    time_s : (T,) float array
        Sample times, s (increasing, uniform period).
    scores : (T,) float array
    labels : (T,) bool array
        True on the abnormal interval (the first True is the onset).
    threshold : float
    consecutive : int
        m ≥ 1.
    known_s : (T,) float array, optional
        When the scorer knew each score (e.g. the frame's arrival), s; the detection time is
        taken from it (default: ``time_s``).

    Returns
    -------
    Detection
    """
    s, y = _check(scores, labels)
    t = np.asarray(time_s, dtype=np.float64)
    when = t if known_s is None else np.asarray(known_s, dtype=np.float64)
    if t.shape != s.shape or when.shape != s.shape:
        raise EvaluationError("expected times of the same length as the scores")
    dt_s = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    normal_minutes = float(np.count_nonzero(~y)) * dt_s / 60.0
    alarms = alarm_indices(s, threshold, consecutive)
    false = alarms[~y[alarms]]
    abnormal = np.flatnonzero(y)
    if abnormal.size == 0:
        return Detection(None, None, int(false.size), int(false.size), normal_minutes)
    onset, last = int(abnormal[0]), int(abnormal[-1])
    delay = None
    at = None
    inside = alarm_indices(s[onset:], threshold, consecutive)
    if inside.size and onset + int(inside[0]) <= last and bool(y[onset + int(inside[0])]):
        index = onset + int(inside[0])
        at = float(when[index])
        delay = at - float(t[onset])
    before = int(np.count_nonzero(false < onset))
    return Detection(delay, at, int(false.size), before, normal_minutes)


def evaluation_window(labels: NDArray[np.bool_], n_samples: int) -> slice:
    """``n_samples`` consecutive indices centred on the abnormal interval (clipped to the run).

    0 means the whole run. Without abnormal samples the window is centred on the run.
    """
    size = np.asarray(labels).size
    if n_samples <= 0 or n_samples >= size:
        return slice(0, size)
    abnormal = np.flatnonzero(labels)
    centre = (abnormal[0] + abnormal[-1]) // 2 if abnormal.size else size // 2
    start = int(np.clip(centre - n_samples // 2, 0, size - n_samples))
    return slice(start, start + n_samples)


MAX_FPR = 0.05
"""False positive rate at which the TPR is reported."""


def detection_metrics(
    time_s: FloatArray,
    scores: FloatArray,
    labels: NDArray[np.bool_],
    threshold: float,
    consecutive: int,
    known_s: FloatArray | None = None,
) -> dict[str, float | int | None]:
    """Every detection figure of one score series at an operating threshold.

    Returns
    -------
    dict
        ``auc``, ``tpr_at_fpr_0.05``, ``balanced_accuracy``, ``acc`` (at ``threshold``),
        ``acc_never_fire`` (a detector that never fires: the normal fraction),
        ``acc_alarm_state`` (ACC of the alarm the m-consecutive rule declares at each sample,
        :func:`alarm_state`: a different decision rule from ``acc``'s per-sample one),
        ``abnormal_fraction``, ``detection_delay_s`` (None: not detected), ``detected``,
        ``false_alarms``, ``false_alarms_before_onset``, ``false_alarms_per_minute``,
        ``mean_theta_normal``, ``mean_theta_abnormal``. Class-dependent figures are None when
        one class is absent.
    """
    s, y = _check(scores, labels)
    both = 0 < int(np.count_nonzero(y)) < y.size
    counts = confusion(s, y, threshold)
    found = detect(time_s, s, y, threshold, consecutive, known_s)
    curve = roc_curve(s, y) if both else None
    return {
        "auc": float(np.trapezoid(curve.tpr, curve.fpr)) if curve is not None else None,
        "tpr_at_fpr_0.05": tpr_at_fpr(curve, MAX_FPR) if curve is not None else None,
        "balanced_accuracy": balanced_accuracy(counts) if both else None,
        "acc": counts.accuracy,
        "acc_never_fire": float(np.mean(~y)),
        "acc_alarm_state": float(np.mean(alarm_state(s, threshold, consecutive) == y)),
        "abnormal_fraction": float(np.mean(y)),
        "detected": found.delay_s is not None,
        "detection_delay_s": found.delay_s,
        "false_alarms": found.false_alarms,
        "false_alarms_before_onset": found.false_alarms_before_onset,
        "false_alarms_per_minute": found.false_alarms_per_minute,
        "mean_theta_normal": float(np.mean(s[~y])) if np.any(~y) else None,
        "mean_theta_abnormal": float(np.mean(s[y])) if np.any(y) else None,
    }
