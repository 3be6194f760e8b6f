"""Run-time estimate of how much noisier the sensors are than in training, without labels.

The MJPF's observation noise R is a multiple of the training one-step error variance, so a run
whose sensors are noisier than the training run's makes every normal sample look abnormal (θ
rises for all samples, the threshold set on normal data is exceeded everywhere). This module
measures the sensor noise the filter actually sees and returns a per-column variance ratio λ
by which the filter widens R (and the position noise Q adds in proportion to R).

Statistic: the second difference of the normalised observation,
``Δ²z_k = z_k − 2 z_{k−1} + z_{k−2}`` (three consecutive observed steps). For a smooth signal
sampled at 10 Hz it removes the motion (a linear trend exactly; a constant acceleration leaves
``a Δk²``, 4 mm at the carts' corner accelerations against a 4.9 cm noise term) and keeps the
noise: white noise of variance σ² gives ``Var Δ²z = 6 σ²``. The scale is a ratio of medians,

    λ_j = max(1, median_window((Δ²z_j)²) / median_train((Δ²z_j)²)),

with the training median stored in the model (``DBNModel.noise_reference``). A ratio of
medians of squares is exact for a scale family (noise n·s has median (n·s)² = s² × median n²),
does not assume Gaussian noise, and has a 50 % breakdown point: the emergency stop (≈ 8 s of
braking, standing and re-accelerating, where Δ² carries the manoeuvre) is ≈ 13 % of 60 s of
samples, which moves the median by a fraction of its sampling error instead of the ×2 it would
move a mean. λ is clipped at 1: the filter never becomes narrower than the likelihood the
calibration chose (a narrower R could also leave the pooled Q indefinite, see
:func:`agents.mjpf.shrink_cross_covariance`), so a run with the training noise filters exactly
as without the estimator up to the median's sampling noise above 1.

This is an innovation-free variant of adaptive noise estimation (Mehra 1972; Sage and Husa
1969): those estimate R from the filter's innovation covariance, C_y − H P⁻ Hᵀ, which for the
MJPF is not available, because its R is deliberately several times the actual one-step error
(so that normal θ sits at the paper's level) and the estimate would be negative. The ratio to
the training statistic keeps exactly that calibrated multiple.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

MIN_SAMPLES = 20
"""Second differences needed before λ departs from 1 (2 s at 10 Hz; the median of 20 squared
Gaussian values is within ≈ ±45 % of its limit at 2 standard errors)."""


def second_differences(z: FloatArray) -> FloatArray:
    """``z_k − 2 z_{k−1} + z_{k−2}`` of a (T, d) series, (T − 2, d); rows with NaN propagate."""
    arr = np.asarray(z, dtype=np.float64)
    return arr[2:] - 2.0 * arr[1:-1] + arr[:-2]


def noise_reference(z: FloatArray) -> FloatArray:
    """Median of the squared second differences of a normal (T, d) series, per column, (d,)."""
    diff = second_differences(z)
    diff = diff[np.all(np.isfinite(diff), axis=1)]
    if diff.shape[0] == 0:
        raise ValueError("expected at least three consecutive finite rows")
    return np.asarray(np.median(diff**2, axis=0), dtype=np.float64)


def column_median(rows: FloatArray) -> FloatArray:
    """Median of each row of a (d, n) array, (d,) — ``np.median(rows, axis=1)`` by one partition.

    ``np.median`` along an axis of a C-ordered (n, d) buffer is ≈ 8× slower at n = 2400.
    """
    n = rows.shape[1]
    half = n // 2
    if n % 2:
        return np.asarray(np.partition(rows, half, axis=1)[:, half], dtype=np.float64)
    part = np.partition(rows, (half - 1, half), axis=1)
    return np.asarray(0.5 * (part[:, half - 1] + part[:, half]), dtype=np.float64)


class NoiseScaleEstimator:
    """Windowed ratio-of-medians estimate of the sensor-noise variance ratio λ (see module).

    The window's median is kept incrementally: one sorted list per column, where each new
    squared second difference is inserted and the one leaving the window removed by bisection
    (O(log N) search, one short memmove), instead of a partition of the whole window after every
    sample. The median of a sorted list is the same float as the partition's (the middle
    element, or ``0.5 · (a + b)`` of the two middle ones), so λ is exactly that of
    :func:`column_median` over the window (tested against it on random data). A non-finite
    value (which would break the ordering of the lists) switches the estimator to the
    partition for the rest of its life.

    Parameters
    ----------
    reference : (d,) float array
        Median of the squared second differences on the training run (positive).
    window : int
        Second differences kept (the most recent ones), ≥ 1.
    min_samples : int
        λ stays 1 until this many second differences were seen (capped at ``window``).
    """

    def __init__(self, reference: FloatArray, window: int, min_samples: int = MIN_SAMPLES) -> None:
        ref = np.asarray(reference, dtype=np.float64)
        if ref.ndim != 1 or ref.size < 1 or np.any(~(ref > 0.0)):
            raise ValueError("expected a positive (d,) noise reference")
        if window < 1:
            raise ValueError(f"expected window >= 1, got {window}")
        self.reference = ref
        self._reference = ref.tolist()
        self.window = int(window)
        self.min_samples = min(int(min_samples), self.window)
        self._buffer = np.zeros((ref.size, self.window))  # (d, N): each column contiguous
        self._sorted: list[list[float]] | None = [[] for _ in range(ref.size)]
        """Each column's window values in ascending order (None once a non-finite one came)."""
        self._count = 0
        self._last: list[tuple[int, FloatArray]] = []
        self.scale: FloatArray = np.ones(ref.size)
        """Current λ per column, ≥ 1."""
        self.updates = 0
        """How many times :attr:`scale` was recomputed (a caller can skip work when unchanged)."""

    def push(self, step: int, z: FloatArray) -> FloatArray:
        """Add the observation of ``step`` (normalised, (d,)); returns the updated λ.

        A second difference is formed only from three consecutive steps; a gap (a lost
        sample) restarts the chain.
        """
        # d is a handful of columns: Python floats (the same IEEE operations as numpy's
        # element-wise ones, in the same order) cost less than a numpy call per operation
        zv = np.asarray(z, dtype=np.float64).tolist()
        self._last = [(s, v) for s, v in self._last if s >= step - 2]
        self._last.append((step, zv))
        if len(self._last) == 3 and self._last[0][0] == step - 2 and self._last[1][0] == step - 1:
            z1, z0 = self._last[1][1], self._last[0][1]
            diff = [c - 2.0 * b + a for c, b, a in zip(zv, z1, z0, strict=True)]
            squared = [v * v for v in diff]
            slot = self._count % self.window
            columns = self._sorted
            if columns is not None and not all(math.isfinite(v) for v in squared):
                columns = self._sorted = None
            if columns is not None:
                if self._count >= self.window:
                    for column, old in zip(columns, self._buffer[:, slot].tolist(), strict=True):
                        del column[bisect.bisect_left(column, old)]
                for column, value in zip(columns, squared, strict=True):
                    bisect.insort(column, value)
            self._buffer[:, slot] = squared
            self._count += 1
            n = min(self._count, self.window)
            if n >= self.min_samples:
                if columns is None:
                    ratio = column_median(self._buffer[:, :n]) / self.reference
                    self.scale = np.maximum(ratio, 1.0)
                else:
                    # max(r, 1.0) is np.maximum(r, 1.0) for the finite r of the sorted columns
                    half = n // 2
                    if n % 2:
                        med = [column[half] for column in columns]
                    else:
                        med = [0.5 * (column[half - 1] + column[half]) for column in columns]
                    values = [max(m / r, 1.0) for m, r in zip(med, self._reference, strict=True)]
                    self.scale = np.array(values)
                self.updates += 1
        return self.scale

    def _median(self, n: int) -> FloatArray:
        """Median of each column's window of ``n`` values, (d,) (as :func:`column_median`)."""
        if self._sorted is None:
            return column_median(self._buffer[:, :n])
        half = n // 2
        if n % 2:
            return np.array([column[half] for column in self._sorted])
        return np.array([0.5 * (column[half - 1] + column[half]) for column in self._sorted])
