"""Batched linear Kalman filter steps (predict, Joseph-form update) in numpy.

Every function broadcasts over leading batch axes: means are (..., n), covariances (..., n, n),
observations (..., m). Units are whatever the caller's state uses; nothing here is stochastic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

LOG_2PI = float(np.log(2.0 * np.pi))
"""ln 2π, of every Gaussian log-density."""

# numpy.linalg's solve / cholesky / slogdet are thin wrappers around these gufuncs (type checks,
# an errstate that turns a singular or indefinite input into LinAlgError): at d = 4 the wrapper
# costs 3-4x the LAPACK call, and the MJPF calls them at every step. Calling the gufunc gives
# the same LAPACK routine on the same buffers, hence the same floats; a failure (NaN out) is
# re-run through the public function, which raises the error it always raised.
_gufuncs: Any = getattr(np.linalg, "_umath_linalg", None)


def solve_stacked(a: FloatArray, b: FloatArray) -> FloatArray:
    """``np.linalg.solve(a, b)`` for float64 stacks (..., m, m) and (..., m, k)."""
    if _gufuncs is None:
        return np.asarray(np.linalg.solve(a, b), dtype=np.float64)
    with np.errstate(invalid="ignore"):
        out: FloatArray = _gufuncs.solve(a, b, signature="dd->d")
    if np.isnan(out).any():
        return np.asarray(np.linalg.solve(a, b), dtype=np.float64)
    return out


def cholesky_stacked(a: FloatArray) -> FloatArray:
    """``np.linalg.cholesky(a)`` (lower factor) for a float64 stack (..., m, m)."""
    if _gufuncs is None:
        return np.asarray(np.linalg.cholesky(a), dtype=np.float64)
    with np.errstate(invalid="ignore"):
        out: FloatArray = _gufuncs.cholesky_lo(a, signature="d->d")
    if np.isnan(out).any():
        return np.asarray(np.linalg.cholesky(a), dtype=np.float64)
    return out


def slogdet_stacked(a: FloatArray) -> FloatArray:
    """``np.linalg.slogdet(a)[1]`` (ln |det|) for a float64 stack (..., m, m)."""
    if _gufuncs is None:
        return np.asarray(np.linalg.slogdet(a)[1], dtype=np.float64)
    with np.errstate(invalid="ignore"):
        out: FloatArray = _gufuncs.slogdet(a, signature="d->dd")[1]
    return out


@dataclass(frozen=True)
class CovarianceUpdate:
    """Observation-independent part of a Kalman update.

    Attributes
    ----------
    gain : (..., n, m) float array
        Kalman gain ``K = P Hᵀ S⁻¹``.
    posterior_cov : (..., n, n) float array
        Joseph-form posterior ``(I - K H) P (I - K H)ᵀ + K R Kᵀ``.
    innovation_cov : (..., m, m) float array
        ``S = H P Hᵀ + R``.
    innovation_precision : (..., m, m) float array
        ``S⁻¹`` obtained by a linear solve against the identity.
    innovation_logdet : (...) float array
        ``ln |S|`` from ``slogdet``.
    """

    gain: FloatArray
    posterior_cov: FloatArray
    innovation_cov: FloatArray
    innovation_precision: FloatArray
    innovation_logdet: FloatArray


def predict(
    mean: FloatArray,
    cov: FloatArray,
    transition: FloatArray,
    process_cov: FloatArray,
    offset: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Kalman prediction ``x' = F x + offset``, ``P' = F P Fᵀ + Q``.

    Parameters
    ----------
    mean : (..., n) float array
    cov : (..., n, n) float array
    transition : (n, n) float array
        State transition matrix F.
    process_cov : (..., n, n) float array
        Process noise covariance Q.
    offset : (..., n) float array, optional
        Control contribution ``B u``.

    Returns
    -------
    mean, cov : (..., n), (..., n, n) float arrays
    """
    mean_pred = mean @ transition.T
    if offset is not None:
        mean_pred = mean_pred + offset
    cov_pred = transition @ cov @ transition.T + process_cov
    return mean_pred, cov_pred


def covariance_update(
    prior_cov: FloatArray, obs_matrix: FloatArray, obs_cov: FloatArray
) -> CovarianceUpdate:
    """Gain and Joseph-form posterior covariance; they do not depend on the observed value.

    Parameters
    ----------
    prior_cov : (..., n, n) float array
    obs_matrix : (m, n) float array
        Observation matrix H.
    obs_cov : (m, m) float array
        Observation noise covariance R.

    Returns
    -------
    CovarianceUpdate
    """
    n = prior_cov.shape[-1]
    m = obs_matrix.shape[0]
    ph_t = prior_cov @ obs_matrix.T
    innovation_cov = obs_matrix @ ph_t + obs_cov
    innovation_cov = 0.5 * (innovation_cov + np.swapaxes(innovation_cov, -1, -2))
    eye_m = np.broadcast_to(np.eye(m), innovation_cov.shape)
    precision = np.asarray(np.linalg.solve(innovation_cov, eye_m), dtype=np.float64)
    gain = ph_t @ precision
    i_kh = np.eye(n) - gain @ obs_matrix
    posterior = i_kh @ prior_cov @ np.swapaxes(i_kh, -1, -2) + gain @ obs_cov @ np.swapaxes(
        gain, -1, -2
    )
    _, logdet = np.linalg.slogdet(innovation_cov)
    return CovarianceUpdate(
        gain=gain,
        posterior_cov=posterior,
        innovation_cov=innovation_cov,
        innovation_precision=precision,
        innovation_logdet=logdet,
    )


