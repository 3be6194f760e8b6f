"""Baseline policies for the gym: fixed contents, the adaptive rule, periodic and random.

Each policy maps an observation (the layout of :mod:`cosim.gym.spaces`) to an action of the
environment's action space; :meth:`Policy.reset` is called at the start of each episode. With a
``MultiDiscrete`` action space (power and rate choices) the fixed policies send at the power and
rate indices they are given (default: the first of each set).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from cosim.gym.spaces import (
    ABNORMALITY,
    NEIGHBOUR_FEATURES,
    OBSERVATIONS,
    OWN_FEATURES,
    SKIP,
    GymConfigError,
)


class Policy(Protocol):
    """Observation → action."""

    def reset(self) -> None:
        """A new episode starts."""
        ...

    def __call__(self, observation: NDArray[np.float32]) -> Any:
        """The action for ``observation``."""
        ...


class _Fixed:
    """Shared action encoding of the content-only policies."""

    def __init__(self, space: spaces.Space[Any], power_index: int = 0, rate_index: int = 0) -> None:
        if not isinstance(space, spaces.Discrete | spaces.MultiDiscrete):
            raise GymConfigError(f"space: expected Discrete or MultiDiscrete, got {space}")
        self.space = space
        self.power_index = power_index
        self.rate_index = rate_index

    def reset(self) -> None:
        """Nothing to forget."""

    def encode(self, content: int) -> Any:
        """The action sending ``content`` at the configured power and rate."""
        if isinstance(self.space, spaces.Discrete):
            return content
        return np.array([content, self.power_index, self.rate_index], dtype=self.space.dtype)


class AlwaysObservations(_Fixed):
    """Every frame carries the sensor sample (``awareness.share = "observations"``)."""

    def __call__(self, observation: NDArray[np.float32]) -> Any:
        """Send observations."""
        return self.encode(OBSERVATIONS)


class AlwaysAbnormality(_Fixed):
    """Every frame carries only the own θ and word (``awareness.share = "abnormality"``)."""

    def __call__(self, observation: NDArray[np.float32]) -> Any:
        """Send abnormality."""
        return self.encode(ABNORMALITY)


class EveryNth(_Fixed):
    """Observations every ``n``-th beacon, nothing in between (a lower beacon rate)."""

    def __init__(self, space: spaces.Space[Any], n: int = 2, **kwargs: int) -> None:
        super().__init__(space, **kwargs)
        if n < 1:
            raise GymConfigError(f"n: expected ≥ 1, got {n}")
        self.n = n
        self._k = 0

    def reset(self) -> None:
        """Start counting beacons again."""
        self._k = 0

    def __call__(self, observation: NDArray[np.float32]) -> Any:
        """Send observations on every n-th call, skip otherwise."""
        send = self._k % self.n == 0
        self._k += 1
        return self.encode(OBSERVATIONS if send else SKIP)


class AdaptiveRule(_Fixed):
    """The scenario's ``awareness.share = "adaptive"`` rule, from the observation.

    Observations while the worst windowed loss ratio of the heard neighbours is below
    ``loss_ratio`` and the farthest one is nearer than ``distance_m``; abnormality otherwise,
    with every ``probe_every``-th beacon still carrying observations. The defaults are those
    of ``[awareness]`` (``adaptive_loss_ratio``, ``adaptive_distance_m``,
    ``adaptive_probe_every``).
    """

    def __init__(
        self,
        space: spaces.Space[Any],
        loss_ratio: float = 0.1,
        distance_m: float = 80.0,
        probe_every: int = 10,
        **kwargs: int,
    ) -> None:
        super().__init__(space, **kwargs)
        self.loss_ratio = loss_ratio
        self.distance_m = distance_m
        self.probe_every = probe_every
        self._k = 0

    def reset(self) -> None:
        """Start counting beacons again."""
        self._k = 0

    def __call__(self, observation: NDArray[np.float32]) -> Any:
        """Observations on good links (or a probe), abnormality otherwise."""
        k = self._k
        self._k += 1
        slots = (observation.size - OWN_FEATURES) // NEIGHBOUR_FEATURES
        table = observation[OWN_FEATURES:].reshape(slots, NEIGHBOUR_FEATURES)
        used = table[:, 0] > 0.5
        worst = float(table[used, 3].max()) if used.any() else 0.0
        farthest = float(table[used, 4].max()) if used.any() else 0.0
        good = worst < self.loss_ratio and farthest < self.distance_m
        return self.encode(OBSERVATIONS if good or k % self.probe_every == 0 else ABNORMALITY)


class RandomPolicy:
    """Uniformly random actions of a ``Discrete``/``MultiDiscrete`` space, from its own generator.

    The environment's space is not touched (its generator stays the environment's).
    """

    def __init__(self, space: spaces.Space[Any], seed: int = 0) -> None:
        if isinstance(space, spaces.Discrete):
            self._nvec = np.array([int(space.n)])
        elif isinstance(space, spaces.MultiDiscrete):
            self._nvec = np.asarray(space.nvec).ravel()
        else:
            raise GymConfigError(f"space: expected Discrete or MultiDiscrete, got {space}")
        self.space = space
        self.seed = seed
        self.rng = np.random.Generator(np.random.PCG64(seed))

    def reset(self) -> None:
        """Keep drawing from the same stream (seeded once at construction)."""

    def __call__(self, observation: NDArray[np.float32]) -> Any:
        """A random action."""
        draw = self.rng.integers(0, self._nvec)
        if isinstance(self.space, spaces.Discrete):
            return int(draw[0])
        return draw.astype(self.space.dtype)


BASELINES = {
    "always_observations": AlwaysObservations,
    "always_abnormality": AlwaysAbnormality,
    "adaptive": AdaptiveRule,
    "every_2nd": EveryNth,
    "random": RandomPolicy,
}
"""Name → policy class (each takes the action space as first argument)."""
