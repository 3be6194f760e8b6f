"""Score series per (observer, observed) pair from a run's records; metrics come from agents.

This module only maps records onto series; every detection figure is computed by
:func:`agents.evaluation.detection_metrics` (the one home of the metrics).

The score of observer *i* for sample *k* of vehicle *j* is the θ its view of *j* had for step
*k* — computed by its filter from the delivered frame, or adopted from an abnormality frame. For
a step it never got evidence for (the frame was lost) the observer still holds its previous
value, so losses cost detection quality as they would in a vehicle; before its first evidence the
score is 0. Labels are *j*'s ground truth at its sample *k*. The detection time of a sample is
when the observer had its θ (the frame's arrival; the sample's own time when it was held).

Lost-sample policies (how a sample without evidence is scored, :data:`LOST_SAMPLE_POLICIES`):
``hold`` keeps the last θ (the default, above), ``drop`` leaves the sample out of scoring and
``zero`` scores it θ = 0. All three come from the same records, so ``summary.json`` reports
them side by side for every pair.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.evaluation import RocCurve, detection_metrics, evaluation_window, roc_curve
from cosim.awareness.views import ViewSource

LOST_SAMPLE_POLICIES = ("hold", "drop", "zero")
"""Scoring-only policies for samples the observer never got evidence for."""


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
    known_s: NDArray[np.float64]
    """When the observer had the score of each sample (arrival, or the sample time if held)."""

    def with_policy(self, policy: str) -> PairSeries:
        """The series scored under a lost-sample policy (``hold`` is how it is built).

        ``zero_observation`` is applied live by the bank (the filter saw all-zero observations
        for lost samples, so they have θ); the series is then scored as built.
        """
        if policy in ("hold", "zero_observation"):
            return self
        if policy == "zero":
            score = np.where(self.evidence, self.score, 0.0)
            return PairSeries(
                self.observer,
                self.observed,
                self.time_s,
                score,
                self.label,
                self.evidence,
                self.known_s,
            )
        if policy == "drop":
            keep = self.evidence
            return PairSeries(
                self.observer,
                self.observed,
                self.time_s[keep],
                self.score[keep],
                self.label[keep],
                self.evidence[keep],
                self.known_s[keep],
            )
        raise ValueError(f"expected a lost-sample policy in {LOST_SAMPLE_POLICIES}, got {policy!r}")

    def window(self, n_samples: int) -> PairSeries:
        """The ``n_samples`` centred on the abnormal interval (0: all), see evaluation_window."""
        part = evaluation_window(self.label, n_samples)
        return PairSeries(
            self.observer,
            self.observed,
            self.time_s[part],
            self.score[part],
            self.label[part],
            self.evidence[part],
            self.known_s[part],
        )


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
    seen_s = views["time_s"][rows]
    score_at = np.full(k_grid.size, np.nan)
    known_s = np.asarray(time_s, dtype=np.float64).copy()
    inside = (steps >= 0) & (steps < k_grid.size)
    score_at[steps[inside]] = theta[inside]
    known_s[steps[inside]] = np.maximum(seen_s[inside], time_s[steps[inside]])
    evidence = np.isfinite(score_at)
    held = hold_last(score_at, initial=0.0)
    return PairSeries(observer, observed, time_s, held, label.astype(bool), evidence, known_s)


def hold_last(values: NDArray[np.float64], initial: float) -> NDArray[np.float64]:
    """Replace each NaN by the last finite value before it (``initial`` before the first)."""
    finite = np.isfinite(values)
    index = np.where(finite, np.arange(values.size), -1)
    np.maximum.accumulate(index, out=index)
    out = np.where(index >= 0, values[np.maximum(index, 0)], initial)
    return out.astype(np.float64)


def evaluate_pairs(
    views: Mapping[str, NDArray[Any]],
    samples: Mapping[str, NDArray[Any]],
    names: Sequence[str],
    thresholds: Sequence[float],
    *,
    consecutive: int = 1,
    window: int = 0,
    policy: str = "hold",
    pairs: Sequence[tuple[int, int]] | None = None,
    live: bool = False,
) -> tuple[list[dict[str, Any]], dict[tuple[int, int], tuple[PairSeries, RocCurve | None]]]:
    """Detection metrics for every (observer, observed) pair.

    Parameters
    ----------
    views, samples : column tables of the run (θ log, sample trace)
    names : vehicle names
    thresholds : one operating threshold per observed vehicle
    consecutive : samples at or above the threshold that make a detection (m)
    window : samples scored around the abnormal interval (0: the whole run)
    policy : the lost-sample policy of the main figures; every policy of
        :data:`LOST_SAMPLE_POLICIES` is also reported under ``lost_sample_policies``
    pairs : (observer, observed) index pairs to evaluate (default: all n × n, in order)
    live : the observers applied ``policy`` as the run went (:mod:`cosim.awareness.gaps`):
        the records carry its θ for lost samples, a sample without θ is one it dropped, and
        ``lost_sample_policies`` reports that policy only; the evidence ratio leaves out the
        policy's rows

    Returns
    -------
    list of dict
        One entry per pair for ``summary.json``: the figures of
        :func:`agents.evaluation.detection_metrics`, the threshold used, evidence ratio, and
        the observed vehicle's abnormal interval.
    dict
        The (windowed) series and ROC curve per pair (None where labels are all one class).
    """
    metrics: list[dict[str, Any]] = []
    curves: dict[tuple[int, int], tuple[PairSeries, RocCurve | None]] = {}
    n = len(names)
    wanted = [(i, j) for i in range(n) for j in range(n)] if pairs is None else pairs
    for i, j in wanted:
        held = pair_series(views, samples, i, j).window(window)
        series = held.with_policy("drop" if live else policy)
        evidence = pair_series(real_rows(views), samples, i, j).window(window).evidence
        both = 0 < int(series.label.sum()) < series.label.size
        curve = roc_curve(series.score, series.label) if both else None
        entry: dict[str, Any] = {
            "observer": names[i],
            "observed": names[j],
            "samples": int(series.score.size),
            "evidence_ratio": float(evidence.mean()) if evidence.size else 0.0,
            "abnormal_samples": int(series.label.sum()),
            "abnormal_from_s": float(series.time_s[series.label].min())
            if series.label.any()
            else None,
            "abnormal_to_s": float(series.time_s[series.label].max())
            if series.label.any()
            else None,
            "threshold": float(thresholds[j]),
            "detection_samples": consecutive,
            "lost_sample_policy": policy,
        }
        if series.score.size:
            entry.update(
                detection_metrics(
                    series.time_s,
                    series.score,
                    series.label,
                    float(thresholds[j]),
                    consecutive,
                    series.known_s,
                )
            )
            entry["lost_sample_policies"] = {
                name: policy_figures(held.with_policy(name), float(thresholds[j]), consecutive)
                for name in LOST_SAMPLE_POLICIES
            }
            if live:
                entry["lost_sample_policies"] = {
                    policy: policy_figures(series, float(thresholds[j]), consecutive)
                }
        metrics.append(entry)
        curves[(i, j)] = (series, curve)
    return metrics, curves


def real_rows(views: Mapping[str, NDArray[Any]]) -> Mapping[str, NDArray[Any]]:
    """The θ log without the rows a live lost-sample policy reported (source ``GAP_FILLED``)."""
    if "source" not in views:
        return views
    keep = views["source"] != ViewSource.GAP_FILLED
    return {name: column[keep] for name, column in views.items()}


POLICY_FIGURES = ("auc", "acc", "balanced_accuracy", "tpr_at_fpr_0.05", "detection_delay_s")
"""The figures reported per lost-sample policy."""


def policy_figures(series: PairSeries, threshold: float, consecutive: int) -> dict[str, Any]:
    """The main detection figures of a series scored under one policy (None when empty)."""
    if series.score.size == 0:
        return dict.fromkeys(POLICY_FIGURES)
    figures = detection_metrics(
        series.time_s, series.score, series.label, threshold, consecutive, series.known_s
    )
    return {key: figures[key] for key in POLICY_FIGURES}
