"""Words, per-word dynamics, transition matrix and dwell statistics on hand-made sequences."""

from __future__ import annotations

import numpy as np

from agents.learning.words import (
    build_words,
    compact_letters,
    grouped_moments,
    mean_dwell_steps,
    node_gaussians,
    one_step_error_var,
    transition_matrix,
    word_dynamics,
)


def test_build_words_keeps_only_occurring_pairs() -> None:
    s = np.array([0, 0, 1, 1, 2, 0])
    d = np.array([1, 1, 0, 2, 2, 1])
    w = build_words(s, d, n_derivative=3)
    pairs = list(zip(w.state_letter.tolist(), w.derivative_letter.tolist(), strict=True))
    assert pairs == [(0, 1), (1, 0), (1, 2), (2, 2)]
    np.testing.assert_array_equal(w.of_sample, [0, 0, 1, 2, 3, 0])


def test_compact_letters_drops_unused_nodes() -> None:
    letters, kept = compact_letters(np.array([4, 1, 4, 7]))
    np.testing.assert_array_equal(letters, [1, 0, 1, 2])
    np.testing.assert_array_equal(kept, [1, 4, 7])


def test_grouped_moments_equal_loop() -> None:
    rng = np.random.default_rng(0)
    x = rng.standard_normal((200, 3))
    g = rng.integers(0, 5, 200)
    means, covs, counts = grouped_moments(x, g, 6)
    for k in range(5):
        sel = x[g == k]
        np.testing.assert_allclose(means[k], sel.mean(axis=0), atol=1e-12)
        np.testing.assert_allclose(covs[k], np.cov(sel.T, ddof=0), atol=1e-12)
        assert counts[k] == sel.shape[0]
    assert counts[5] == 0 and np.all(means[5] == 0)
    ng = node_gaussians(x, g, 5, floor_var=1e-3)
    np.testing.assert_allclose(ng.covs, covs[:5] + 1e-3 * np.eye(3), atol=1e-15)
    assert np.all(np.linalg.eigvalsh(ng.covs) > 0)


def test_transition_matrix_counts_with_self_transitions_and_fallback() -> None:
    seq = np.array([0, 0, 1, 0, 0, 2])  # word 2 is never left
    t = transition_matrix(seq, 4)  # word 3 never occurs
    expected = np.array(
        [[2 / 4, 1 / 4, 1 / 4, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64
    )
    np.testing.assert_allclose(t, expected)
    np.testing.assert_allclose(t.sum(axis=1), 1.0)


def test_mean_dwell_steps() -> None:
    seq = np.array([0, 0, 0, 1, 0, 2, 2])
    np.testing.assert_allclose(mean_dwell_steps(seq, 3), [2.0, 1.0, 2.0])


def test_word_dynamics_control_is_mean_rate_and_q_is_one_step_error_cov() -> None:
    rng = np.random.default_rng(1)
    dt = 0.1
    rates = rng.standard_normal((300, 2))
    words = rng.integers(0, 3, 300)
    u, q = word_dynamics(rates, words, 3, dt, floor_pos_var=1e-6, floor_rate_var=1e-4)
    for w in range(3):
        sel = rates[words == w]
        np.testing.assert_allclose(u[w], sel.mean(axis=0), atol=1e-12)
        err = np.hstack([(sel - u[w]) * dt, sel - u[w]])
        expected = np.cov(err.T, ddof=0) + np.diag([1e-6, 1e-6, 1e-4, 1e-4])
        np.testing.assert_allclose(q[w], expected, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(q[w]) > 0)
    err_var = one_step_error_var(rates, words, u, dt)
    np.testing.assert_allclose(err_var, np.mean(((rates - u[words]) * dt) ** 2, axis=0))
