"""GNG-U against k-means on a Gaussian mixture, and Fritzke 1997's non-stationary case."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.cluster import KMeans

from agents.learning import GNGConfig, GrowingNeuralGas, LearningError, fit_gng
from agents.learning.gng import nearest_node

N_COMPONENTS = 6
SIGMA = 0.03


def _mixture(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    # well separated centres on a jittered grid in [0, 1]²
    grid = np.array([[0.2, 0.2], [0.5, 0.2], [0.8, 0.2], [0.2, 0.7], [0.5, 0.7], [0.8, 0.7]])
    centres = grid + rng.uniform(-0.05, 0.05, grid.shape)
    data = np.concatenate([c + SIGMA * rng.standard_normal((400, 2)) for c in centres])
    return centres, data


@pytest.mark.parametrize("n_nodes", [12, 30])
def test_gng_quantisation_error_close_to_kmeans(n_nodes: int) -> None:
    centres, data = _mixture(np.random.default_rng(7))
    cb = fit_gng(data, GNGConfig(max_nodes=n_nodes), np.random.default_rng(8))
    assert cb.nodes.shape == (n_nodes, 2)
    gng_qe = float(np.mean(nearest_node(data, cb.nodes)[1]))
    km = KMeans(n_nodes, n_init=10, random_state=0).fit(data)
    km_qe = km.inertia_ / data.shape[0]
    # measured: ratio 1.00-1.05
    assert gng_qe <= 1.2 * km_qe
    # a node within 2 σ of every component centre
    _, d2 = nearest_node(centres, cb.nodes)
    assert np.all(np.sqrt(d2) < 2 * SIGMA)
    # the recorded error history is the QE after each epoch
    assert cb.quantisation_errors[-1] == pytest.approx(gng_qe, rel=1e-12)


def test_gng_convergence_criterion_stops_early() -> None:
    _, data = _mixture(np.random.default_rng(9))
    cfg = GNGConfig(max_nodes=12, rel_tol=0.02, max_epochs=40)
    cb = fit_gng(data, cfg, np.random.default_rng(10))
    qe = cb.quantisation_errors
    assert len(qe) < cfg.max_epochs
    assert abs(qe[-2] - qe[-1]) <= cfg.rel_tol * qe[-2]


def _square(rng: np.random.Generator, x0: float, n: int) -> np.ndarray:
    return rng.uniform(0.0, 1.0, (n, 2)) + np.array([x0, 0.0])


@pytest.mark.parametrize(("utility_k", "expect_left_behind"), [(3.0, False), (None, True)])
def test_utility_removes_nodes_of_abandoned_region(
    utility_k: float | None, expect_left_behind: bool
) -> None:
    rng = np.random.default_rng(11)
    both = np.concatenate([_square(rng, 0.0, 2000), _square(rng, 3.0, 2000)])
    only_b = _square(rng, 3.0, 4000)
    cfg = GNGConfig(max_nodes=20, utility_k=utility_k, max_epochs=4, min_epochs=4)
    gng = GrowingNeuralGas(2, cfg).fit(both, np.random.default_rng(12))
    in_a = gng.codebook().nodes[:, 0] < 1.5
    assert np.count_nonzero(in_a) >= 5  # the first distribution was covered
    gng.fit(only_b, np.random.default_rng(13))
    left_in_a = int(np.count_nonzero(gng.codebook().nodes[:, 0] < 1.5))
    if expect_left_behind:
        assert left_in_a >= 5  # plain GNG: the nodes never win again and stay
    else:
        assert left_in_a == 0
        assert gng.codebook().nodes.shape[0] >= 15  # re-inserted where the data went


def test_gng_same_seed_identical_and_edges_valid() -> None:
    _, data = _mixture(np.random.default_rng(14))
    a = fit_gng(data, GNGConfig(max_nodes=10), np.random.default_rng(3))
    b = fit_gng(data, GNGConfig(max_nodes=10), np.random.default_rng(3))
    np.testing.assert_array_equal(a.nodes, b.nodes)
    np.testing.assert_array_equal(a.edges, b.edges)
    assert np.all(a.edges[:, 0] < a.edges[:, 1])
    assert a.edges.max() < a.nodes.shape[0]


@pytest.mark.parametrize(
    "kwargs",
    [{"max_nodes": 1}, {"eps_winner": 1.5}, {"utility_k": 0.0}, {"min_epochs": 5, "max_epochs": 2}],
)
def test_gng_config_rejects_bad_parameters(kwargs: dict[str, float]) -> None:
    with pytest.raises(LearningError):
        GNGConfig(**kwargs)  # type: ignore[arg-type]


def test_gng_rejects_bad_data() -> None:
    with pytest.raises(LearningError):
        GrowingNeuralGas(3, GNGConfig()).fit(np.zeros((10, 2)), np.random.default_rng(0))
