"""The run-time sensor-noise estimate (agents.noise_scale) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from agents.mjpf import MJPF, NOISE_SCALE_TOLERANCE, MJPFConfig
from agents.noise_scale import (
    NoiseScaleEstimator,
    column_median,
    noise_reference,
    second_differences,
)
from tests.agents.learning.synthetic import standard_scenario

MEDIAN_CHI2_1 = float(stats.chi2.ppf(0.5, 1))
"""Median of a squared standard normal (0.4549)."""


def relative_median_se(n: int) -> float:
    """Relative standard error of the median of n squared N(0, 1) values (independent draws).

    Asymptotically SE = 1 / (2 f(m) √n) with f the χ²₁ density at its median m.
    """
    return 1.0 / (2.0 * float(stats.chi2.pdf(MEDIAN_CHI2_1, 1)) * np.sqrt(n)) / MEDIAN_CHI2_1


def test_reference_of_white_noise_is_six_sigma_squared_times_the_chi2_median() -> None:
    rng = np.random.default_rng(3)
    n, sigma = 200_000, np.array([0.5, 2.0])
    z = rng.normal(0.0, sigma, size=(n, 2))
    want = 6.0 * sigma**2 * MEDIAN_CHI2_1
    # Δ²z is MA(2) (lag correlations -2/3, 1/6): the median's error is larger than for
    # independent draws, by less than the factor 2 allowed here on top of 4 standard errors
    tol = 4.0 * 2.0 * relative_median_se(n)
    np.testing.assert_allclose(noise_reference(z), want, rtol=tol)


def test_second_differences_remove_a_linear_trend_exactly() -> None:
    rng = np.random.default_rng(4)
    noise = rng.normal(0.0, 0.1, size=(500, 3))
    k = np.arange(500, dtype=np.float64)[:, None]
    trend = 5.0 + np.array([0.3, -2.0, 7.0]) * k
    diffs = second_differences(noise + trend)
    np.testing.assert_allclose(diffs, second_differences(noise), atol=1e-9)
    np.testing.assert_allclose(noise_reference(noise + trend), noise_reference(noise), rtol=1e-6)


def test_ratio_of_medians_is_exact_for_a_scaled_copy_of_the_reference_series() -> None:
    rng = np.random.default_rng(5)
    z = rng.normal(0.0, 1.0, size=(400, 2))
    est = NoiseScaleEstimator(noise_reference(z), window=1000)
    for k, row in enumerate(3.0 * z):
        scale = est.push(k, row)
    np.testing.assert_allclose(scale, 9.0, rtol=1e-12)


def test_estimator_equals_a_brute_force_windowed_median() -> None:
    rng = np.random.default_rng(6)
    ref = np.array([0.2, 0.05])
    z = rng.normal(0.0, [1.0, 0.1], size=(300, 2))
    observed = rng.random(300) > 0.1  # lost samples break the chain of second differences
    est = NoiseScaleEstimator(ref, window=40, min_samples=10)
    kept: list[np.ndarray] = []
    for k in range(300):
        if not observed[k]:
            continue
        scale = est.push(k, z[k])
        if k >= 2 and observed[k - 1] and observed[k - 2]:
            kept.append((z[k] - 2.0 * z[k - 1] + z[k - 2]) ** 2)
        if len(kept) >= 10:
            want = np.maximum(np.median(np.array(kept[-40:]), axis=0) / ref, 1.0)
        else:
            want = np.ones(2)
        np.testing.assert_allclose(scale, want, rtol=1e-12)


def test_doubled_noise_gives_four_and_less_noise_stays_at_one() -> None:
    rng = np.random.default_rng(7)
    sigma = np.array([0.02, 0.003, 10.0])
    ref = noise_reference(rng.normal(0.0, sigma, size=(100_000, 3)))
    window = 2400
    for factor, want in ((2.0, 4.0), (0.5, 1.0)):
        est = NoiseScaleEstimator(ref, window=window)
        run = rng.normal(0.0, factor * sigma, size=(window + 2, 3))
        for k, row in enumerate(run):
            scale = est.push(k, row)
        tol = 4.0 * 2.0 * relative_median_se(window)
        np.testing.assert_allclose(scale, want, rtol=tol)


def test_a_contaminated_window_moves_the_median_by_the_quantile_shift_only() -> None:
    """A fraction p of huge second differences (the manoeuvre) shifts the median to the
    0.5 / (1 - p) quantile of the clean ones: a closed form, far below a mean's shift."""
    rng = np.random.default_rng(8)
    n, p = 3000, 0.13
    ref = np.array([6.0 * MEDIAN_CHI2_1])  # white noise of unit variance
    est = NoiseScaleEstimator(ref, window=n)
    diffs = rng.normal(0.0, 1.0, size=n) * np.sqrt(6.0)
    diffs[rng.random(n) < p] = 1e3
    # feed the second differences through observations that produce exactly them
    z = np.zeros(n + 2)
    for k in range(2, n + 2):
        z[k] = diffs[k - 2] + 2.0 * z[k - 1] - z[k - 2]
    for k in range(n + 2):
        scale = est.push(k, z[k : k + 1])
    want = float(stats.chi2.ppf(0.5 / (1.0 - p), 1)) / MEDIAN_CHI2_1
    assert scale[0] == pytest.approx(want, rel=4.0 * relative_median_se(n) * 1.5)
    assert scale[0] < 1.5  # a mean of the squares would be ≈ p · 1e6 / 6


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match="positive"):
        NoiseScaleEstimator(np.array([0.0, 1.0]), window=10)
    with pytest.raises(ValueError, match="window"):
        NoiseScaleEstimator(np.array([1.0]), window=0)
    with pytest.raises(ValueError, match="three"):
        noise_reference(np.zeros((2, 1)))


