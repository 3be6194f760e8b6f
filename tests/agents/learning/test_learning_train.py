"""The trained DBN on a simulated perimeter-monitoring run (4 laps)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.learning import LearningError, TrainConfig, train
from agents.learning.gng import GNGConfig
from tests.agents.learning.synthetic import DT_S, simulate_run, standard_scenario


def test_trained_model_structure() -> None:
    sc = standard_scenario()
    m = sc.model
    n_s, n_d, n_w = m.state_means.shape[0], m.derivative_means.shape[0], m.n_words
    assert 20 <= n_s <= 35 and 20 <= n_d <= 35  # paper: 35 nodes each
    assert max(n_s, n_d) <= n_w <= n_s * n_d
    # every letter is used by some word, every word was seen
    assert set(m.word_state_letter.tolist()) == set(range(n_s))
    assert set(m.word_derivative_letter.tolist()) == set(range(n_d))
    assert m.word_counts.sum() == sc.training.observations.shape[0] - 1
    assert m.state_counts.sum() == m.derivative_counts.sum() == m.word_counts.sum()
    np.testing.assert_allclose(m.transition.sum(axis=1), 1.0, atol=1e-12)
    # a lap is a cycle: each word leads to a few words only (measured 3.8 on average)
    assert np.mean(np.count_nonzero(m.transition, axis=1)) < 8
    # covariances are well conditioned thanks to the floors
    for covs in (m.state_covs, m.derivative_covs, m.word_process_cov):
        assert np.all(np.linalg.eigvalsh(covs) > 0)
    # normalised training states lie in [0, 1]; state letters cover that box
    assert np.all(m.state_means >= -1e-9) and np.all(m.state_means <= 1 + 1e-9)
    # word controls = mean rates: the x rate averages to ≈ 0 over laps (closed track)
    weighted = np.average(m.word_control, axis=0, weights=m.word_counts)
    assert abs(weighted[0]) < 2e-3
    assert np.all(m.word_mean_dwell_steps >= 1.0)


def test_word_controls_predict_the_lap_speed() -> None:
    sc = standard_scenario()
    m = sc.model
    # |U| in m/s over the x, y columns, sample-weighted, ≈ the simulated mean speed
    speed = np.hypot(
        m.word_control[:, 0] * m.bounds_span[0], m.word_control[:, 1] * m.bounds_span[1]
    )
    mean_speed = np.average(speed, weights=m.word_counts)
    assert mean_speed == pytest.approx(np.mean(sc.training.speed_mps), rel=0.1)


def test_train_rejects_bad_input() -> None:
    obs = simulate_run(0.2, np.random.default_rng(0)).observations
    cfg = TrainConfig(state_gng=GNGConfig(max_nodes=5), derivative_gng=GNGConfig(max_nodes=5))
    with pytest.raises(LearningError):
        train(obs, 0.0, cfg, np.random.default_rng(0))
    bad = obs.copy()
    bad[3, 1] = np.nan
    with pytest.raises(LearningError):
        train(bad, DT_S, cfg, np.random.default_rng(0))
    with pytest.raises(LearningError):
        train(obs, DT_S, TrainConfig(column_names=("a", "b")), np.random.default_rng(0))
    with pytest.raises(LearningError):
        TrainConfig(derivative_feature_weights=(0.0, 0.0))
