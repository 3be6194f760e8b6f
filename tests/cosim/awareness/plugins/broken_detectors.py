"""Plug-in detectors that are broken on purpose (for the rejection tests)."""

from __future__ import annotations

import numpy as np


class NoScore:
    """Lacks ``score`` and ``step_gap``."""

    def fit(self, training: np.ndarray, dt_s: float, rng: np.random.Generator) -> None:
        pass

    def step(self, index: int, observation: np.ndarray) -> float:
        return 0.0


class Raises:
    """Raises on its first observation."""

    score = 0.0

    def fit(self, training: np.ndarray, dt_s: float, rng: np.random.Generator) -> None:
        pass

    def step(self, index: int, observation: np.ndarray) -> float:
        raise RuntimeError("sensor model exploded")

    def step_gap(self, index: int) -> None:
        pass


class Garbage(Raises):
    """Returns a score outside [0, 1]."""

    def step(self, index: int, observation: np.ndarray) -> float:
        return 2.5
