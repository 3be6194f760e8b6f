"""The vectorised MJPF equals a straightforward per-particle loop on the same rng stream."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from agents.abnormality import Aggregate, hellinger_distance
from agents.learning import DBNModel
from agents.mjpf import MJPF, MJPFConfig, PositionNoise
from tests.agents.learning.synthetic import standard_scenario


class LoopMJPF:
    """One full 2d-dimensional Kalman filter per particle, written out step by step."""

    def __init__(self, filt: MJPF) -> None:
        model: DBNModel = filt.model
        d = model.n_columns
        self.model, self.d, self.n = model, d, filt.n_particles
        self.rng = copy.deepcopy(filt.rng)
        self.q = filt.process_cov
        self.r = filt.obs_cov
        self.threshold = filt.config.resample_threshold
        self.eps = filt.config.jump_probability
        self.smoothing = filt.config.kl_smoothing
        self.a = np.zeros((2 * d, 2 * d))
        self.a[:d, :d] = np.eye(d)
        self.b = np.vstack([np.eye(d) * model.dt_s, np.eye(d)])
        self.h = np.hstack([np.eye(d), np.zeros((d, d))])
        self.words = [int(w) for w in filt.words]
        self.means = [m.copy() for m in filt.means]
        # the rate block of P is never used by the eq5 dynamics: any value must do
        p0 = np.eye(2 * d) * 123.0
        p0[:d, :d] = filt.obs_cov
        self.covs = [p0.copy() for _ in range(self.n)]
        self.log_w = [float(np.log(w)) for w in filt.weights]

    def _support(self, zn: np.ndarray) -> np.ndarray:
        m = self.model
        log_prior = np.log(m.word_counts / m.word_counts.sum())
        letter_ll = [
            multivariate_normal(m.state_means[s], m.state_covs[s] + self.r).logpdf(zn)
            for s in range(m.state_means.shape[0])
        ]
        ll = np.array([letter_ll[s] for s in m.word_state_letter])
        p = np.exp(ll + log_prior - np.max(ll + log_prior))
        return p / p.sum()

    def step(self, z: np.ndarray | None) -> dict[str, float | np.ndarray]:
        m, d, n = self.model, self.d, self.n
        u = self.rng.random(n)
        w_prior = np.exp(np.array(self.log_w))
        new_words, prior_means, prior_covs = [], [], []
        prior = m.word_counts / m.word_counts.sum()
        for i in range(n):
            if u[i] < self.eps:  # jump: a word drawn from the training frequencies
                cdf = np.cumsum(prior)
                cdf[-1] = 1.0
                w_new = int(min(np.searchsorted(cdf, u[i] / self.eps, side="right"), m.n_words - 1))
            else:
                row = m.transition[self.words[i]]
                nz = np.flatnonzero(row)
                cdf = np.cumsum(row[nz])
                cdf[-1] = 1.0
                v = (u[i] - self.eps) / (1.0 - self.eps)
                w_new = int(nz[min(np.searchsorted(cdf, v, side="right"), nz.size - 1)])
            new_words.append(w_new)
            prior_means.append(self.a @ self.means[i] + self.b @ m.word_control[w_new])
            prior_covs.append(self.a @ self.covs[i] @ self.a.T + self.q[w_new])
        predicted = sum(w_prior[i] * prior_means[i] for i in range(n))
        out: dict[str, float | np.ndarray] = {"predicted": predicted}
        if z is None:
            self.words, self.means, self.covs = new_words, prior_means, prior_covs
            out.update(updated=predicted, theta=np.nan, discrete=np.nan, resampled=False)
            return out
        zn = (z - m.bounds_low) / m.bounds_span
        thetas, post_means, post_covs = [], [], []
        for i in range(n):
            mu, p = prior_means[i], prior_covs[i]
            s = self.h @ p @ self.h.T + self.r
            k = np.linalg.solve(s, self.h @ p).T  # P Hᵀ S⁻¹ (S symmetric)
            y = zn - self.h @ mu
            i_kh = np.eye(2 * d) - k @ self.h
            post_means.append(mu + k @ y)
            post_covs.append(i_kh @ p @ i_kh.T + k @ self.r @ k.T)
            self.log_w[i] += multivariate_normal(np.zeros(d), s).logpdf(y)
            thetas.append(float(hellinger_distance(self.h @ mu, self.h @ p @ self.h.T, zn, self.r)))
        lw_post = np.array(self.log_w)
        top = lw_post.max()
        out["log_likelihood"] = float(top + np.log(np.sum(np.exp(lw_post - top))))
        out["theta"] = float(np.dot(w_prior, thetas))
        out["theta_minimum"] = float(min(thetas))
        out["theta_map"] = float(thetas[int(np.argmax(lw_post))])
        pred_words = np.zeros(m.n_words)
        for i in range(n):
            pred_words[new_words[i]] += w_prior[i]
        k_words = m.n_words
        ps = (1 - self.smoothing) * pred_words + self.smoothing / k_words
        qs = (1 - self.smoothing) * self._support(zn) + self.smoothing / k_words
        out["discrete"] = float(np.sum(ps * np.log(ps / qs)) + np.sum(qs * np.log(qs / ps)))
        lw = np.array(self.log_w)
        w = np.exp(lw - lw.max())
        w /= w.sum()
        out["updated"] = sum(w[i] * post_means[i] for i in range(n))
        ess = 1.0 / np.sum(w**2)
        out["resampled"] = ess < self.threshold * n
        if out["resampled"]:
            u0 = self.rng.random()
            cumulative = np.cumsum(w)
            cumulative[-1] = 1.0
            idx, j = [], 0
            for i in range(n):
                position = (u0 + i) / n
                while cumulative[j] <= position:
                    j += 1
                idx.append(j)
            new_words = [new_words[j] for j in idx]
            post_means = [post_means[j] for j in idx]
            post_covs = [post_covs[j] for j in idx]
            self.log_w = [-np.log(n)] * n
        else:
            self.log_w = list(np.log(w))
        self.words, self.means, self.covs = new_words, post_means, post_covs
        return out


THETA_OF = {
    Aggregate.WEIGHTED_MEAN: "theta",
    Aggregate.MINIMUM: "theta_minimum",
    Aggregate.MAP: "theta_map",
}


@pytest.mark.parametrize(
    ("noise", "aggregate"),
    [
        (PositionNoise.POOLED, Aggregate.WEIGHTED_MEAN),
        (PositionNoise.WORD, Aggregate.WEIGHTED_MEAN),
        (PositionNoise.POOLED, Aggregate.MINIMUM),
        (PositionNoise.POOLED, Aggregate.MAP),
    ],
)
def test_vectorised_mjpf_equals_loop(noise: PositionNoise, aggregate: Aggregate) -> None:
    sc = standard_scenario()
    model = sc.model
    obs = sc.stop_run.observations[330:430]  # normal driving, then the emergency stop
    config = MJPFConfig(position_noise=noise, aggregate=aggregate, jump_probability=0.02)
    filt = MJPF(model, 30, np.random.default_rng(21), config)
    filt.step(obs[0])
    # the filter's effective Q and R, rebuilt independently from the model and the defaults
    d = model.n_columns
    r_diag = config.obs_noise_scale * model.innovation_var
    np.testing.assert_allclose(filt.obs_cov, np.diag(r_diag), rtol=1e-15)
    q = np.array(model.word_process_cov)
    if noise is PositionNoise.POOLED:
        share = model.word_counts / model.word_counts.sum()
        q[:, :d, :d] = sum(share[w] * model.word_process_cov[w, :d, :d] for w in range(len(share)))
    q[:, :d, :d] += np.diag(0.5 * r_diag)
    if noise is PositionNoise.POOLED:
        for w in range(q.shape[0]):  # shrink the cross block where pooling broke PSD
            inv_lv = np.linalg.inv(np.linalg.cholesky(q[w, d:, d:]))
            inv_lp = np.linalg.inv(np.linalg.cholesky(q[w, :d, :d]))
            m = inv_lv @ q[w, d:, :d] @ inv_lp.T
            norm = np.sqrt(np.linalg.eigvalsh(m @ m.T).max())
            if norm > 1.0:
                q[w, d:, :d] *= (1.0 - 1e-9) / norm
                q[w, :d, d:] *= (1.0 - 1e-9) / norm
    np.testing.assert_allclose(filt.process_cov, q, rtol=1e-9, atol=1e-18)
    loop = LoopMJPF(filt)
    span = np.concatenate([model.bounds_span, model.bounds_span])
    low = np.concatenate([model.bounds_low, np.zeros(model.n_columns)])
    n_resampled = 0
    for k in range(1, obs.shape[0]):
        z = None if (k % 9 == 0 or 40 <= k < 45) else obs[k]
        # the noise adaptation (tested in test_noise_scale) rescales R and Q between steps:
        # the loop filters with the values the vectorised filter will use at this step
        loop.r, loop.q = filt.obs_cov.copy(), filt.process_cov
        got = filt.step(z)
        want = loop.step(z)
        np.testing.assert_allclose(got.predicted_state, want["predicted"] * span + low, atol=1e-9)
        np.testing.assert_allclose(got.updated_state, want["updated"] * span + low, atol=1e-9)
        if z is None:
            assert np.isnan(got.theta) and np.isnan(got.discrete_abnormality)
        else:
            assert got.theta == pytest.approx(want[THETA_OF[aggregate]], abs=1e-9)
            assert got.log_likelihood == pytest.approx(want["log_likelihood"], abs=1e-8)
            assert got.discrete_abnormality == pytest.approx(want["discrete"], abs=1e-7)
        assert got.resampled == want["resampled"]
        n_resampled += int(got.resampled)
        np.testing.assert_array_equal(filt.words, loop.words)
        np.testing.assert_allclose(filt.weights, np.exp(loop.log_w), atol=1e-12)
        covs = filt.particle_position_covs()
        for i in range(filt.n_particles):
            np.testing.assert_allclose(covs[i], loop.covs[i][:d, :d], atol=1e-12)
    assert n_resampled >= 5  # the comparison exercised resampling
    assert np.max(filt.noise_scale) > 1.0  # ... and a rescaled R (the stop's second differences)
