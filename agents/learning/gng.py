"""Growing Neural Gas with utility (Fritzke 1995 GNG, Fritzke 1997 GNG-U).

The per-signal adaptation is inherently sequential; each step is a handful of vectorised numpy
operations over a fixed-capacity node table (``max_nodes`` rows, an ``active`` mask and an edge-age
matrix with -1 for "no edge"), so no Python loop runs over nodes or edges.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents.learning.errors import LearningError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class GNGConfig:
    """Parameters of GNG-U (names follow Fritzke's papers).

    Attributes
    ----------
    max_nodes : int
        Node budget; insertion stops there (the paper: 35).
    insertion_period : int
        λ, signals between insertions (and between utility checks).
    eps_winner, eps_neighbour : float
        ε_b, ε_n, learning rates of the winner and of its topological neighbours.
    max_edge_age : int
        a_max, edges older than this are removed.
    insertion_error_decay : float
        α, factor applied to the errors of q and f at an insertion.
    error_decay : float
        β, every signal all errors and utilities are multiplied by ``1 - β``.
    utility_k : float or None
        k of GNG-U: at every insertion period the lowest-utility node i is removed if
        ``E_max > k · U_i``. None disables the utility criterion (plain GNG).
    max_epochs : int
        Upper bound on passes over the data.
    min_epochs : int
        Passes always made before the convergence test.
    rel_tol : float
        Convergence: the node budget is reached and the quantisation error (mean squared
        distance to the nearest node) changed by less than this fraction over the last epoch.
    """

    max_nodes: int = 35
    insertion_period: int = 50
    eps_winner: float = 0.05
    eps_neighbour: float = 0.0006
    max_edge_age: int = 50
    insertion_error_decay: float = 0.5
    error_decay: float = 0.0005
    utility_k: float | None = 3.0
    max_epochs: int = 30
    min_epochs: int = 2
    rel_tol: float = 0.01

    def __post_init__(self) -> None:
        if self.max_nodes < 2:
            raise LearningError(f"expected max_nodes >= 2, got {self.max_nodes}")
        if self.insertion_period < 1 or self.max_edge_age < 1:
            raise LearningError("expected insertion_period >= 1 and max_edge_age >= 1")
        for name in ("eps_winner", "eps_neighbour", "insertion_error_decay", "error_decay"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise LearningError(f"expected {name} in [0, 1], got {value}")
        if self.utility_k is not None and self.utility_k <= 0.0:
            raise LearningError(f"expected utility_k > 0 or None, got {self.utility_k}")
        if self.max_epochs < 1 or not 0 <= self.min_epochs <= self.max_epochs:
            raise LearningError("expected 1 <= max_epochs and 0 <= min_epochs <= max_epochs")


@dataclass(frozen=True)
class Codebook:
    """Result of a GNG run.

    Attributes
    ----------
    nodes : (G, dim) float array
        Reference vectors of the active nodes, in the training data's units.
    edges : (E, 2) int array
        Undirected edges between node indices (i < j).
    quantisation_errors : (epochs,) float array
        Mean squared distance to the nearest node after each epoch.
    """

    nodes: FloatArray
    edges: IntArray
    quantisation_errors: FloatArray


def nearest_node(data: FloatArray, nodes: FloatArray) -> tuple[IntArray, FloatArray]:
    """Index of, and squared distance to, the nearest node for every row of ``data``.

    Parameters
    ----------
    data : (T, dim) float array
    nodes : (G, dim) float array

    Returns
    -------
    index : (T,) int array
    sq_distance : (T,) float array
    """
    d2 = (
        np.einsum("ij,ij->i", data, data)[:, None]
        - 2.0 * data @ nodes.T
        + np.einsum("ij,ij->i", nodes, nodes)[None, :]
    )
    index = np.argmin(d2, axis=1)
    best = np.maximum(d2[np.arange(data.shape[0]), index], 0.0)
    return index.astype(np.int64), best


class GrowingNeuralGas:
    """Mutable GNG-U training state; call :meth:`fit` (possibly repeatedly) then :meth:`codebook`.

    Parameters
    ----------
    dim : int
        Dimension of the signals.
    config : GNGConfig
    """

    def __init__(self, dim: int, config: GNGConfig) -> None:
        m = config.max_nodes
        self.config = config
        self.weights = np.zeros((m, dim))
        self.error = np.zeros(m)
        self.utility = np.zeros(m)
        self.active = np.zeros(m, dtype=bool)
        self.penalty = np.full(m, np.inf)  # 0 for active nodes, inf for free slots
        self.age = np.full((m, m), -1, dtype=np.int64)
        self.signals_seen = 0
        self.qe_history: list[float] = []

    def _activate(self, slot: int, weight: FloatArray) -> None:
        self.weights[slot] = weight
        self.error[slot] = 0.0
        self.utility[slot] = 0.0
        self.active[slot] = True
        self.penalty[slot] = 0.0

    def _remove_node(self, slot: int) -> None:
        self.active[slot] = False
        self.penalty[slot] = np.inf
        self.age[slot, :] = -1
        self.age[:, slot] = -1
        self.error[slot] = 0.0
        self.utility[slot] = 0.0

    def _remove_isolated(self, candidates: IntArray) -> None:
        for c in candidates:
            if self.active[c] and not np.any(self.age[c] >= 0):
                self._remove_node(int(c))

    def _initialise(self, data: FloatArray, rng: np.random.Generator) -> None:
        first, second = rng.choice(data.shape[0], size=2, replace=False)
        self._activate(0, data[first])
        self._activate(1, data[second])
        self.age[0, 1] = self.age[1, 0] = 0

    def _adapt(self, x: FloatArray) -> None:
        cfg = self.config
        diff = self.weights - x
        d2 = np.einsum("ij,ij->i", diff, diff) + self.penalty
        s1 = int(np.argmin(d2))
        d_s1 = d2[s1]
        d2[s1] = np.inf
        s2 = int(np.argmin(d2))
        d_s2 = d2[s2]

        self.error[s1] += d_s1
        self.utility[s1] += d_s2 - d_s1

        row = self.age[s1]
        nb = np.flatnonzero(row >= 0)
        self.weights[s1] -= cfg.eps_winner * diff[s1]
        if nb.size:
            self.weights[nb] -= cfg.eps_neighbour * diff[nb]
            row[nb] += 1
            self.age[nb, s1] += 1
        row[s2] = 0
        self.age[s2, s1] = 0
        if nb.size:
            old = nb[row[nb] > cfg.max_edge_age]
            if old.size:
                row[old] = -1
                self.age[old, s1] = -1
                self._remove_isolated(old)

        self.signals_seen += 1
        if self.signals_seen % cfg.insertion_period == 0:
            if cfg.utility_k is not None:
                self._remove_least_useful()
            self._insert()
        decay = 1.0 - cfg.error_decay
        self.error *= decay
        self.utility *= decay

    def _remove_least_useful(self) -> None:
        if np.count_nonzero(self.active) <= 2 or self.config.utility_k is None:
            return
        utility = np.where(self.active, self.utility, np.inf)
        i = int(np.argmin(utility))
        if np.max(self.error[self.active]) > self.config.utility_k * utility[i]:
            neighbours = np.flatnonzero(self.age[i] >= 0)
            self._remove_node(i)
            self._remove_isolated(neighbours)

    def _insert(self) -> None:
        cfg = self.config
        free = np.flatnonzero(~self.active)
        if free.size == 0:
            return
        q = int(np.argmax(np.where(self.active, self.error, -np.inf)))
        nb = np.flatnonzero(self.age[q] >= 0)
        if nb.size == 0:
            return
        f = int(nb[np.argmax(self.error[nb])])
        r = int(free[0])
        self._activate(r, 0.5 * (self.weights[q] + self.weights[f]))
        self.age[q, f] = self.age[f, q] = -1
        self.age[q, r] = self.age[r, q] = 0
        self.age[f, r] = self.age[r, f] = 0
        self.error[q] *= cfg.insertion_error_decay
        self.error[f] *= cfg.insertion_error_decay
        self.error[r] = self.error[q]
        self.utility[r] = 0.5 * (self.utility[q] + self.utility[f])

    def quantisation_error(self, data: FloatArray) -> float:
        """Mean squared Euclidean distance from each row of ``data`` to its nearest node."""
        _, d2 = nearest_node(data, self.weights[self.active])
        return float(np.mean(d2))

    def fit(self, data: FloatArray, rng: np.random.Generator) -> GrowingNeuralGas:
        """Present ``data`` in shuffled epochs until convergence or ``max_epochs``.

        Parameters
        ----------
        data : (T, dim) float array, T >= 2
        rng : numpy Generator
            Drives the initial nodes and the presentation order.

        Returns
        -------
        self
        """
        cfg = self.config
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != self.weights.shape[1] or data.shape[0] < 2:
            raise LearningError(
                f"expected (T >= 2, {self.weights.shape[1]}) signals, got {data.shape}"
            )
        if not np.any(self.active):
            self._initialise(data, rng)
        previous = np.inf
        for epoch in range(cfg.max_epochs):
            for t in rng.permutation(data.shape[0]):
                self._adapt(data[t])
            qe = self.quantisation_error(data)
            self.qe_history.append(qe)
            full = np.count_nonzero(self.active) >= cfg.max_nodes
            converged = np.isfinite(previous) and abs(previous - qe) <= cfg.rel_tol * previous
            if epoch + 1 >= cfg.min_epochs and full and converged:
                logger.debug("GNG converged after %d epochs, QE %.3g", epoch + 1, qe)
                break
            previous = qe
        return self

    def codebook(self) -> Codebook:
        """Compact the active nodes into a :class:`Codebook`."""
        slots = np.flatnonzero(self.active)
        remap = np.full(self.active.shape[0], -1, dtype=np.int64)
        remap[slots] = np.arange(slots.size)
        sub = self.age[np.ix_(slots, slots)]
        i, j = np.nonzero(np.triu(sub >= 0, k=1))
        return Codebook(
            nodes=self.weights[slots].copy(),
            edges=np.stack([i, j], axis=1).astype(np.int64),
            quantisation_errors=np.asarray(self.qe_history, dtype=np.float64),
        )


def fit_gng(data: FloatArray, config: GNGConfig, rng: np.random.Generator) -> Codebook:
    """Train a GNG-U on ``data`` (T, dim) and return its :class:`Codebook`."""
    data = np.asarray(data, dtype=np.float64)
    if data.ndim != 2:
        raise LearningError(f"expected a (T, dim) array, got shape {data.shape}")
    return GrowingNeuralGas(data.shape[1], config).fit(data, rng).codebook()
