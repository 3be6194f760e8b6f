"""The null-force initial filter: a Kalman filter that assumes the state does not change.

Generalised state [X, Ẋ], A = [[I, 0], [0, 0]], H = [I, 0]. Its innovations are the "errors" that
carry the dynamics; divided by the sampling period they are the derivative samples clustered by the
derivative GNG.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents import kalman

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class NullForceResult:
    """Output of :func:`null_force_filter`.

    Attributes
    ----------
    states : (T, d) float array
        Filtered states X_k (position part of the posterior mean), normalised units.
    innovations : (T, d) float array
        ``z_k - H x_{k|k-1}``; row 0 is zero (the filter starts on the first observation).
    """

    states: FloatArray
    innovations: FloatArray


def null_force_matrices(d: int) -> tuple[FloatArray, FloatArray]:
    """Transition A = [[I, 0], [0, 0]] (2d, 2d) and observation H = [I, 0] (d, 2d)."""
    transition = np.zeros((2 * d, 2 * d))
    transition[:d, :d] = np.eye(d)
    obs_matrix = np.hstack([np.eye(d), np.zeros((d, d))])
    return transition, obs_matrix


def null_force_filter(
    observations: FloatArray, process_var: float, obs_var: float
) -> NullForceResult:
    """Run the null-force filter over a normalised observation sequence.

    Parameters
    ----------
    observations : (T, d) float array
        Normalised observations.
    process_var : float
        Process-noise variance of every generalised-state component, normalised units².
    obs_var : float
        Observation-noise variance per column, normalised units².

    Returns
    -------
    NullForceResult
    """
    z = np.asarray(observations, dtype=np.float64)
    t_len, d = z.shape
    transition, obs_matrix = null_force_matrices(d)
    process_cov = process_var * np.eye(2 * d)
    obs_cov = obs_var * np.eye(d)
    mean = np.concatenate([z[0], np.zeros(d)])
    cov = np.diag(np.concatenate([np.full(d, obs_var), np.full(d, process_var)]))
    states = np.empty((t_len, d))
    innovations = np.zeros((t_len, d))
    states[0] = z[0]
    for k in range(1, t_len):
        mean, cov = kalman.predict(mean, cov, transition, process_cov)
        innovations[k] = z[k] - mean[:d]
        mean, cov, _ = kalman.update(mean, cov, z[k], obs_matrix, obs_cov)
        states[k] = mean[:d]
    return NullForceResult(states=states, innovations=innovations)