def gaussian_log_likelihood(
    innovation: FloatArray, precision: FloatArray, logdet: FloatArray
) -> FloatArray:
    """Log density of an innovation under N(0, S), given S⁻¹ and ln|S|.

    Parameters
    ----------
    innovation : (..., m) float array
    precision : (..., m, m) float array
    logdet : (...) float array

    Returns
    -------
    (...) float array, natural log
    """
    m = innovation.shape[-1]
    maha = np.einsum("...i,...ij,...j->...", innovation, precision, innovation)
    return -0.5 * (maha + logdet + m * LOG_2PI)


def update(
    mean: FloatArray,
    cov: FloatArray,
    observation: FloatArray,
    obs_matrix: FloatArray,
    obs_cov: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Joseph-form Kalman update.

    Parameters
    ----------
    mean : (..., n) float array
    cov : (..., n, n) float array
    observation : (..., m) float array
    obs_matrix : (m, n) float array
    obs_cov : (m, m) float array

    Returns
    -------
    mean, cov, log_likelihood : (..., n), (..., n, n), (...) float arrays
        Posterior moments and ``ln N(z; H x, S)`` of the observation.
    """
    cu = covariance_update(cov, obs_matrix, obs_cov)
    innovation = observation - mean @ obs_matrix.T
    mean_post = mean + np.einsum("...ij,...j->...i", cu.gain, innovation)
    loglik = gaussian_log_likelihood(innovation, cu.innovation_precision, cu.innovation_logdet)
    return mean_post, cu.posterior_cov, loglik


@dataclass(frozen=True)
class PositionUpdate:
    """Joseph-form update restricted to the position block (H = [I, 0]).

    Attributes
    ----------
    gain : (..., d, d) float array
        Position rows of the Kalman gain, ``K_p = P⁻_pp S⁻¹``.
    posterior_pp : (..., d, d) float array
        Position block of the Joseph posterior, ``(I - K_p) P⁻_pp (I - K_p)ᵀ + K_p R K_pᵀ``.
    innovation_precision : (..., d, d) float array
        ``S⁻¹`` with ``S = P⁻_pp + R``.
    innovation_logdet, prior_logdet : (...) float arrays
        ``ln |S|`` and ``ln |P⁻_pp|`` (from Cholesky factors).
    """

    gain: FloatArray
    posterior_pp: FloatArray
    innovation_precision: FloatArray
    innovation_logdet: FloatArray
    prior_logdet: FloatArray


def joseph_position_update(prior_pp: FloatArray, obs_cov: FloatArray) -> PositionUpdate:
    """Position block of a Joseph-form update with H = [I, 0].

    For a generalised state [X, Ẋ] observed through H = [I, 0], the position block of the
    full Joseph posterior ``(I - K H) P⁻ (I - K H)ᵀ + K R Kᵀ`` involves only ``P⁻_pp`` and
    ``K_p``; the rate rows of the gain are ``K_v = P⁻_vp S⁻¹``. When the dynamics discard the
    rate half (A = [[I, 0], [0, 0]]) this block is all the next prediction needs.

    Parameters
    ----------
    prior_pp : (..., d, d) float array
        Position block of the prior covariance.
    obs_cov : (d, d) float array
        R.

    Returns
    -------
    PositionUpdate
    """
    d = prior_pp.shape[-1]
    innov_cov = prior_pp + obs_cov
    eye = np.eye(d)
    precision = solve_stacked(innov_cov, np.broadcast_to(eye, innov_cov.shape))
    gain = prior_pp @ precision
    i_k = eye - gain
    posterior = i_k @ prior_pp @ i_k.swapaxes(-1, -2) + gain @ obs_cov @ gain.swapaxes(-1, -2)
    pair = np.empty((2, *innov_cov.shape))
    pair[0] = innov_cov
    pair[1] = prior_pp
    chol = cholesky_stacked(pair)
    logdets = 2.0 * np.log(chol.diagonal(0, -2, -1)).sum(axis=-1)
    return PositionUpdate(
        gain=gain,
        posterior_pp=posterior,
        innovation_precision=precision,
        innovation_logdet=logdets[0],
        prior_logdet=logdets[1],
    )
