"""Step many MJPFs of one model at once, with the floats of stepping them one by one.

A neighbour-limited awareness bank runs several filters of the same vehicle (one per observer
that hears it); each steps on its own observation with its own random stream. At a few hundred
particles the per-step cost of one filter is mostly numpy call overhead, so stepping B of them
through one set of (B, n, ...) array operations costs little more than stepping one.

Exactness: every value is computed by the same floating-point operation on the same operands
as in :meth:`agents.mjpf.MJPF.step`. Element-wise operations, ``searchsorted``/``take``,
maxima and LAPACK calls per matrix give the same result whatever the batch shape; reductions
over the particle axis are taken along the last, contiguous axis of a C-ordered (B, n) array,
which numpy sums row by row with the pairwise summation of a 1-D array of length n. Operations
whose kernel may depend on the operand shapes (BLAS ``@``, ``einsum``) are called per filter
with the scalar step's shapes. Each filter draws from its own ``rng`` in the scalar step's order
(the word draws, then a resampling draw if it resamples). ``tests/agents/test_mjpf_batch.py``
checks bit equality with the one-by-one loop.

The batch path covers the common case (initialised, pooled position noise, ε = 0, a finite
observation); any other step is delegated to :meth:`agents.mjpf.MJPF.step`. This module reads
the filter's internals on purpose: it is the filter's step, written for a batch axis.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from agents.abnormality import Aggregate, aggregate, hellinger_from_bhattacharyya
from agents.kalman import LOG_2PI, joseph_position_update, slogdet_stacked, solve_stacked
from agents.mjpf import MJPF, MJPFConfig, StepResult

FloatArray = NDArray[np.float64]


def _batchable(filt: MJPF, observation: FloatArray | None) -> FloatArray | None:
    """The normalised observation if ``filt``'s next step can take the batch path, else None."""
    if observation is None or not filt.initialised or not filt._pooled:
        return None
    if filt.config.jump_probability != 0.0 or filt.cov_table.shape[0] != 1:
        return None
    z = np.asarray(observation, dtype=np.float64)
    if z.shape != (filt.d,) or not np.isfinite(z).all():
        return None
    zn: FloatArray = (z - filt._bounds_low) / filt._bounds_span
    return zn


def step_many(
    filters: Sequence[MJPF], observations: Sequence[FloatArray | None]
) -> list[StepResult]:
    """``[f.step(z) for f, z in zip(filters, observations)]``, batched where possible.

    Parameters
    ----------
    filters : sequence of MJPF
        Distinct filters (each steps once).
    observations : sequence of (d,) float arrays or None
        Raw observation of each filter's next step.

    Returns
    -------
    list of StepResult
        In the order of ``filters``.
    """
    if len(filters) != len(observations):
        raise ValueError(f"expected one observation per filter, got {len(observations)}")
    if len({id(f) for f in filters}) != len(filters):
        raise ValueError("expected distinct filters (a filter steps once per call)")
    results: list[StepResult | None] = [None] * len(filters)
    groups: dict[tuple[int, MJPFConfig, int], list[tuple[int, FloatArray]]] = {}
    for k, (filt, obs) in enumerate(zip(filters, observations, strict=True)):
        zn = _batchable(filt, obs)
        if zn is None:
            results[k] = filt.step(obs)
        else:
            key = (id(filt.model), filt.config, filt.n_particles)
            groups.setdefault(key, []).append((k, zn))
    for members in groups.values():
        if len(members) == 1:
            k, _ = members[0]
            results[k] = filters[k].step(observations[k])
            continue
        batch = [filters[k] for k, _ in members]
        stepped = _step_batch(batch, [zn for _, zn in members])
        for (k, _), result in zip(members, stepped, strict=True):
            results[k] = result
    return [r for r in results if r is not None]


