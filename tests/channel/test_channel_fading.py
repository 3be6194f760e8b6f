"""Fading draws: moments, distributions, determinism and independence between links.

Tolerances are 4.5 standard errors of the sample statistic (from the model's own higher
moments), so a correct model fails a check with probability < 1e-5 per check.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from channel.errors import ChannelParameterError
from channel.fading import NakagamiFading, NoFading, RayleighFading, RicianFading

N_DRAWS = 200_000
Z = 4.5


def rician_raw_moment(k: float, order: int) -> float:
    """E[ζ^order] for ζ = X / (2(K+1)), X ~ noncentral χ²(2, 2K)."""
    return float(stats.ncx2.moment(order, 2, 2 * k)) / (2 * (k + 1)) ** order


def nakagami_raw_moment(m: float, order: int) -> float:
    """E[ζ^order] for ζ ~ Gamma(m, 1/m)."""
    return math.exp(math.lgamma(m + order) - math.lgamma(m)) / m**order


def assert_mean_within(sample: np.ndarray, mean: float, second: float) -> None:
    """Sample mean equals ``mean`` within Z standard errors (variance ``second − mean²``)."""
    se = math.sqrt((second - mean**2) / sample.size)
    assert abs(sample.mean() - mean) < Z * se, (sample.mean(), mean, se)


@pytest.mark.parametrize("k", [0.0, 1.8, 2.6, 3.0, 10.0])
def test_rician_first_and_second_moments(k: float) -> None:
    zeta = RicianFading(k_factor=k).power_gain(np.random.default_rng(11), N_DRAWS)
    e2 = (2 + 4 * k + k**2) / (k + 1) ** 2
    assert rician_raw_moment(k, 2) == pytest.approx(e2, rel=1e-12)
    assert_mean_within(zeta, 1.0, e2)
    assert_mean_within(zeta**2, e2, rician_raw_moment(k, 4))
    assert zeta.min() >= 0.0


@pytest.mark.parametrize("m", [0.5, 1.0, 1.704, 2.286, 5.0])
def test_nakagami_first_and_second_moments(m: float) -> None:
    zeta = NakagamiFading(m=m).power_gain(np.random.default_rng(12), N_DRAWS)
    e2 = 1.0 + 1.0 / m
    assert nakagami_raw_moment(m, 2) == pytest.approx(e2, rel=1e-12)
    assert_mean_within(zeta, 1.0, e2)
    assert_mean_within(zeta**2, e2, nakagami_raw_moment(m, 4))


@pytest.mark.parametrize("k", [1.0, 3.0])
def test_rician_is_the_exact_noncentral_chi_square_not_nakagami(k: float) -> None:
    zeta = RicianFading(k_factor=k).power_gain(np.random.default_rng(13), 50_000)
    exact = stats.ncx2(2, 2 * k, scale=1 / (2 * (k + 1)))
    assert stats.kstest(zeta, exact.cdf).pvalue > 1e-3
    m = (k + 1) ** 2 / (2 * k + 1)
    approximation = stats.gamma(m, scale=1 / m)
    # The Nakagami approximation is rejected outright with this many draws.
    assert stats.kstest(zeta, approximation.cdf).pvalue < 1e-6


def test_rayleigh_rician_k0_and_nakagami_m1_are_the_same_exponential() -> None:
    n = 50_000
    samples = {
        "rayleigh": RayleighFading().power_gain(np.random.default_rng(1), n),
        "rician0": RicianFading(k_factor=0.0).power_gain(np.random.default_rng(2), n),
        "nakagami1": NakagamiFading(m=1.0).power_gain(np.random.default_rng(3), n),
    }
    for zeta in samples.values():
        assert stats.kstest(zeta, stats.expon.cdf).pvalue > 1e-3
    names = list(samples)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            assert stats.ks_2samp(samples[a], samples[b]).pvalue > 1e-3, (a, b)


def test_no_fading_is_unit_and_leaves_the_stream_untouched() -> None:
    rng = np.random.default_rng(5)
    before = rng.bit_generator.state
    np.testing.assert_array_equal(NoFading().power_gain(rng, 7), np.ones(7))
    assert rng.bit_generator.state == before


@pytest.mark.parametrize(
    "model", [RayleighFading(), RicianFading(k_factor=2.6), NakagamiFading(m=1.7)]
)
def test_same_seed_gives_identical_draws(model: object) -> None:
    a = model.power_gain(np.random.default_rng(2024), 1000)  # type: ignore[attr-defined]
    b = model.power_gain(np.random.default_rng(2024), 1000)  # type: ignore[attr-defined]
    np.testing.assert_array_equal(a, b)
    c = model.power_gain(np.random.default_rng(2025), 1000)  # type: ignore[attr-defined]
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("model", [RicianFading(k_factor=3.0), NakagamiFading(m=2.0)])
def test_links_from_spawned_generators_are_uncorrelated(model: object) -> None:
    n = 100_000
    links = [np.random.default_rng(s) for s in np.random.SeedSequence(77).spawn(4)]
    draws = np.array([model.power_gain(g, n) for g in links])  # type: ignore[attr-defined]
    corr = np.corrcoef(draws)
    off_diagonal = corr[~np.eye(4, dtype=bool)]
    # Sample correlation of independent series has standard error ≈ 1/√n.
    assert np.abs(off_diagonal).max() < Z / math.sqrt(n)
    # Successive frames on one link are independent too (lag-1 autocorrelation).
    lag1 = np.corrcoef(draws[0, :-1], draws[0, 1:])[0, 1]
    assert abs(lag1) < Z / math.sqrt(n)


@pytest.mark.parametrize(
    ("factory", "key", "expected"),
    [
        (lambda: RicianFading(k_factor=-0.1), "k_factor", "≥ 0"),
        (lambda: RicianFading(k_factor=float("nan")), "k_factor", "≥ 0"),
        (lambda: NakagamiFading(m=0.49), "m", "≥ 0.5"),
        (lambda: NakagamiFading(m=float("inf")), "m", "≥ 0.5"),
    ],
)
def test_bad_fading_parameters_raise(factory: object, key: str, expected: str) -> None:
    with pytest.raises(ChannelParameterError) as info:
        factory()  # type: ignore[operator]
    ((got_key, message),) = info.value.problems
    assert got_key == key
    assert expected in message
