"""Markov Jump Particle Filter over a learned switching DBN, with abnormality measures.

Particles carry a word (discrete, propagated by sampling the word transition matrix: SIR) and a
Gaussian over the generalised state [X, Ẋ] in normalised units (a Kalman filter per particle,
dynamics of eq5 with the word's control U and process noise Q, observation H = [I, 0]).

Covariance sharing: the covariance recursion does not depend on observed values, only on the
sequence of words and on which steps were observed. Particles are therefore mapped to a table of
distinct covariances; each step computes prediction and Joseph update once per distinct
(parent covariance, new word) pair and particles keep an index into the table (resampling copies
the index). This is exact, not an approximation. Because A = [[I, 0], [0, 0]] discards the rate
half, only the position block of each posterior covariance is carried (see
:func:`agents.kalman.joseph_position_update`); with the pooled position noise (the default) all
particles share that block, so the matrix work per step is one d×d update whatever the particle
count, and the per-particle work is vector arithmetic (``K_p y = P⁻_pp S⁻¹ y``,
``K_v y = Q_vp(W') S⁻¹ y``).

Why this module is long: the predict, update, resampling and abnormality steps share the
covariance table above; split across modules they would have to expose it.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.abnormality import Aggregate, aggregate, hellinger_from_bhattacharyya, symmetric_kl
from agents.kalman import LOG_2PI, joseph_position_update, slogdet_stacked, solve_stacked
from agents.learning.model import DBNModel
from agents.noise_scale import NoiseScaleEstimator

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


NOISE_SCALE_TOLERANCE = 0.005
"""The filter applies a new noise ratio λ (rebuilding R, Q and the letters' support) when a
column moved by more than this fraction since the last one applied: the median moves a little
at nearly every step, and R 0.5 % off moves θ by well under its sampling noise."""

DEFAULT_N_PARTICLES = 150
"""Particle count used by the validation (≈ 180 µs per step on the 2-core test machine)."""


class MJPFError(ValueError):
    """An MJPF parameter or input is not what the filter expects."""


class LateObservationError(MJPFError):
    """An observation was given for a step the filter has already passed."""


class PositionNoise(StrEnum):
    """Which position block of the process noise Q the filter uses."""

    POOLED = "pooled"
    """The training-sample-weighted mean of the words' position blocks, the same for every word
    (eq5's single w_k ~ N(0, σ)). All particles then share one position-covariance recursion
    exactly, and the rate-position gains are computed once per distinct active word."""
    WORD = "word"
    """Each word's own position block. Exact sharing is then per distinct word history, which
    tends to one recursion per particle: slower, same results as a per-particle filter bank."""


@dataclass(frozen=True)
class MJPFConfig:
    """Parameters of the MJPF (variances in normalised units: raw / training span).

    The defaults of ``obs_noise_scale``, ``jump_probability`` and ``aggregate`` are those the
    calibration on normal driving chose (:mod:`agents.calibration`; the co-simulation's
    ``[awareness]`` defaults take them from here).

    Attributes
    ----------
    obs_noise_scale : float or (d,) sequence
        When ``obs_noise_var`` is None, R = obs_noise_scale · diag(model.innovation_var) (one
        scale, or one per column): the observation likelihood is that many times wider than the
        training one-step errors.
        R is also the spread of p(Z | X) in θ, so it sets the scale of "normal": for a
        consistent filter E[D_B] ≈ d / (8 · obs_noise_scale).
    obs_noise_var : float or (d,) sequence or None
        Explicit diagonal of the observation noise R, normalised² (overrides the scale).
    resample_threshold : float
        Resample (systematically) when the effective sample size drops below this fraction of
        the particle count.
    aggregate : Aggregate
        Particle aggregation of θ (the minimum by default).
    kl_smoothing : float
        Uniform mixing weight of :func:`agents.abnormality.symmetric_kl`.
    jump_probability : float
        ε: the filter's word dynamics are ``(1 - ε) T[w] + ε π`` with π the training word
        frequencies, so a particle can leave the learned sequence of words and the filter
        re-locks after the vehicle did something the transition matrix cannot follow (e.g. stood
        still while T moved the particles along the lap). 0 gives plain T.
    position_noise : PositionNoise
        Whether the position block of Q is the word's own or pooled over words (see
        :class:`PositionNoise`); the rate blocks are always the word's own.
    noise_window : int
        Sensor-noise adaptation (:mod:`agents.noise_scale`): 0 = off; N > 0 = R and the extra
        position noise of Q are multiplied per column by λ ≥ 1, the ratio of the median squared
        second difference of the last N observations to the training one
        (``model.noise_reference``), updated after every observed step.
    """

    obs_noise_scale: float | tuple[float, ...] = 8.0
    obs_noise_var: float | tuple[float, ...] | None = None
    extra_process_pos_var: float | tuple[float, ...] | None = None
    resample_threshold: float = 0.5
    aggregate: Aggregate = Aggregate.MINIMUM
    kl_smoothing: float = 1e-6
    position_noise: PositionNoise = PositionNoise.POOLED
    jump_probability: float = 0.0
    noise_window: int = 2400


@dataclass(frozen=True)
class StepResult:
    """Output of one MJPF step.

    Attributes
    ----------
    step : int
        Step index k (0 = first step).
    time_s : float
        ``k · dt_s``, s.
    observed : bool
        Whether an observation was used at this step.
    predicted_state, updated_state : (2d,) float arrays
        Weighted particle means [X, Ẋ] before / after the update, raw units and raw units per
        second (equal when no observation was used).
    word : int
        Most likely word under the posterior weights (-1 before initialisation).
    theta : float
        Hellinger abnormality θ ∈ [0, 1] (NaN when not observed or at initialisation).
    discrete_abnormality : float
        Symmetric KL between predicted word distribution and the words the observation supports
        (NaN when not observed or at initialisation).
    effective_sample_size : float
        ``1 / Σ w²`` after the update, before resampling.
    resampled : bool
    log_likelihood : float
        One-step predictive log density ln p(ẑ_k | ẑ_<k) = ln Σ_i w_i N(ẑ_k; Hμ_i⁻, S_i) of the
        normalised observation, nats (NaN when not observed or at initialisation). Summed over
        a held-out normal run it scores how well the filter's settings predict normal driving.
    """

    step: int
    time_s: float
    observed: bool
    predicted_state: FloatArray
    updated_state: FloatArray
    word: int
    theta: float
    discrete_abnormality: float
    effective_sample_size: float
    resampled: bool
    log_likelihood: float = float("nan")


class SupportCache:
    """The letters' observation support of recent R values, shared by filters of one model.

    ``(S_s + R)⁻¹`` and ``ln |S_s + R|`` for the S letters cost S LAPACK calls each time R is
    rebuilt (when the noise scale λ moved). Filters of the same vehicle in different observers
    often hold bit-identical λ (they received the same samples), so they look the result up by
    the bytes of R. The value stored is what the computation returns for that R, so a hit is
    exact. At most ``size`` entries are kept (the oldest is dropped first).

    Parameters
    ----------
    size : int
        Entries kept.
    """

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._entries: OrderedDict[bytes, tuple[FloatArray, FloatArray]] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, key: bytes) -> tuple[FloatArray, FloatArray] | None:
        """The entry for ``key`` (R's bytes), or None."""
        hit = self._entries.get(key)
        if hit is None:
            self.misses += 1
        else:
            self.hits += 1
        return hit

    def put(self, key: bytes, value: tuple[FloatArray, FloatArray]) -> None:
        """Store ``value`` (precisions (S, d, d), log-determinants (S,)) for ``key``."""
        self._entries[key] = value
        if len(self._entries) > self.size:
            self._entries.popitem(last=False)


class MJPF:
    """Markov Jump Particle Filter for one vehicle's model.

    Parameters
    ----------
    model : DBNModel
    n_particles : int
    rng : numpy Generator
        Drives word sampling, initialisation and resampling.
    config : MJPFConfig
    support_cache : SupportCache, optional
        Shared with other filters of the same model (see :class:`SupportCache`).
    """

    def __init__(
        self,
        model: DBNModel,
        n_particles: int,
        rng: np.random.Generator,
        config: MJPFConfig | None = None,
        support_cache: SupportCache | None = None,
    ) -> None:
        if n_particles < 1:
            raise MJPFError(f"expected n_particles >= 1, got {n_particles}")
        cfg = config if config is not None else MJPFConfig()
        if not 0.0 <= cfg.jump_probability < 1.0:
            raise MJPFError(f"expected jump_probability in [0, 1), got {cfg.jump_probability}")
        if not 0.0 <= cfg.resample_threshold <= 1.0:
            raise MJPFError(f"expected resample_threshold in [0, 1], got {cfg.resample_threshold}")
        if cfg.noise_window < 0:
            raise MJPFError(f"expected noise_window >= 0, got {cfg.noise_window}")
        if cfg.noise_window and model.noise_reference.size == 0:
            raise MJPFError(
                "noise_window > 0 needs the model's noise_reference, which a model file written "
                "before it existed lacks: learn the model again, or set noise_window = 0"
            )
        d = model.n_columns
        if cfg.obs_noise_var is None:
            scale = np.broadcast_to(np.asarray(cfg.obs_noise_scale, dtype=np.float64), (d,))
            r_diag = scale * np.asarray(model.innovation_var, dtype=np.float64)
        else:
            r_diag = np.broadcast_to(np.asarray(cfg.obs_noise_var, dtype=np.float64), (d,))
        if np.any(r_diag <= 0.0):
            raise MJPFError("expected positive obs_noise_var")
        self.model = model
        self.n_particles = n_particles
        self.rng = rng
        self.config = cfg
        self.d = d
        self.dt_s = model.dt_s
        self.obs_cov = np.diag(r_diag)
        self.obs_matrix = np.hstack([np.eye(d), np.zeros((d, d))])
        self._obs_logdet = float(np.sum(np.log(r_diag)))
        self._control = np.asarray(model.word_control)
        extra = (
            0.5 * r_diag
            if cfg.extra_process_pos_var is None
            else np.broadcast_to(np.asarray(cfg.extra_process_pos_var, dtype=np.float64), (d,))
        )
        if np.any(extra < 0.0):
            raise MJPFError("expected non-negative extra_process_pos_var")
        self._process_cov = np.array(model.word_process_cov, dtype=np.float64)
        if cfg.position_noise is PositionNoise.POOLED:
            share = np.asarray(model.word_counts, dtype=np.float64) / np.sum(model.word_counts)
            pooled_pp = np.einsum("w,wij->ij", share, self._process_cov[:, :d, :d])
            self._process_cov[:, :d, :d] = pooled_pp
        self._process_cov[:, np.arange(d), np.arange(d)] += extra
        if cfg.position_noise is PositionNoise.POOLED:
            shrink_cross_covariance(self._process_cov, d)
        self._pooled = cfg.position_noise is PositionNoise.POOLED
        self._q_pp = np.ascontiguousarray(self._process_cov[:, :d, :d])
        self._q_vp = np.ascontiguousarray(self._process_cov[:, d:, :d])
        self._r_base = r_diag.copy()
        self._extra_base = np.asarray(extra, dtype=np.float64).copy()
        self._q_pp_base = self._q_pp.copy()
        self._q_pp0 = self._q_pp[0].copy()
        """The pooled position block of Q (every word's, with pooling) as applied now."""
        self._diagonal = np.arange(d)
        self._bounds_low = np.asarray(model.bounds_low, dtype=np.float64)
        self._bounds_span = np.asarray(model.bounds_span, dtype=np.float64)
        self._state_means = np.asarray(model.state_means, dtype=np.float64)
        self._state_covs = np.asarray(model.state_covs, dtype=np.float64)
        self._eye_stack = np.broadcast_to(np.eye(d), self._state_covs.shape)
        self._noise_updates = 0
        self.support_cache = support_cache
        self.noise_scale = np.ones(d)
        self._noise_scale_values = self.noise_scale.tolist()
        """λ per column: R = λ · R₀ (1 without adaptation)."""
        self._noise = (
            NoiseScaleEstimator(np.asarray(model.noise_reference), cfg.noise_window)
            if cfg.noise_window
            else None
        )
        self._n_words = model.n_words
        # transition rows as one sorted key array: row w spans (w, w + 1], each row's own cumsum
        rows, cols = np.nonzero(model.transition)
        cum = np.empty(rows.size)
        starts = np.searchsorted(rows, np.arange(self._n_words + 1), side="left")
        for w in range(self._n_words):
            row_cdf = np.cumsum(model.transition[w, cols[starts[w] : starts[w + 1]]])
            row_cdf[-1] = 1.0
            cum[starts[w] : starts[w + 1]] = row_cdf
        self._trans_keys = rows + cum
        self._trans_cols = cols.astype(np.int64)
        self._set_letter_support()
        self._word_letter = np.asarray(model.word_state_letter)
        word_prior = np.asarray(model.word_counts, dtype=np.float64) / np.sum(model.word_counts)
        self._log_word_prior = np.log(word_prior)
        self._prior_cdf = np.cumsum(word_prior)
        self._prior_cdf[-1] = 1.0
        self.step_index = -1
        self.initialised = False
        self.words = np.zeros(n_particles, dtype=np.int64)
        self.means = np.zeros((n_particles, 2 * d))
        self.cov_table = np.zeros((1, d, d))
        self.cov_id = np.zeros(n_particles, dtype=np.int64)
        self.weights = np.full(n_particles, 1.0 / n_particles)
        self.log_weights = np.full(n_particles, -np.log(n_particles))

    # ------------------------------------------------------------------ helpers
    def _set_letter_support(self) -> None:
        """Observation support of each state letter, N(z; μ_s, Σ_s + R), for the current R."""
        cache = self.support_cache
        key = self.obs_cov.tobytes() if cache is not None else b""
        if cache is not None and (hit := cache.get(key)) is not None:
            self._letter_prec, self._letter_logdet = hit
            return
        s_cov = self._state_covs + self.obs_cov
        self._letter_prec = solve_stacked(s_cov, self._eye_stack)
        self._letter_logdet = slogdet_stacked(s_cov)
        if cache is not None:
            cache.put(key, (self._letter_prec, self._letter_logdet))

    def _adapt_noise(self, zn: FloatArray) -> None:
        """Feed the noise estimator with step k's observation; rescale R and Q's extra if λ moved.

        Runs after the step's update, so step k is filtered with the λ of steps < k. The λ
        applied (``noise_scale``) follows the estimate to within :data:`NOISE_SCALE_TOLERANCE`.
        """
        if self._rescale_noise(zn):
            self._set_letter_support()

    def _rescale_noise(self, zn: FloatArray) -> bool:
        """:meth:`_adapt_noise` but the letters' support; whether that needs rebuilding."""
        noise = self._noise
        if noise is None:
            return False
        scale = noise.push(self.step_index, zn)
        if noise.updates == self._noise_updates:
            return False  # λ not recomputed: it was compared (and applied if it moved) already
        self._noise_updates = noise.updates
        # |λ - λ_applied| <= tol · λ_applied per column, in Python floats (same IEEE operations)
        applied = self._noise_scale_values
        values = scale.tolist()
        tol = NOISE_SCALE_TOLERANCE
        if all(abs(a - b) <= tol * b for a, b in zip(values, applied, strict=True)):
            return False
        self.noise_scale = scale.copy()
        self._noise_scale_values = values
        r_diag = self._r_base * scale
        self.obs_cov = np.diag(r_diag)
        self._obs_logdet = float(np.log(r_diag).sum())
        extra = self._extra_base * (scale - 1.0)
        diag = self._diagonal
        if self._pooled:  # every word has the same position block: only word 0's is used
            self._q_pp0 = self._q_pp_base[0].copy()
            self._q_pp0[diag, diag] += extra
        else:
            self._q_pp = self._q_pp_base.copy()
            self._q_pp[:, diag, diag] += extra
        return True

    def _word_log_support(self, zn: FloatArray) -> FloatArray:
        """ln p(W | Z) up to a constant: word prior × N(z; state letter of W, Σ_s + R)."""
        diff = zn - self._state_means
        maha = np.einsum("si,sij,sj->s", diff, self._letter_prec, diff)
        letter_ll = -0.5 * (maha + self._letter_logdet)
        return letter_ll.take(self._word_letter) + self._log_word_prior

    @staticmethod
    def _normalise_log(log_p: FloatArray) -> FloatArray:
        p = np.exp(log_p - log_p.max())
        return p / p.sum()

    def _state_raw(self, state_n: FloatArray) -> FloatArray:
        d = self.d
        out = np.empty(2 * d)
        out[:d] = state_n[:d] * self._bounds_span + self._bounds_low
        out[d:] = state_n[d:] * self._bounds_span
        return out

    def _initialise(self, zn: FloatArray) -> StepResult:
        d = self.d
        support = self._normalise_log(self._word_log_support(zn))
        cdf = np.cumsum(support)
        cdf[-1] = 1.0
        self.words = np.searchsorted(cdf, self.rng.random(self.n_particles), side="right")
        self.words = np.minimum(self.words, self._n_words - 1).astype(np.int64)
        self.means = np.empty((self.n_particles, 2 * d))
        self.means[:, :d] = zn
        self.means[:, d:] = self._control[self.words]
        self.cov_table = self.obs_cov[None].copy()
        self.cov_id = np.zeros(self.n_particles, dtype=np.int64)
        self.weights = np.full(self.n_particles, 1.0 / self.n_particles)
        self.log_weights = np.full(self.n_particles, -np.log(self.n_particles))
        self.initialised = True
        state = self._state_raw(self.weights @ self.means)
        counts = np.bincount(self.words, minlength=self._n_words)
        return StepResult(
            step=self.step_index,
            time_s=self.step_index * self.dt_s,
            observed=True,
            predicted_state=state,
            updated_state=state,
            word=int(np.argmax(counts)),
            theta=float("nan"),
            discrete_abnormality=float("nan"),
            effective_sample_size=float(self.n_particles),
            resampled=False,
        )

    # ------------------------------------------------------------------ stepping
    def step(self, observation: FloatArray | None) -> StepResult:
        """Advance one sampling period, with an observation (raw units, (d,)) or without (None).

        Without an observation the filter only predicts: covariances grow by Q, weights are
        unchanged, θ is NaN. The first observation initialises the particles.
        """
        # Written for the per-step cost at a few hundred particles, where each numpy call's
        # overhead is comparable to its arithmetic: methods instead of module functions, take
        # instead of fancy indexing, quantities reused instead of recomputed. Every float is
        # computed by the same operation on the same operands as the straightforward form
        # (tests/agents/test_mjpf_reference.py checks bit equality against it).
        self.step_index += 1
        d = self.d
        zn: FloatArray | None = None
        if observation is not None:
            z = np.asarray(observation, dtype=np.float64)
            if z.shape != (d,):
                raise MJPFError(f"expected an observation of shape ({d},), got {z.shape}")
            if np.isfinite(z).all():
                zn = (z - self._bounds_low) / self._bounds_span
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
        n = self.n_particles
        nw = self._n_words
        # discrete prediction: sample the next word of every particle from its transition row
        # (one uniform u per particle: u < ε jumps to a word drawn from the training frequencies
        # with u / ε, otherwise (u - ε) / (1 - ε) picks from the particle's transition row;
        # with ε = 0 that is u itself, exactly)
        eps = self.config.jump_probability
        u = self.rng.random(n)
        if eps > 0.0:
            jump = u < eps
            u_row = np.where(jump, 0.0, (u - eps) / (1.0 - eps))
        else:
            u_row = u
        pos = self._trans_keys.searchsorted(self.words + u_row, side="right")
        new_words = self._trans_cols.take(np.minimum(pos, self._trans_cols.size - 1))
        if eps > 0.0 and jump.any():
            picked = self._prior_cdf.searchsorted(u[jump] / eps, side="right")
            new_words[jump] = np.minimum(picked, nw - 1)
        # Continuous prediction. With A = [[I, 0], [0, 0]] the prior is
        # P⁻ = Q(w) + blockdiag(P_pp, 0): only the position block P_pp of the previous posterior
        # is carried, so the table stores (u, d, d). Position recursions are computed once per
        # distinct parent (pooled Q_pp) or per distinct (parent, word) pair (per-word Q_pp).
        # Pooled, every particle descends from the one table entry: the table stays (1, d, d).
        single = self._pooled and self.cov_table.shape[0] == 1
        if single:
            pos_inv = self.cov_id
            prior_pp = self.cov_table + self._q_pp0
        else:
            pos_key = self.cov_id if self._pooled else self.cov_id * nw + new_words
            pos_uniq, pos_inv = np.unique(pos_key, return_inverse=True)
            if self._pooled:
                prior_pp = self.cov_table[pos_uniq] + self._q_pp0
            else:
                prior_pp = self.cov_table[pos_uniq // nw] + self._q_pp[pos_uniq % nw]
        control = self._control.take(new_words, axis=0)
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
                int(counts.argmax()), float("nan"), float("nan"),
                float(1.0 / (prior_w**2).sum()), False,
            )  # fmt: skip

        pu = joseph_position_update(prior_pp, self.obs_cov)
        # With s = S⁻¹ y: K_p y = P⁻_pp s and K_v y = P⁻_vp s = Q_vp(w) s.
        innovation = zn - prior_mean[:, :d]
        if single or prior_pp.shape[0] == 1:
            whitened = innovation @ pu.innovation_precision[0]
            pos_step = whitened @ prior_pp[0]
            innovation_logdet = pu.innovation_logdet[0]  # the same for every particle
        else:
            whitened = np.einsum("nij,nj->ni", pu.innovation_precision[pos_inv], innovation)
            pos_step = np.einsum("nij,nj->ni", prior_pp[pos_inv], whitened)
            innovation_logdet = pu.innovation_logdet[pos_inv]
        maha = np.einsum("ni,ni->n", innovation, whitened)
        loglik = -0.5 * (maha + innovation_logdet + d * LOG_2PI)
        post_mean = np.empty_like(prior_mean)
        post_mean[:, :d] = prior_mean[:, :d] + pos_step
        post_mean[:, d:] = control + np.einsum(
            "nij,nj->ni", self._q_vp.take(new_words, axis=0), whitened
        )

        # θ: Bhattacharyya between N(H μ⁻, H P⁻ Hᵀ) and N(z, R); Σ = S / 2
        log_term = 0.5 * (pu.innovation_logdet - d * np.log(2.0)) - 0.25 * (
            pu.prior_logdet + self._obs_logdet
        )
        log_term_n = log_term[0] if single or log_term.shape[0] == 1 else log_term[pos_inv]
        theta_i = hellinger_from_bhattacharyya(np.maximum(0.25 * maha + log_term_n, 0.0))
        theta_w = self.log_weights + loglik
        top = theta_w.max()
        shifted = theta_w - top
        total = np.exp(shifted).sum()
        log_pred = float(top) + float(np.log(total))
        theta = aggregate(theta_i, prior_w, self.config.aggregate, posterior_weights=theta_w)

        predicted_words = np.asarray(
            np.bincount(new_words, weights=prior_w, minlength=nw), dtype=np.float64
        )
        support = self._normalise_log(self._word_log_support(zn))
        discrete = symmetric_kl(predicted_words, support, self.config.kl_smoothing)

        # the posterior weights: log w + ln p(z | particle), shifted by its maximum, normalised
        log_w = shifted
        log_w -= np.log(total)
        w = np.exp(log_w)
        ess = float(1.0 / (w * w).sum())
        updated = self._state_raw(w @ post_mean)
        word = int(np.bincount(new_words, weights=w, minlength=nw).argmax())

        resampled = self._commit(
            new_words, post_mean, pu.posterior_pp, pos_inv.astype(np.int64), w, log_w, ess
        )
        self._adapt_noise(zn)
        return StepResult(
            self.step_index, self.step_index * self.dt_s, True, predicted, updated, word,
            theta, discrete, ess, bool(resampled), log_pred,
        )  # fmt: skip

    def _commit(
        self,
        words: IntArray,
        means: FloatArray,
        cov_table: FloatArray,
        cov_id: IntArray,
        weights: FloatArray,
        log_weights: FloatArray,
        ess: float,
    ) -> bool:
        """Take the updated particles (resampled first when the ESS is under the threshold);
        returns whether they were resampled."""
        n = words.shape[0]
        resampled = bool(ess < self.config.resample_threshold * n)
        if resampled:
            idx = systematic_resample(weights, self.rng)
            words, cov_id = words.take(idx), cov_id.take(idx)
            means = means.take(idx, axis=0)
            weights = np.full(n, 1.0 / n)
            log_weights = np.full(n, -np.log(n))
        self.words, self.means, self.cov_table, self.cov_id = words, means, cov_table, cov_id
        self.weights, self.log_weights = weights, log_weights
        return resampled

    def particle_position_covs(self) -> FloatArray:
        """Position block of every particle's current covariance, (n, d, d), normalised²."""
        return self.cov_table[self.cov_id]

    @property
    def process_cov(self) -> FloatArray:
        """The per-word Q (W, 2d, 2d) the filter uses now (pooling, extra and λ included)."""
        out = self._process_cov.copy()
        out[:, : self.d, : self.d] = self._q_pp0 if self._pooled else self._q_pp
        return out

    def step_at(self, step: int, observation: FloatArray | None) -> list[StepResult]:
        """Apply an observation stamped with step index ``step`` (k = round(t / dt_s)).

        Steps between the last processed one and ``step`` are predicted without observation
        (the packets were lost or are late); then ``step`` is processed with ``observation``.

        Returns
        -------
        list of StepResult
            One per step advanced, the gap steps first.

        Raises
        ------
        LateObservationError
            If ``step`` is not after the last processed step.
        """
        if step <= self.step_index:
            raise LateObservationError(
                f"expected a step after {self.step_index}, got {step}: the filter cannot go back"
            )
        results = [self.step(None) for _ in range(step - self.step_index - 1)]
        results.append(self.step(observation))
        return results

    def step_at_time(self, time_s: float, observation: FloatArray | None) -> list[StepResult]:
        """:meth:`step_at` for an observation time-stamped ``time_s`` (step 0 at t = 0 s).

        The step index is ``round(time_s / dt_s)``; see :meth:`step_at` for gaps and errors.
        """
        return self.step_at(round(time_s / self.dt_s), observation)


def shrink_cross_covariance(process_cov: FloatArray, d: int) -> None:
    """Scale each word's position–rate block so its whole Q stays positive semi-definite.

    Pooling the position block over words while each word keeps its own rate and cross
    blocks can leave Q indefinite. With L_p, L_v the Cholesky factors of the position and rate
    blocks, Q is PSD iff ‖L_v⁻¹ Q_vp L_p⁻ᵀ‖₂ ≤ 1; where it is larger the cross block is scaled
    down to that bound (in place, shape (W, 2d, 2d)).
    """
    l_p = np.linalg.cholesky(process_cov[:, :d, :d])
    l_v = np.linalg.cholesky(process_cov[:, d:, d:])
    cross = process_cov[:, d:, :d]
    whitened = np.linalg.solve(l_v, cross)  # L_v⁻¹ Q_vp
    whitened = np.linalg.solve(l_p, whitened.transpose(0, 2, 1)).transpose(0, 2, 1)
    norm = np.linalg.norm(whitened, ord=2, axis=(1, 2))
    scale = np.where(norm > 1.0, (1.0 - 1e-9) / np.maximum(norm, 1e-300), 1.0)
    process_cov[:, d:, :d] *= scale[:, None, None]
    process_cov[:, :d, d:] *= scale[:, None, None]


def systematic_resample(weights: FloatArray, rng: np.random.Generator) -> IntArray:
    """Systematic resampling: indices of the particles kept, (n,) int array.

    One uniform draw u0 ∈ [0, 1) from ``rng``; positions (u0 + i) / n; index = first particle
    whose cumulative weight exceeds the position.
    """
    n = weights.shape[0]
    positions = (rng.random() + np.arange(n)) / n
    cdf = np.cumsum(weights)
    cdf[-1] = 1.0
    return np.minimum(np.searchsorted(cdf, positions, side="right"), n - 1).astype(np.int64)


@dataclass(frozen=True)
class RunResult:
    """Per-step arrays of :func:`run` (T = number of rows given).

    Attributes
    ----------
    observed : (T,) bool array
    predicted_state, updated_state : (T, 2d) float arrays, raw units (and per second)
    word : (T,) int array
    theta, discrete_abnormality : (T,) float arrays (NaN where not observed / initialising)
    log_likelihood : (T,) float array
        One-step predictive log density of each normalised observation (NaN likewise).
    """

    observed: NDArray[np.bool_]
    predicted_state: FloatArray
    updated_state: FloatArray
    word: IntArray
    theta: FloatArray
    discrete_abnormality: FloatArray
    log_likelihood: FloatArray


def run(
    model: DBNModel,
    observations: FloatArray,
    n_particles: int,
    rng: np.random.Generator,
    config: MJPFConfig | None = None,
) -> RunResult:
    """Filter a whole series; rows containing NaN are treated as missing observations.

    Parameters
    ----------
    model : DBNModel
    observations : (T, d) float array, raw units, sampled at ``model.dt_s``
    n_particles : int
    rng : numpy Generator
    config : MJPFConfig, optional

    Returns
    -------
    RunResult
    """
    obs = np.asarray(observations, dtype=np.float64)
    if obs.ndim != 2 or obs.shape[1] != model.n_columns:
        raise MJPFError(f"expected (T, {model.n_columns}) observations, got {obs.shape}")
    filt = MJPF(model, n_particles, rng, config)
    results = [filt.step(row if np.all(np.isfinite(row)) else None) for row in obs]
    fields: dict[str, Any] = {
        "observed": np.array([r.observed for r in results], dtype=bool),
        "predicted_state": np.array([r.predicted_state for r in results]),
        "updated_state": np.array([r.updated_state for r in results]),
        "word": np.array([r.word for r in results], dtype=np.int64),
        "theta": np.array([r.theta for r in results]),
        "discrete_abnormality": np.array([r.discrete_abnormality for r in results]),
        "log_likelihood": np.array([r.log_likelihood for r in results]),
    }
    return RunResult(**fields)