def _step_batch(filters: list[MJPF], zns: list[FloatArray]) -> list[StepResult]:
    """One observed step of B filters of one model (see :func:`_batchable`), (B,) results."""
    f0 = filters[0]
    b_count = len(filters)
    d, n, nw = f0.d, f0.n_particles, f0._n_words
    zn = np.array(zns)  # (B, d)
    u = np.empty((b_count, n))
    for b, filt in enumerate(filters):
        filt.step_index += 1
        u[b] = filt.rng.random(n)
    words = np.array([filt.words for filt in filters])
    pos = f0._trans_keys.searchsorted(words + u, side="right")
    new_words = f0._trans_cols.take(np.minimum(pos, f0._trans_cols.size - 1))  # (B, n)
    cov_table = np.array([filt.cov_table for filt in filters])  # (B, 1, d, d)
    q_pp0 = np.array([filt._q_pp0 for filt in filters])[:, None]  # (B, 1, d, d)
    prior_pp = cov_table + q_pp0
    control = f0._control.take(new_words, axis=0)  # (B, n, d)
    means = np.array([filt.means for filt in filters])
    prior_mean = np.empty_like(means)
    prior_mean[:, :, :d] = means[:, :, :d] + control * f0.dt_s
    prior_mean[:, :, d:] = control
    prior_w = np.array([filt.weights for filt in filters])  # (B, n)
    log_weights = np.array([filt.log_weights for filt in filters])
    obs_cov = np.array([filt.obs_cov for filt in filters])[:, None]  # (B, 1, d, d)
    obs_logdet = np.array([filt._obs_logdet for filt in filters])[:, None]  # (B, 1)

    pu = joseph_position_update(prior_pp, obs_cov)  # (B, 1, ...)
    innovation = zn[:, None, :] - prior_mean[:, :, :d]  # (B, n, d)
    whitened = innovation @ pu.innovation_precision[:, 0]
    pos_step = whitened @ prior_pp[:, 0]
    maha = np.einsum("bni,bni->bn", innovation, whitened)
    vel_step = np.einsum("bnij,bnj->bni", f0._q_vp.take(new_words, axis=0), whitened)
    innovation_logdet = pu.innovation_logdet  # (B, 1): one value per filter
    loglik = -0.5 * (maha + innovation_logdet + d * LOG_2PI)
    post_mean = np.empty_like(prior_mean)
    post_mean[:, :, :d] = prior_mean[:, :, :d] + pos_step
    post_mean[:, :, d:] = control + vel_step

    log_term = 0.5 * (pu.innovation_logdet - d * np.log(2.0)) - 0.25 * (
        pu.prior_logdet + obs_logdet
    )
    theta_i = hellinger_from_bhattacharyya(np.maximum(0.25 * maha + log_term, 0.0))
    theta_w = log_weights + loglik
    top = theta_w.max(axis=1)
    shifted = theta_w - top[:, None]
    total = np.exp(shifted).sum(axis=1)
    log_total = np.log(total)
    log_w = shifted
    log_w -= log_total[:, None]
    w = np.exp(log_w)
    ess_all = (1.0 / (w * w).sum(axis=1)).tolist()
    predicted = _state_raw(f0, np.matmul(prior_w[:, None, :], prior_mean)[:, 0])
    updated = _state_raw(f0, np.matmul(w[:, None, :], post_mean)[:, 0])
    log_pred = [float(t) + float(lt) for t, lt in zip(top, log_total, strict=True)]
    theta = _aggregate(filters, theta_i, prior_w, theta_w)

    offsets = (np.arange(b_count) * nw)[:, None]
    flat_words = (new_words + offsets).ravel()
    predicted_words = np.bincount(flat_words, prior_w.ravel(), b_count * nw).astype(np.float64)
    predicted_words = predicted_words.reshape(b_count, nw)
    word = np.bincount(flat_words, w.ravel(), b_count * nw).reshape(b_count, nw).argmax(axis=1)
    support = _normalise_log(_word_log_support(filters, zn))
    discrete = _symmetric_kl(predicted_words, support, f0.config.kl_smoothing)

    out: list[StepResult] = []
    rebuild: list[MJPF] = []
    for b, filt in enumerate(filters):
        ess = ess_all[b]
        resampled = filt._commit(
            new_words[b], post_mean[b], pu.posterior_pp[b], filt.cov_id.astype(np.int64),
            w[b], log_w[b], ess,
        )  # fmt: skip
        if filt._rescale_noise(zn[b]):
            rebuild.append(filt)
        result = StepResult(
            filt.step_index, filt.step_index * filt.dt_s, True, predicted[b], updated[b],
            int(word[b]), theta[b], discrete[b], ess, bool(resampled), log_pred[b],
        )  # fmt: skip
        out.append(result)
    _set_letter_support(rebuild)
    return out


