"""Min-max normalisation learned on training data and generalised states (eq1-eq2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents.learning.errors import LearningError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Bounds:
    """Per-column bounds mapping raw observations to [0, 1].

    Attributes
    ----------
    low : (d,) float array
        Per-column minimum of the training data, raw units.
    span : (d,) float array
        Per-column ``max - min`` of the training data, raw units; a constant column gets
        span 1 so it maps to 0 without dividing by zero.
    """

    low: FloatArray
    span: FloatArray

    def normalise(self, values: FloatArray) -> FloatArray:
        """Map raw values (..., d) to normalised units: ``(values - low) / span``."""
        return (np.asarray(values, dtype=np.float64) - self.low) / self.span

    def denormalise(self, values: FloatArray) -> FloatArray:
        """Map normalised values (..., d) back to raw units."""
        return np.asarray(values, dtype=np.float64) * self.span + self.low

    def denormalise_rate(self, rates: FloatArray) -> FloatArray:
        """Map normalised rates (..., d), 1/s, to raw units per second."""
        return np.asarray(rates, dtype=np.float64) * self.span


def fit_bounds(observations: FloatArray, constant_tol: float = 1e-12) -> Bounds:
    """Learn per-column min/max bounds.

    Parameters
    ----------
    observations : (T, d) float array
        Raw training observations, no NaN.
    constant_tol : float
        A column whose span is at most this (raw units) is treated as constant (span 1).

    Returns
    -------
    Bounds
    """
    data = check_observations(observations)
    low = data.min(axis=0)
    span = data.max(axis=0) - low
    span = np.where(span > constant_tol, span, 1.0)
    return Bounds(low=low, span=span)


def check_observations(observations: FloatArray, min_rows: int = 2) -> FloatArray:
    """Return ``observations`` as a finite (T, d) float64 array or raise :class:`LearningError`."""
    data = np.asarray(observations, dtype=np.float64)
    if data.ndim != 2 or data.shape[0] < min_rows or data.shape[1] < 1:
        raise LearningError(
            f"expected a (T, d) array with T >= {min_rows} and d >= 1, got shape {data.shape}"
        )
    if not np.all(np.isfinite(data)):
        raise LearningError("expected finite training observations (no NaN or inf)")
    return data


def generalised_states(states: FloatArray, dt_s: float) -> FloatArray:
    """Generalised states [X, Ẋ] with the backward difference of eq2.

    Parameters
    ----------
    states : (T, d) float array
        State sequence at a uniform sampling period.
    dt_s : float
        Sampling period, s.

    Returns
    -------
    (T - 1, 2d) float array
        Row k is ``[X_{k+1}, (X_{k+1} - X_k) / dt_s]``: the first sample has no derivative.
    """
    if not dt_s > 0.0:
        raise LearningError(f"expected a positive sampling period dt_s, got {dt_s}")
    rates = np.diff(states, axis=0) / dt_s
    return np.hstack([states[1:], rates])
