"""Small broken plug-ins, one fault each, for the checker and the run-time guard tests."""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from channel.link_state import LinkRows
from channel.stages import LinkBatch


@dataclass(frozen=True)
class RaisingFading:
    """Raises on every call."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        raise RuntimeError("deliberately broken")


@dataclass(frozen=True)
class NaNFading:
    """Returns NaN gains."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return np.full(size, np.nan)


@dataclass(frozen=True)
class NegativeFading:
    """Returns negative gains."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return -rng.standard_exponential(size)


@dataclass(frozen=True)
class ShortFading:
    """Returns one gain too few."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return rng.standard_exponential(max(size - 1, 0))


@dataclass(frozen=True)
class IntegerFading:
    """Returns integer gains (wrong dtype)."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return np.ones(size, dtype=np.int64)


@dataclass(frozen=True)
class BiasedFading:
    """Mean power 2, not 1."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return 2.0 * rng.standard_exponential(size)


@dataclass(frozen=True)
class GlobalStateFading:
    """Draws from numpy's global state instead of the stream it is given."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return np.random.exponential(1.0, size)  # noqa: NPY002 -- the fault under test


@dataclass(frozen=True)
class PythonRandomFading:
    """Draws from Python's global ``random``."""

    def power_gain(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return np.array([random.expovariate(1.0) for _ in range(size)])


@dataclass(frozen=True)
class NaNPathLoss:
    """NaN path gain beyond 100 m."""

    def gain_db(self, distance_m: np.ndarray, freq_hz: float) -> np.ndarray:
        gain = -40.0 - 20.0 * np.log10(distance_m)
        gain[distance_m > 100.0] = np.nan
        return gain


@dataclass(frozen=True)
class RisingPathLoss:
    """Interference-like ripple: a path gain that is not monotone in distance."""

    def gain_db(self, distance_m: np.ndarray, freq_hz: float) -> np.ndarray:
        return -40.0 - 20.0 * np.log10(distance_m) + 6.0 * np.sin(distance_m / 10.0)


@dataclass(frozen=True)
class InfShadowing:
    """A v2 shadowing stage that returns +inf dB."""

    state_fields: ClassVar[tuple[str, ...]] = ()

    def link_shadow_db(self, links: LinkBatch, rows: LinkRows) -> np.ndarray:
        return np.full(links.size, np.inf)


@dataclass(frozen=True)
class UnseededLinkFading:
    """A v2 fading stage that ignores its counter-based draws (a fresh unseeded Generator)."""

    state_fields: ClassVar[tuple[str, ...]] = ()

    def link_power_gain(self, links: LinkBatch, rows: LinkRows) -> np.ndarray:
        return np.random.default_rng().standard_exponential(links.size)
