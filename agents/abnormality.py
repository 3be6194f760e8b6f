"""Abnormality measures: Bhattacharyya / Hellinger distance of Gaussians (eq6-eq7), symmetric KL.

All Gaussian formulas use ``slogdet`` and ``solve``; no determinant or inverse is formed.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class Aggregate(StrEnum):
    """How per-particle Hellinger distances become one θ per step."""

    WEIGHTED_MEAN = "weighted_mean"
    """Σ_i w_i θ_i with the particles' prior weights: the expected distance."""
    MINIMUM = "minimum"
    """min_i θ_i: the best-matching particle (what public code of this line does)."""
    MAP = "map"
    """θ of the particle with the largest posterior weight (the maximum a posteriori one)."""


def bhattacharyya_distance(
    mean1: FloatArray, cov1: FloatArray, mean2: FloatArray, cov2: FloatArray
) -> FloatArray:
    """D_B between N(mean1, cov1) and N(mean2, cov2), broadcasting over leading axes.

    ``D_B = ⅛ Δᵀ Σ⁻¹ Δ + ½ ln(|Σ| / √(|Σ1| |Σ2|))`` with ``Σ = (Σ1 + Σ2) / 2``, ``Δ = μ1 - μ2``.

    Parameters
    ----------
    mean1, mean2 : (..., m) float arrays
    cov1, cov2 : (..., m, m) float arrays, symmetric positive definite

    Returns
    -------
    (...) float array, >= 0 (nats)
    """
    cov = 0.5 * (cov1 + cov2)
    diff = mean1 - mean2
    maha = np.einsum("...i,...i->...", diff, np.linalg.solve(cov, diff[..., None])[..., 0])
    _, ld = np.linalg.slogdet(cov)
    _, ld1 = np.linalg.slogdet(cov1)
    _, ld2 = np.linalg.slogdet(cov2)
    return np.maximum(0.125 * maha + 0.5 * ld - 0.25 * (ld1 + ld2), 0.0)


def hellinger_from_bhattacharyya(distance: FloatArray) -> FloatArray:
    """θ = √(1 − e^(−D_B)), in [0, 1]."""
    return np.sqrt(np.clip(-np.expm1(-np.asarray(distance, dtype=np.float64)), 0.0, 1.0))


def hellinger_distance(
    mean1: FloatArray, cov1: FloatArray, mean2: FloatArray, cov2: FloatArray
) -> FloatArray:
    """Hellinger distance θ = √(1 − BC) of two Gaussians (see :func:`bhattacharyya_distance`)."""
    return hellinger_from_bhattacharyya(bhattacharyya_distance(mean1, cov1, mean2, cov2))


def aggregate(
    theta: FloatArray,
    weights: FloatArray,
    method: Aggregate,
    posterior_weights: FloatArray | None = None,
) -> float:
    """Combine per-particle θ (n,) with normalised prior weights (n,) into one value.

    ``posterior_weights`` (n,) pick the particle of :attr:`Aggregate.MAP` (the prior weights
    when omitted); ties go to the lowest index.
    """
    if method is Aggregate.MINIMUM:
        return float(np.min(theta))
    if method is Aggregate.MAP:
        w = weights if posterior_weights is None else posterior_weights
        return float(theta[int(np.argmax(w))])
    return float(np.dot(weights, theta))


def symmetric_kl(p: FloatArray, q: FloatArray, smoothing: float = 1e-6) -> float:
    """Symmetric Kullback-Leibler divergence KL(p‖q) + KL(q‖p) of two discrete distributions.

    Both are mixed with the uniform distribution, ``(1 - smoothing) p + smoothing / K``, so the
    value is finite when their supports differ.

    Parameters
    ----------
    p, q : (K,) float arrays, each summing to 1
    smoothing : float in (0, 1)

    Returns
    -------
    float, nats, >= 0
    """
    k = p.shape[-1]
    ps = (1.0 - smoothing) * p + smoothing / k
    qs = (1.0 - smoothing) * q + smoothing / k
    return float(np.sum((ps - qs) * (np.log(ps) - np.log(qs))))
