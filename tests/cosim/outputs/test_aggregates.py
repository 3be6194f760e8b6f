"""Histogram percentiles against NumPy's exact ones; sparse sums against a dictionary."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from cosim.outputs.aggregates import histogram_percentiles
from cosim.outputs.sparse_sums import SparseSums

QS = tuple(np.linspace(0.0, 100.0, 41))


def hist(values: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    return np.unique(np.floor(values / width).astype(np.int64), return_counts=True)


def test_histogram_percentiles_are_within_half_a_bin() -> None:
    rng = np.random.default_rng(7)
    worst = 0.0
    for n, width in ((1, 1e-4), (2, 1e-4), (37, 1e-4), (5000, 1e-4), (5000, 1e-3)):
        values = rng.lognormal(np.log(1e-3), 0.8, n)
        bins, counts = hist(values, width)
        got = histogram_percentiles(bins, counts, QS, width, float(values.max()))
        err = np.abs(np.asarray(got) - np.percentile(values, QS)) / width
        assert err.max() <= 0.5 + 1e-9, (n, width, err.max())
        worst = max(worst, float(err.max()))
    assert worst > 0.3  # the bound is nearly reached: it is not loose


def test_histogram_percentiles_of_values_on_bin_centres_are_exact() -> None:
    width = 1e-5
    values = (np.array([3, 3, 4, 9, 9, 9, 12]) + 0.5) * width
    bins, counts = hist(values, width)
    got = histogram_percentiles(bins, counts, QS, width, float(values.max()))
    np.testing.assert_allclose(got, np.percentile(values, QS), rtol=1e-12)


def test_sparse_sums_and_maxima_equal_a_dictionary() -> None:
    rng = np.random.default_rng(3)
    sums, maxima = SparseSums(), SparseSums(np.float64, np.maximum)
    want_sum: dict[int, int] = defaultdict(int)
    want_max: dict[int, float] = {}
    for _ in range(20):
        keys = rng.integers(0, 50, rng.integers(0, 300)).astype(np.int64) * 1_000_003
        values = rng.integers(-5, 10, keys.size)
        floats = rng.normal(size=keys.size)
        sums.add(keys, values)
        maxima.add(keys, floats)
        for k, v, f in zip(keys.tolist(), values.tolist(), floats.tolist(), strict=True):
            want_sum[k] += v
            want_max[k] = max(want_max.get(k, -np.inf), f)
    assert sums.keys.tolist() == sorted(want_sum)
    assert sums.values.tolist() == [want_sum[k] for k in sorted(want_sum)]
    assert maxima.values.tolist() == [want_max[k] for k in sorted(want_max)]


def test_wilson_interval_equals_scipy_and_holds_the_estimate() -> None:
    from scipy.stats import binomtest

    from cosim.outputs.distance_stats import wilson_interval

    trials = np.array([1, 7, 40, 40, 40, 1000, 2400, 5880, 3])
    successes = np.array([0, 7, 0, 13, 40, 999, 1546, 5818, 1])
    lo, hi = wilson_interval(successes, trials)
    for k, n, a, b in zip(successes, trials, lo, hi, strict=True):
        ref = binomtest(int(k), int(n)).proportion_ci(0.95, method="wilson")
        assert a == pytest.approx(ref.low, abs=1e-12) and b == pytest.approx(ref.high, abs=1e-12)
        assert 0.0 <= a <= k / n <= b <= 1.0
    lo, hi = wilson_interval(np.array([0]), np.array([0]))
    assert np.isnan(lo[0]) and np.isnan(hi[0])
