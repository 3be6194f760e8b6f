"""MJPF behaviour: missing and late observations, determinism, input checks."""

from __future__ import annotations

import numpy as np
import pytest

from agents.mjpf import MJPF, LateObservationError, MJPFConfig, MJPFError, PositionNoise, run
from tests.agents.learning.synthetic import standard_scenario


def _warm_pair(seed: int, steps: int) -> tuple[MJPF, MJPF, np.ndarray]:
    sc = standard_scenario()
    obs = sc.normal_lap.observations
    a = MJPF(sc.model, 60, np.random.default_rng(seed))
    b = MJPF(sc.model, 60, np.random.default_rng(seed))
    for z in obs[:steps]:
        a.step(z)
        b.step(z)
    return a, b, obs


def test_missing_observation_widens_covariance_and_keeps_weights() -> None:
    observed, missing, obs = _warm_pair(3, 50)
    weights_before = missing.weights.copy()
    cov_before = missing.particle_position_covs().copy()
    r_obs = observed.step(obs[50])
    r_mis = missing.step(None)
    assert r_obs.observed and not r_mis.observed
    np.testing.assert_array_equal(missing.weights, weights_before)
    assert np.isnan(r_mis.theta) and np.isnan(r_mis.discrete_abnormality)
    np.testing.assert_array_equal(r_mis.predicted_state, r_mis.updated_state)
    # same rng stream ⇒ same predicted words; the unobserved covariance is the prior one
    np.testing.assert_array_equal(observed.words, missing.words)
    np.testing.assert_array_equal(r_obs.predicted_state, r_mis.predicted_state)
    p_mis = missing.particle_position_covs()
    p_obs = observed.particle_position_covs()
    for i in range(missing.n_particles):
        # grows by Q (PSD increase) without an observation, shrinks with one
        assert np.all(np.linalg.eigvalsh(p_mis[i] - cov_before[i]) > 0)
        assert np.all(np.linalg.eigvalsh(p_mis[i] - p_obs[i]) > 0)
    # and it keeps widening while packets are lost
    traces = []
    for _ in range(5):
        missing.step(None)
        traces.append(np.trace(missing.particle_position_covs()[0]))
    assert np.all(np.diff(traces) > 0)


def test_late_observation_predicts_through_the_gap() -> None:
    a, b, obs = _warm_pair(4, 30)
    # a: packets 30..33 lost, 34 arrives; b: told explicitly
    res = a.step_at(34, obs[34])
    assert [r.step for r in res] == [30, 31, 32, 33, 34]
    assert [r.observed for r in res] == [False] * 4 + [True]
    want = [b.step(None) for _ in range(4)] + [b.step(obs[34])]
    for got, ref in zip(res, want, strict=True):
        np.testing.assert_array_equal(got.updated_state, ref.updated_state)
        assert got.theta == ref.theta or (np.isnan(got.theta) and np.isnan(ref.theta))
    assert res[-1].time_s == pytest.approx(3.4)
    with pytest.raises(LateObservationError):
        a.step_at(34, obs[34])
    with pytest.raises(LateObservationError):
        a.step_at(10, obs[10])
    # time stamps: 3.6 s is step 36 (35 lost)
    res = a.step_at_time(3.6 + 1e-9, obs[36])
    assert [r.step for r in res] == [35, 36]


def test_same_seed_same_output_and_nan_rows_are_missing() -> None:
    sc = standard_scenario()
    obs = sc.normal_lap.observations[:300].copy()
    obs[100:110] = np.nan
    r1 = run(sc.model, obs, 80, np.random.default_rng(5))
    r2 = run(sc.model, obs, 80, np.random.default_rng(5))
    for name in ("theta", "discrete_abnormality", "predicted_state", "updated_state", "word"):
        np.testing.assert_array_equal(getattr(r1, name), getattr(r2, name))
    assert not r1.observed[100:110].any() and r1.observed[:100].all()
    assert np.all(np.isnan(r1.theta[100:110]))
    assert np.isnan(r1.theta[0])  # initialisation step
    finite = r1.theta[np.isfinite(r1.theta)]
    assert np.all((finite >= 0) & (finite <= 1))
    r3 = run(sc.model, obs, 80, np.random.default_rng(6))
    assert not np.array_equal(r1.theta, r3.theta, equal_nan=True)


def test_no_observation_before_initialisation() -> None:
    sc = standard_scenario()
    f = MJPF(sc.model, 10, np.random.default_rng(0))
    r = f.step(None)
    assert r.word == -1 and np.all(np.isnan(r.updated_state))
    r = f.step(sc.normal_lap.observations[0])
    assert r.step == 1 and f.initialised
    np.testing.assert_allclose(r.updated_state[:4], sc.normal_lap.observations[0], atol=1e-9)


def test_mjpf_rejects_bad_input() -> None:
    sc = standard_scenario()
    with pytest.raises(MJPFError):
        MJPF(sc.model, 0, np.random.default_rng(0))
    with pytest.raises(MJPFError):
        MJPF(sc.model, 10, np.random.default_rng(0), MJPFConfig(obs_noise_var=-1.0))
    f = MJPF(sc.model, 10, np.random.default_rng(0))
    with pytest.raises(MJPFError):
        f.step(np.zeros(3))
    with pytest.raises(MJPFError):
        run(sc.model, np.zeros((5, 3)), 10, np.random.default_rng(0))


def test_every_words_process_noise_is_a_covariance() -> None:
    """Pooling the position block must not leave any word's Q indefinite."""
    model = standard_scenario().model
    raw = np.asarray(model.word_process_cov)
    for config in (MJPFConfig(), MJPFConfig(position_noise=PositionNoise.WORD)):
        q = MJPF(model, 10, np.random.default_rng(0), config).process_cov
        assert np.linalg.eigvalsh(q).min() >= -1e-12
        d = model.n_columns
        np.testing.assert_array_equal(q[:, d:, d:], raw[:, d:, d:])  # rate blocks untouched