def _state_raw(f0: MJPF, state_n: FloatArray) -> FloatArray:
    """:meth:`MJPF._state_raw` of (B, 2d) normalised states."""
    d = f0.d
    out = np.empty_like(state_n)
    out[:, :d] = state_n[:, :d] * f0._bounds_span + f0._bounds_low
    out[:, d:] = state_n[:, d:] * f0._bounds_span
    return out


def _aggregate(
    filters: list[MJPF], theta_i: FloatArray, prior_w: FloatArray, theta_w: FloatArray
) -> list[float]:
    """θ of each filter (:func:`agents.abnormality.aggregate` row by row)."""
    method = filters[0].config.aggregate
    if method is Aggregate.MINIMUM:
        return [float(t) for t in theta_i.min(axis=1)]
    if method is Aggregate.MAP:
        pick = theta_w.argmax(axis=1)
        return [float(theta_i[b, k]) for b, k in enumerate(pick.tolist())]
    return [
        aggregate(t, pw, method, tw) for t, pw, tw in zip(theta_i, prior_w, theta_w, strict=True)
    ]


def _word_log_support(filters: list[MJPF], zn: FloatArray) -> FloatArray:
    """:meth:`MJPF._word_log_support` of B filters of one model, (B, W)."""
    f0 = filters[0]
    diff = zn[:, None, :] - f0._state_means  # (B, S, d)
    prec = np.array([f._letter_prec for f in filters])
    maha = np.einsum("bsi,bsij,bsj->bs", diff, prec, diff)
    letter_ll = -0.5 * (maha + np.array([f._letter_logdet for f in filters]))
    out: FloatArray = letter_ll.take(f0._word_letter, axis=1) + f0._log_word_prior
    return out


def _normalise_log(log_p: FloatArray) -> FloatArray:
    """:meth:`MJPF._normalise_log` row by row, (B, K)."""
    p = np.exp(log_p - log_p.max(axis=1)[:, None])
    out: FloatArray = p / p.sum(axis=1)[:, None]
    return out


def _symmetric_kl(p: FloatArray, q: FloatArray, smoothing: float) -> list[float]:
    """:func:`agents.abnormality.symmetric_kl` row by row."""
    k = p.shape[-1]
    ps = (1.0 - smoothing) * p + smoothing / k
    qs = (1.0 - smoothing) * q + smoothing / k
    return ((ps - qs) * (np.log(ps) - np.log(qs))).sum(axis=1).tolist()


def _set_letter_support(filters: list[MJPF]) -> None:
    """:meth:`MJPF._set_letter_support` of several filters of one model in one LAPACK batch."""
    todo: list[MJPF] = []
    for filt in filters:
        cache = filt.support_cache
        hit = cache.get(filt.obs_cov.tobytes()) if cache is not None else None
        if hit is None:
            todo.append(filt)
        else:
            filt._letter_prec, filt._letter_logdet = hit
    if not todo:
        return
    f0 = todo[0]
    s_cov = f0._state_covs + np.array([f.obs_cov for f in todo])[:, None]  # (B, S, d, d)
    eye = np.broadcast_to(f0._eye_stack[0], s_cov.shape)
    prec = solve_stacked(s_cov, eye)
    logdet = slogdet_stacked(s_cov)
    for b, filt in enumerate(todo):
        filt._letter_prec, filt._letter_logdet = prec[b], logdet[b]
        if filt.support_cache is not None:
            filt.support_cache.put(filt.obs_cov.tobytes(), (prec[b], logdet[b]))
