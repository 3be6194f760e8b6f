"""Bhattacharyya / Hellinger closed forms against Monte-Carlo; symmetric KL."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from agents.abnormality import (
    Aggregate,
    aggregate,
    bhattacharyya_distance,
    hellinger_distance,
    symmetric_kl,
)


def _spd(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return scale * (a @ a.T / n + 0.2 * np.eye(n))


@pytest.mark.parametrize("dim", [1, 2, 4])
def test_bhattacharyya_coefficient_matches_monte_carlo(dim: int) -> None:
    rng = np.random.default_rng(dim)
    m1, m2 = rng.standard_normal(dim), rng.standard_normal(dim) * 0.7
    c1, c2 = _spd(rng, dim, 1.0), _spd(rng, dim, 0.6)
    bc = float(np.exp(-bhattacharyya_distance(m1, c1, m2, c2)))
    # BC = E_p[sqrt(q(x) / p(x))], x ~ p
    n = 200_000
    x = rng.multivariate_normal(m1, c1, size=n)
    ratio = np.sqrt(
        np.exp(multivariate_normal(m2, c2).logpdf(x) - multivariate_normal(m1, c1).logpdf(x))
    )
    estimate = ratio.mean()
    stderr = ratio.std() / np.sqrt(n)
    assert abs(bc - estimate) < 4 * stderr
    assert 0.0 < bc < 1.0


def test_hellinger_limits_and_range() -> None:
    rng = np.random.default_rng(5)
    c = _spd(rng, 3, 1.0)
    m = rng.standard_normal(3)
    assert hellinger_distance(m, c, m, c) == pytest.approx(0.0, abs=1e-7)
    assert hellinger_distance(m, c, m + 1e3, c) == pytest.approx(1.0, abs=1e-12)
    means1 = rng.standard_normal((500, 3)) * 3
    means2 = rng.standard_normal((500, 3)) * 3
    covs1 = np.stack([_spd(rng, 3, s) for s in rng.uniform(0.01, 5, 500)])
    covs2 = np.stack([_spd(rng, 3, s) for s in rng.uniform(0.01, 5, 500)])
    theta = hellinger_distance(means1, covs1, means2, covs2)
    assert theta.shape == (500,)
    assert np.all((theta >= 0.0) & (theta <= 1.0))
    # symmetric in its arguments and growing with the separation
    np.testing.assert_allclose(theta, hellinger_distance(means2, covs2, means1, covs1), atol=1e-12)
    seps = np.array([0.0, 0.5, 1.0, 2.0, 4.0])
    grow = hellinger_distance(
        np.zeros((5, 1)), np.ones((5, 1, 1)), seps[:, None], np.ones((5, 1, 1))
    )
    assert np.all(np.diff(grow) > 0)
    # 1-D closed form: BC = sqrt(2 s1 s2 / (s1² + s2²)) exp(-Δ² / (4 (s1² + s2²)))
    s1, s2, delta = 0.7, 1.3, 0.9
    bc = np.sqrt(2 * s1 * s2 / (s1**2 + s2**2)) * np.exp(-(delta**2) / (4 * (s1**2 + s2**2)))
    got = hellinger_distance(
        np.array([0.0]), np.array([[s1**2]]), np.array([delta]), np.array([[s2**2]])
    )
    assert float(got) == pytest.approx(np.sqrt(1 - bc), rel=1e-12)


def test_aggregate_methods() -> None:
    theta = np.array([0.1, 0.5, 0.9])
    w = np.array([0.5, 0.25, 0.25])
    assert aggregate(theta, w, Aggregate.WEIGHTED_MEAN) == pytest.approx(0.4)
    assert aggregate(theta, w, Aggregate.MINIMUM) == pytest.approx(0.1)


def test_symmetric_kl() -> None:
    rng = np.random.default_rng(6)
    p = rng.dirichlet(np.ones(20))
    q = rng.dirichlet(np.ones(20))
    assert symmetric_kl(p, p) == pytest.approx(0.0, abs=1e-15)
    expected = np.sum(p * np.log(p / q)) + np.sum(q * np.log(q / p))
    assert symmetric_kl(p, q, smoothing=1e-12) == pytest.approx(expected, rel=1e-6)
    assert symmetric_kl(p, q) == pytest.approx(symmetric_kl(q, p), rel=1e-12)
    # disjoint supports stay finite thanks to the smoothing
    a = np.array([1.0, 0.0])
    b = np.array([0.0, 1.0])
    assert np.isfinite(symmetric_kl(a, b)) and symmetric_kl(a, b) > 10
