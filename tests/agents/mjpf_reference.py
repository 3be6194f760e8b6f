"""The MJPF step as written before its per-step overheads were cut, kept as the reference.

:class:`ReferenceMJPF` is :class:`agents.mjpf.MJPF` with ``step`` and the noise adaptation of
the version that produced the shipped results (straightforward numpy: ``np.linalg`` wrappers,
fancy indexing, the window median by a partition of the whole window after every sample).
``tests/agents/test_mjpf_reference.py`` checks that the optimised filter gives the same floats,
bit for bit; an optimisation that changes one rounding fails it.
"""

from __future__ import annotations

import numpy as np

from agents.abnormality import aggregate, hellinger_from_bhattacharyya, symmetric_kl
from agents.kalman import LOG_2PI, PositionUpdate
from agents.mjpf import MJPF, NOISE_SCALE_TOLERANCE, MJPFError, StepResult, systematic_resample
from agents.noise_scale import column_median

FloatArray = np.ndarray


def joseph_position_update(prior_pp: FloatArray, obs_cov: FloatArray) -> PositionUpdate:
    """The Joseph position update through the public ``np.linalg`` functions."""
    d = prior_pp.shape[-1]
    innov_cov = prior_pp + obs_cov
    eye = np.eye(d)
    precision = np.asarray(
        np.linalg.solve(innov_cov, np.broadcast_to(eye, innov_cov.shape)), dtype=np.float64
    )
    gain = prior_pp @ precision
    i_k = eye - gain
    posterior = i_k @ prior_pp @ np.swapaxes(i_k, -1, -2) + gain @ obs_cov @ np.swapaxes(
        gain, -1, -2
    )
    chol = np.linalg.cholesky(np.stack([innov_cov, prior_pp]))
    logdets = 2.0 * np.sum(np.log(np.diagonal(chol, axis1=-2, axis2=-1)), axis=-1)
    return PositionUpdate(gain, posterior, precision, logdets[0], logdets[1])


class ReferenceNoiseScale:
    """The windowed ratio of medians, the median recomputed by a partition at every sample."""

    def __init__(self, reference: FloatArray, window: int, min_samples: int = 20) -> None:
        self.reference = np.asarray(reference, dtype=np.float64)
        self.window = int(window)
        self.min_samples = min(int(min_samples), self.window)
        self._buffer = np.zeros((self.reference.size, self.window))
        self._count = 0
        self._last: list[tuple[int, FloatArray]] = []
        self.scale = np.ones(self.reference.size)

    def push(self, step: int, z: FloatArray) -> FloatArray:
        zv = np.asarray(z, dtype=np.float64)
        self._last = [(s, v) for s, v in self._last if s >= step - 2]
        self._last.append((step, zv))
        if len(self._last) == 3 and self._last[0][0] == step - 2 and self._last[1][0] == step - 1:
            diff = zv - 2.0 * self._last[1][1] + self._last[0][1]
            self._buffer[:, self._count % self.window] = diff * diff
            self._count += 1
            n = min(self._count, self.window)
            if n >= self.min_samples:
                ratio = column_median(self._buffer[:, :n]) / self.reference
                self.scale = np.maximum(ratio, 1.0)
        return self.scale


