"""Batched Kalman steps against filterpy, and the position-block update against the full one."""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

from agents import kalman


def _spd(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return scale * (a @ a.T / n + 0.1 * np.eye(n))


def test_predict_update_match_filterpy_over_long_sequence() -> None:
    rng = np.random.default_rng(0)
    n, m, steps = 6, 3, 2000
    f_mat = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    f_mat /= max(1.0, np.max(np.abs(np.linalg.eigvals(f_mat))))
    h_mat = rng.standard_normal((m, n))
    q_mat = _spd(rng, n, 0.01)
    r_mat = _spd(rng, m, 0.1)
    ref = KalmanFilter(dim_x=n, dim_z=m)
    ref.F, ref.H, ref.Q, ref.R = f_mat, h_mat, q_mat, r_mat
    ref.x = rng.standard_normal(n)
    ref.P = _spd(rng, n, 1.0)
    mean, cov = ref.x.copy(), ref.P.copy()
    for _ in range(steps):
        u = 0.1 * rng.standard_normal(n)
        z = rng.standard_normal(m)
        ref.predict(u=u, B=np.eye(n))
        mean, cov = kalman.predict(mean, cov, f_mat, q_mat, offset=u)
        np.testing.assert_allclose(mean, ref.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(cov, ref.P, rtol=0, atol=1e-9)
        ref.update(z)  # filterpy's update is the Joseph form
        mean, cov, loglik = kalman.update(mean, cov, z, h_mat, r_mat)
        np.testing.assert_allclose(mean, ref.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(cov, ref.P, rtol=0, atol=1e-9)
        np.testing.assert_allclose(loglik, ref.log_likelihood, rtol=1e-9, atol=1e-9)


def test_batched_update_equals_per_item_loop() -> None:
    rng = np.random.default_rng(1)
    n, m, batch = 4, 2, 7
    h_mat = rng.standard_normal((m, n))
    r_mat = _spd(rng, m, 0.2)
    means = rng.standard_normal((batch, n))
    covs = np.stack([_spd(rng, n, 1.0) for _ in range(batch)])
    zs = rng.standard_normal((batch, m))
    bm, bc, bl = kalman.update(means, covs, zs, h_mat, r_mat)
    for i in range(batch):
        im, ic, il = kalman.update(means[i], covs[i], zs[i], h_mat, r_mat)
        np.testing.assert_allclose(bm[i], im, atol=1e-12)
        np.testing.assert_allclose(bc[i], ic, atol=1e-12)
        np.testing.assert_allclose(bl[i], il, atol=1e-12)


def test_position_block_update_is_the_full_joseph_update() -> None:
    rng = np.random.default_rng(2)
    d, batch = 4, 5
    h_mat = np.hstack([np.eye(d), np.zeros((d, d))])
    r_mat = np.diag(rng.uniform(0.01, 0.1, d))
    covs = np.stack([_spd(rng, 2 * d, 0.5) for _ in range(batch)])
    full = kalman.covariance_update(covs, h_mat, r_mat)
    part = kalman.joseph_position_update(covs[:, :d, :d], r_mat)
    np.testing.assert_allclose(part.posterior_pp, full.posterior_cov[:, :d, :d], atol=1e-12)
    np.testing.assert_allclose(part.gain, full.gain[:, :d, :], atol=1e-12)
    rate_gain = covs[:, d:, :d] @ part.innovation_precision
    np.testing.assert_allclose(rate_gain, full.gain[:, d:, :], atol=1e-12)
    np.testing.assert_allclose(part.innovation_logdet, full.innovation_logdet, atol=1e-12)
    np.testing.assert_allclose(part.prior_logdet, np.linalg.slogdet(covs[:, :d, :d])[1], atol=1e-12)
