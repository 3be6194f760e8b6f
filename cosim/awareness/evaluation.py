"""Detection quality per (observer, observed) pair: θ on the observed vehicle's sample grid.

The score of observer *i* for sample *k* of vehicle *j* is the θ its view of *j* had for step
*k* — computed by its filter from the delivered frame, or adopted from an abnormality frame. For
a step it never got evidence for (the frame was lost) the observer still holds its previous
value, so losses cost detection quality as they would in a vehicle; before its first evidence the
score is 0. Labels are *j*'s ground truth at its sample *k*. Detection delay is the time from
*j*'s abnormality onset to the first moment (on or after it) *i* holds θ ≥ the threshold.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.evaluation import RocCurve, accuracy, auc, roc_curve


@dataclass(frozen=True)
class PairSeries:
    """Scores and labels of one pair on the observed vehicle's sample grid (shape (K,) each)."""

    observer: int
    observed: int
    time_s: NDArray[np.float64]
    score: NDArray[np.float64]
    label: NDArray[np.bool_]
    evidence: NDArray[np.bool_]
    """True where the observer had evidence for that very sample."""


def pair_series(
    views: Mapping[str, NDArray[Any]],
    samples: Mapping[str, NDArray[Any]],
    observer: int,
    observed: int,
) -> PairSeries:
    """Build the score series of ``observer``'s view of ``observed``."""
    own = samples["vehicle"] == observed
    k_grid = samples["k"][own]
    time_s = samples["time_s"][own]
    label = samples["abnormal"][own]
    rows = (views["observer"] == observer) & (views["observed"] == observed)
    rows &= np.isfinite(views["theta"])
    steps = views["step"][rows]
    theta = views["theta"][rows]
    score_at = np.full(k_grid.size, np.nan)
    inside = (steps >= 0) & (steps < k_grid.size)
    score_at[steps[inside]] = theta[inside]
    evidence = np.isfinite(score_at)
    held = hold_last(score_at, initial=0.0)
    return PairSeries(observer, observed, time_s, held, label.astype(bool), evidence)


def hold_last(values: NDArray[np.float64], initial: float) -> NDArray[np.float64]:
    """Replace each NaN by the last finite value before it (``initial`` before the first)."""
    finite = np.isfinite(values)
    index = np.where(finite, np.arange(values.size), -1)
    np.maximum.accumulate(index, out=index)
    out = np.where(index >= 0, values[np.maximum(index, 0)], initial)
    return out.astype(np.float64)


def detection_delay_s(
    views: Mapping[str, NDArray[Any]],
    observer: int,
    observed: int,
    onset_s: float,
    threshold: float,
) -> float | None:
    """Seconds from ``onset_s`` to the observer's first θ ≥ ``threshold`` (None: never)."""
    rows = (views["observer"] == observer) & (views["observed"] == observed)
    rows &= (views["time_s"] >= onset_s) & (views["theta"] >= threshold)
    if not rows.any():
        return None
    return float(views["time_s"][rows].min() - onset_s)


def evaluate_pairs(
    views: Mapping[str, NDArray[Any]],
    samples: Mapping[str, NDArray[Any]],
    names: Sequence[str],
    threshold: float,
) -> tuple[list[dict[str, Any]], dict[tuple[int, int], tuple[PairSeries, RocCurve | None]]]:
    """Detection metrics for every (observer, observed) pair.

    Returns
    -------
    list of dict
        One entry per pair for ``summary.json``: ``auc``, ``acc`` at ``threshold``, detection
        delay, evidence ratio, and the observed vehicle's abnormal interval.
    dict
        The series and ROC curve per pair (None where labels are all one class).
    """
    metrics: list[dict[str, Any]] = []
    curves: dict[tuple[int, int], tuple[PairSeries, RocCurve | None]] = {}
    n = len(names)
    for i in range(n):
        for j in range(n):
            series = pair_series(views, samples, i, j)
            both = 0 < int(series.label.sum()) < series.label.size
            curve = roc_curve(series.score, series.label) if both else None
            onset = float(series.time_s[series.label].min()) if series.label.any() else math.nan
            end = float(series.time_s[series.label].max()) if series.label.any() else math.nan
            delay = (
                detection_delay_s(views, i, j, onset, threshold) if math.isfinite(onset) else None
            )
            metrics.append(
                {
                    "observer": names[i],
                    "observed": names[j],
                    "samples": int(series.score.size),
                    "evidence_ratio": float(series.evidence.mean()) if series.score.size else 0.0,
                    "abnormal_samples": int(series.label.sum()),
                    "abnormal_from_s": onset if math.isfinite(onset) else None,
                    "abnormal_to_s": end if math.isfinite(end) else None,
                    "auc": auc(series.score, series.label) if both else None,
                    "acc": accuracy(series.score, series.label, threshold)
                    if series.score.size
                    else None,
                    "threshold": threshold,
                    "detection_delay_s": delay,
                    "mean_theta_normal": mean_or_none(series.score[~series.label]),
                    "mean_theta_abnormal": mean_or_none(series.score[series.label]),
                }
            )
            curves[(i, j)] = (series, curve)
    return metrics, curves


def mean_or_none(values: NDArray[np.float64]) -> float | None:
    """Mean of a non-empty array, else None."""
    return float(np.mean(values)) if values.size else None
