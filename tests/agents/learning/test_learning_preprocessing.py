"""Normalisation bounds, generalised states and the null-force filter."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from agents.learning import LearningError, fit_bounds, generalised_states
from agents.learning.null_force import null_force_filter, null_force_matrices


def test_bounds_map_training_data_to_unit_interval() -> None:
    rng = np.random.default_rng(0)
    raw = rng.normal([10.0, -3.0, 500.0], [2.0, 0.1, 50.0], (300, 3))
    raw = np.column_stack([raw, np.full(300, 7.5)])  # a constant column
    b = fit_bounds(raw)
    z = b.normalise(raw)
    np.testing.assert_allclose(z[:, :3].min(axis=0), 0.0, atol=1e-15)
    np.testing.assert_allclose(z[:, :3].max(axis=0), 1.0, atol=1e-15)
    np.testing.assert_array_equal(z[:, 3], 0.0)
    assert b.span[3] == 1.0
    np.testing.assert_allclose(b.denormalise(z), raw, rtol=1e-14)
    np.testing.assert_allclose(b.denormalise_rate(np.ones(4)), b.span)


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((1, 3)), np.array([[0.0, np.nan]] * 3)])
def test_bounds_reject_bad_data(bad: np.ndarray) -> None:
    with pytest.raises(LearningError):
        fit_bounds(bad)


def test_generalised_states_eq2() -> None:
    x = np.array([[0.0, 1.0], [0.5, 1.0], [1.5, 0.0]])
    g = generalised_states(x, 0.5)
    np.testing.assert_allclose(g, [[0.5, 1.0, 1.0, 0.0], [1.5, 0.0, 2.0, -2.0]])
    with pytest.raises(LearningError):
        generalised_states(x, 0.0)


def test_null_force_filter_equals_filterpy_and_innovations_carry_dynamics() -> None:
    rng = np.random.default_rng(1)
    t = np.arange(400) * 0.1
    z = np.column_stack([np.sin(t), 0.3 * t]) + 1e-3 * rng.standard_normal((400, 2))
    q, r = 1e-2, 1e-6
    out = null_force_filter(z, q, r)
    a, h = null_force_matrices(2)
    ref = KalmanFilter(dim_x=4, dim_z=2)
    ref.F, ref.H, ref.Q, ref.R = a, h, q * np.eye(4), r * np.eye(2)
    ref.x = np.concatenate([z[0], np.zeros(2)])
    ref.P = np.diag([r, r, q, q])
    for k in range(1, 400):
        ref.predict()
        np.testing.assert_allclose(out.innovations[k], z[k] - ref.x[:2], atol=1e-12)
        ref.update(z[k])
        np.testing.assert_allclose(out.states[k], ref.x[:2], atol=1e-12)
    # with q >> r the gain is ≈ 1 - r / q and the innovations are the backward differences of
    # eq2 to within that fraction of a step (steps here ≈ 0.1)
    np.testing.assert_allclose(out.innovations[1:], np.diff(z, axis=0), atol=3e-5)
