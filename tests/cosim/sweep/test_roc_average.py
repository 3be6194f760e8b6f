"""Vertical averaging of ROC curves: TPR at a common FPR grid, equal to a straightforward loop."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cosim.sweep.roc import FPR_GRID, tpr_at, vertical_average


def tpr_at_loop(fpr: np.ndarray, tpr: np.ndarray, f: float) -> float:
    """Reference: walk the curve's segments; at an FPR with several points take the top one."""
    at = [t for x, t in zip(fpr, tpr, strict=True) if x == f]
    if at:
        return max(at)
    points = list(zip(fpr, tpr, strict=True))
    for (x0, t0), (x1, t1) in itertools.pairwise(points):
        if x0 < f < x1:
            return t0 + (f - x0) / (x1 - x0) * (t1 - t0)
    raise AssertionError("f outside the curve")


def random_curve(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A ROC curve from random scores, with ties (so it has vertical and diagonal segments)."""
    labels = rng.random(60) < 0.3
    scores = np.round(rng.random(60) + 0.3 * labels, 1)
    thresholds = np.concatenate([[np.inf], np.unique(scores)[::-1]])
    fpr = np.array([(scores[~labels] >= t).mean() for t in thresholds])
    tpr = np.array([(scores[labels] >= t).mean() for t in thresholds])
    return fpr, tpr


def test_tpr_at_equals_the_loop_version() -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        fpr, tpr = random_curve(rng)
        grid = np.unique(np.concatenate([FPR_GRID, fpr]))
        expected = [tpr_at_loop(fpr, tpr, f) for f in grid]
        np.testing.assert_allclose(tpr_at(fpr, tpr, grid), expected, atol=1e-12)


def test_vertical_average_of_two_known_curves() -> None:
    # A: straight up to TPR 1 at FPR 0 (perfect); B: the diagonal. Mean TPR = (1 + f) / 2.
    perfect = (np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0]))
    chance = (np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    mean = vertical_average([perfect, chance])
    np.testing.assert_allclose(mean, (1.0 + FPR_GRID) / 2.0, atol=1e-12)
    assert np.trapezoid(mean, FPR_GRID) == pytest.approx(0.75, abs=1e-9)
    assert np.isnan(vertical_average([])).all()