def test_column_median_equals_numpys_median() -> None:
    rng = np.random.default_rng(9)
    for n in (1, 2, 5, 6, 2400, 2401):
        rows = rng.random((3, n))
        np.testing.assert_array_equal(column_median(rows), np.median(rows, axis=1))


def test_the_mjpf_widens_r_and_q_by_the_estimated_ratio() -> None:
    """Twice the synthetic carts' sensor-noise variance: λ near 2 on the noise-dominated x, y; the
    filter's R is λ · R₀ and Q's position diagonal grows by (λ − 1) · R₀ / 2, λ within the
    rebuild tolerance of the estimate."""
    sc = standard_scenario()
    model = sc.model
    obs = sc.normal_lap.observations
    rng = np.random.default_rng(10)
    # the carts' noise is 2 cm / 3 mrad / 3 W: adding as much again doubles its variance
    noisy = obs + rng.normal(0.0, [0.02, 0.02, 0.003, 3.0], size=obs.shape)
    filt = MJPF(model, 30, np.random.default_rng(11), MJPFConfig(noise_window=2400))
    base = MJPF(model, 30, np.random.default_rng(11), MJPFConfig(noise_window=0))
    for z in noisy:
        filt.step(z)
    assert filt._noise is not None
    np.testing.assert_allclose(filt.noise_scale, filt._noise.scale, rtol=NOISE_SCALE_TOLERANCE)
    np.testing.assert_allclose(np.diag(filt.obs_cov), filt.noise_scale * np.diag(base.obs_cov))
    d = model.n_columns
    grow = np.diagonal(filt.process_cov[:, :d, :d] - base.process_cov[:, :d, :d], axis1=1, axis2=2)
    want = (filt.noise_scale - 1.0) * 0.5 * np.diag(base.obs_cov)
    np.testing.assert_allclose(grow, np.broadcast_to(want, grow.shape), rtol=1e-9)
    # x, y: the synthetic one-step errors are noise (2 cm); √(1 + 1) σ noise → λ ≈ 2
    assert np.all((filt.noise_scale[:2] > 1.6) & (filt.noise_scale[:2] < 2.5))