class ReferenceMJPF(MJPF):
    """:class:`agents.mjpf.MJPF` with the reference step (same constructor)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        if self._noise is not None:
            self._noise = ReferenceNoiseScale(  # type: ignore[assignment]
                self._noise.reference, self._noise.window
            )

    def _set_letter_support(self) -> None:
        """Observation support of each state letter, N(z; μ_s, Σ_s + R), for the current R."""
        d = self.d
        s_cov = np.asarray(self.model.state_covs) + self.obs_cov
        self._letter_prec = np.linalg.solve(s_cov, np.broadcast_to(np.eye(d), s_cov.shape))
        self._letter_logdet = np.linalg.slogdet(s_cov)[1]

    def _adapt_noise(self, zn: FloatArray) -> None:
        """Feed the noise estimator with step k's observation; rescale R and Q's extra if λ moved.

        Runs after the step's update, so step k is filtered with the λ of steps < k. The λ
        applied (``noise_scale``) follows the estimate to within :data:`NOISE_SCALE_TOLERANCE`.
        """
        if self._noise is None:
            return
        scale = self._noise.push(self.step_index, zn)
        if np.all(np.abs(scale - self.noise_scale) <= NOISE_SCALE_TOLERANCE * self.noise_scale):
            return
        self.noise_scale = scale.copy()
        d = self.d
        r_diag = self._r_base * scale
        self.obs_cov = np.diag(r_diag)
        self._obs_logdet = float(np.sum(np.log(r_diag)))
        self._q_pp = self._q_pp_base.copy()
        self._q_pp[:, np.arange(d), np.arange(d)] += self._extra_base * (scale - 1.0)
        self._set_letter_support()

    def _word_log_support(self, zn: FloatArray) -> FloatArray:
        """ln p(W | Z) up to a constant: word prior × N(z; state letter of W, Σ_s + R)."""
        diff = zn - np.asarray(self.model.state_means)
        maha = np.einsum("si,sij,sj->s", diff, self._letter_prec, diff)
        letter_ll = -0.5 * (maha + self._letter_logdet)
        return letter_ll[self._word_letter] + self._log_word_prior

    @staticmethod
    def _normalise_log(log_p: FloatArray) -> FloatArray:
        p = np.exp(log_p - np.max(log_p))
        return p / np.sum(p)

    def _state_raw(self, state_n: FloatArray) -> FloatArray:
        d = self.d
        out = np.empty(2 * d)
        out[:d] = state_n[:d] * self.model.bounds_span + self.model.bounds_low
        out[d:] = state_n[d:] * self.model.bounds_span
        return out

    def step(self, observation: FloatArray | None) -> StepResult:
        """Advance one sampling period, with an observation (raw units, (d,)) or without (None).

        Without an observation the filter only predicts: covariances grow by Q, weights are
        unchanged, θ is NaN. The first observation initialises the particles.
        """
        self.step_index += 1
        d = self.d
        zn: FloatArray | None = None
        if observation is not None:
            z = np.asarray(observation, dtype=np.float64)
            if z.shape != (d,):
                raise MJPFError(f"expected an observation of shape ({d},), got {z.shape}")
            if np.all(np.isfinite(z)):
                zn = (z - self.model.bounds_low) / self.model.bounds_span
        if not self.initialised:
            if zn is None:
                nan_state = np.full(2 * d, np.nan)
                return StepResult(
                    self.step_index, self.step_index * self.dt_s, False, nan_state, nan_state,
                    -1, float("nan"), float("nan"), float(self.n_particles), False,
                )  # fmt: skip
            first = self._initialise(zn)
            self._adapt_noise(zn)
            return first

        prior_w = self.weights
        # discrete prediction: sample the next word of every particle from its transition row
        # (one uniform u per particle: u < ε jumps to a word drawn from the training frequencies
        # with u / ε, otherwise (u - ε) / (1 - ε) picks from the particle's transition row)
        eps = self.config.jump_probability
        u = self.rng.random(self.n_particles)
        jump = u < eps
        u_row = np.where(jump, 0.0, (u - eps) / (1.0 - eps))
        pos = np.searchsorted(self._trans_keys, self.words + u_row, side="right")
        new_words = self._trans_cols[np.minimum(pos, self._trans_cols.size - 1)]
        if np.any(jump):
            picked = np.searchsorted(self._prior_cdf, u[jump] / eps, side="right")
            new_words[jump] = np.minimum(picked, self._n_words - 1)
        # Continuous prediction. With A = [[I, 0], [0, 0]] the prior is
        # P⁻ = Q(w) + blockdiag(P_pp, 0): only the position block P_pp of the previous posterior
        # is carried, so the table stores (u, d, d). Position recursions are computed once per
        # distinct parent (pooled Q_pp) or per distinct (parent, word) pair (per-word Q_pp).
        nw = self._n_words
        if self._pooled and self.cov_table.shape[0] == 1:
            pos_uniq = np.zeros(1, dtype=np.int64)
            pos_inv = self.cov_id
        else:
            pos_key = self.cov_id if self._pooled else self.cov_id * nw + new_words
            pos_uniq, pos_inv = np.unique(pos_key, return_inverse=True)
        if self._pooled:
            prior_pp = self.cov_table[pos_uniq] + self._q_pp[0]
        else:
            prior_pp = self.cov_table[pos_uniq // nw] + self._q_pp[pos_uniq % nw]
        control = self._control[new_words]
        prior_mean = np.empty_like(self.means)
        prior_mean[:, :d] = self.means[:, :d] + control * self.dt_s
        prior_mean[:, d:] = control
        predicted = self._state_raw(prior_w @ prior_mean)

        if zn is None:
            self.words, self.means, self.cov_table, self.cov_id = (
                new_words, prior_mean, prior_pp, pos_inv.astype(np.int64)
            )  # fmt: skip
            counts = np.bincount(new_words, weights=prior_w, minlength=nw)
            return StepResult(
                self.step_index, self.step_index * self.dt_s, False, predicted, predicted,
                int(np.argmax(counts)), float("nan"), float("nan"),
                float(1.0 / np.sum(prior_w**2)), False,
            )  # fmt: skip

        pu = joseph_position_update(prior_pp, self.obs_cov)
        # With s = S⁻¹ y: K_p y = P⁻_pp s and K_v y = P⁻_vp s = Q_vp(w) s.
        innovation = zn - prior_mean[:, :d]
        if pos_uniq.size == 1:
            whitened = innovation @ pu.innovation_precision[0]
            pos_step = whitened @ prior_pp[0]
        else:
            whitened = np.einsum("nij,nj->ni", pu.innovation_precision[pos_inv], innovation)
            pos_step = np.einsum("nij,nj->ni", prior_pp[pos_inv], whitened)
        maha = np.einsum("ni,ni->n", innovation, whitened)
        loglik = -0.5 * (maha + pu.innovation_logdet[pos_inv] + d * LOG_2PI)
        post_mean = np.empty_like(prior_mean)
        post_mean[:, :d] = prior_mean[:, :d] + pos_step
        post_mean[:, d:] = prior_mean[:, d:] + np.einsum(
            "nij,nj->ni", self._q_vp[new_words], whitened
        )

        # θ: Bhattacharyya between N(H μ⁻, H P⁻ Hᵀ) and N(z, R); Σ = S / 2
        log_term = 0.5 * (pu.innovation_logdet - d * np.log(2.0)) - 0.25 * (
            pu.prior_logdet + self._obs_logdet
        )
        theta_i = hellinger_from_bhattacharyya(np.maximum(0.25 * maha + log_term[pos_inv], 0.0))
        theta_w = self.log_weights + loglik
        top = float(np.max(theta_w))
        log_pred = top + float(np.log(np.sum(np.exp(theta_w - top))))
        theta = aggregate(theta_i, prior_w, self.config.aggregate, posterior_weights=theta_w)

        predicted_words = np.bincount(new_words, weights=prior_w, minlength=nw).astype(np.float64)
        support = self._normalise_log(self._word_log_support(zn))
        discrete = symmetric_kl(predicted_words, support, self.config.kl_smoothing)

        log_w = self.log_weights + loglik
        log_w -= np.max(log_w)
        log_w -= np.log(np.sum(np.exp(log_w)))
        w = np.exp(log_w)
        ess = float(1.0 / np.sum(w**2))
        updated = self._state_raw(w @ post_mean)
        word_mass = np.bincount(new_words, weights=w, minlength=self._n_words)
        word = int(np.argmax(word_mass))

        cov_id = pos_inv.astype(np.int64)
        resampled = ess < self.config.resample_threshold * self.n_particles
        if resampled:
            idx = systematic_resample(w, self.rng)
            new_words, post_mean, cov_id = new_words[idx], post_mean[idx], cov_id[idx]
            w = np.full(self.n_particles, 1.0 / self.n_particles)
            log_w = np.full(self.n_particles, -np.log(self.n_particles))
        self.words, self.means, self.cov_table, self.cov_id = (
            new_words, post_mean, pu.posterior_pp, cov_id
        )  # fmt: skip
        self.weights, self.log_weights = w, log_w
        self._adapt_noise(zn)
        return StepResult(
            self.step_index, self.step_index * self.dt_s, True, predicted, updated, word,
            theta, discrete, ess, bool(resampled), log_pred,
        )  # fmt: skip
