"""Letters, words, per-word dynamics and the word transition matrix (eq3-eq5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class NodeGaussians:
    """One Gaussian per letter (GNG node) from the samples assigned to it.

    Attributes
    ----------
    means : (G, d) float array
    covs : (G, d, d) float array
        Sample covariance (ddof 0) plus ``floor_var · I``.
    counts : (G,) int array
        Samples assigned to each letter (all >= 1).
    """

    means: FloatArray
    covs: FloatArray
    counts: IntArray


def compact_letters(letters: IntArray) -> tuple[IntArray, IntArray]:
    """Renumber letters 0..G-1 keeping only nodes that won at least one sample.

    Returns
    -------
    letters : (T,) int array
        Renumbered letters.
    kept : (G,) int array
        Original node index of each kept letter, ascending.
    """
    kept, renumbered = np.unique(letters, return_inverse=True)
    return renumbered.astype(np.int64), kept.astype(np.int64)


def grouped_moments(
    samples: FloatArray, groups: IntArray, n_groups: int
) -> tuple[FloatArray, FloatArray, IntArray]:
    """Per-group mean (G, d), ddof-0 covariance (G, d, d) and count (G,) of ``samples`` (T, d)."""
    counts = np.bincount(groups, minlength=n_groups).astype(np.int64)
    d = samples.shape[1]
    sums = np.zeros((n_groups, d))
    np.add.at(sums, groups, samples)
    safe = np.maximum(counts, 1)[:, None]
    means = sums / safe
    centred = samples - means[groups]
    outer = np.zeros((n_groups, d, d))
    np.add.at(outer, groups, centred[:, :, None] * centred[:, None, :])
    covs = outer / safe[:, :, None]
    return means, covs, counts


def node_gaussians(
    samples: FloatArray, letters: IntArray, n_letters: int, floor_var: float
) -> NodeGaussians:
    """Gaussians of the letters: mean and floored covariance of each letter's samples."""
    means, covs, counts = grouped_moments(samples, letters, n_letters)
    covs = covs + floor_var * np.eye(samples.shape[1])
    return NodeGaussians(means=means, covs=covs, counts=counts)


@dataclass(frozen=True)
class Words:
    """Occurring (state letter, derivative letter) pairs.

    Attributes
    ----------
    state_letter, derivative_letter : (W,) int arrays
        Letters of each word, sorted by (state letter, derivative letter).
    of_sample : (T,) int array
        Word of each training sample.
    """

    state_letter: IntArray
    derivative_letter: IntArray
    of_sample: IntArray


def build_words(state_letters: IntArray, derivative_letters: IntArray, n_derivative: int) -> Words:
    """Words (eq4) = the letter pairs that actually occur in the training sequence."""
    key = state_letters.astype(np.int64) * n_derivative + derivative_letters
    unique, of_sample = np.unique(key, return_inverse=True)
    return Words(
        state_letter=(unique // n_derivative).astype(np.int64),
        derivative_letter=(unique % n_derivative).astype(np.int64),
        of_sample=of_sample.astype(np.int64),
    )


def word_dynamics(
    rates: FloatArray,
    of_sample: IntArray,
    n_words: int,
    dt_s: float,
    floor_pos_var: float,
    floor_rate_var: float,
) -> tuple[FloatArray, FloatArray]:
    """Per-word control U (eq5) and process noise Q.

    U(w) is the mean derivative of the word's samples. With the prediction
    ``X_k = X_{k-1} + U Δk``, ``Ẋ_k = U``, the one-step errors of a sample are
    ``[(Ẋ_k - U) Δk, Ẋ_k - U]``; Q is their covariance plus a diagonal floor.

    Parameters
    ----------
    rates : (T, d) float array
        Derivative samples Ẋ, normalised units per second.
    of_sample : (T,) int array
    n_words : int
    dt_s : float
        Sampling period, s.
    floor_pos_var, floor_rate_var : float
        Floor added to the position block (normalised²) and to the rate block ((1/s)²).

    Returns
    -------
    control : (W, d) float array, normalised units per second
    process_cov : (W, 2d, 2d) float array
    """
    control, rate_cov, _ = grouped_moments(rates, of_sample, n_words)
    d = rates.shape[1]
    process_cov = np.empty((n_words, 2 * d, 2 * d))
    process_cov[:, :d, :d] = rate_cov * dt_s**2
    process_cov[:, :d, d:] = rate_cov * dt_s
    process_cov[:, d:, :d] = rate_cov * dt_s
    process_cov[:, d:, d:] = rate_cov
    floor = np.diag(np.concatenate([np.full(d, floor_pos_var), np.full(d, floor_rate_var)]))
    return control, process_cov + floor


def transition_matrix(of_sample: IntArray, n_words: int) -> FloatArray:
    """Row-normalised counts of consecutive word pairs, self-transitions included.

    A word that is never left in the training data (only possible for the last sample's word)
    gets the self-transition 1 as its fallback row.

    Returns
    -------
    (W, W) float array, rows sum to 1
    """
    counts = np.zeros((n_words, n_words))
    np.add.at(counts, (of_sample[:-1], of_sample[1:]), 1.0)
    totals = counts.sum(axis=1)
    never_left = totals == 0.0
    counts[never_left, never_left] = 1.0
    totals[never_left] = 1.0
    return counts / totals[:, None]


def mean_dwell_steps(of_sample: IntArray, n_words: int) -> FloatArray:
    """Mean length, in samples, of the uninterrupted runs spent in each word (time-in-word)."""
    change = np.flatnonzero(np.diff(of_sample) != 0) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [of_sample.size]]))
    run_words = of_sample[starts]
    total = np.bincount(run_words, weights=lengths, minlength=n_words)
    runs = np.bincount(run_words, minlength=n_words)
    return total / np.maximum(runs, 1)


def one_step_error_var(
    rates: FloatArray, of_sample: IntArray, control: FloatArray, dt_s: float
) -> FloatArray:
    """Per-column mean squared one-step position error ``((Ẋ_k - U(w_k)) Δk)²``, normalised².

    Parameters
    ----------
    rates : (T, d) float array, normalised units per second
    of_sample : (T,) int array
    control : (W, d) float array
    dt_s : float

    Returns
    -------
    (d,) float array
    """
    errors = (rates - control[of_sample]) * dt_s
    return np.mean(errors**2, axis=0)
