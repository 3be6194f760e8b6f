"""One scenario seed → one independent ``numpy.random.Generator`` per part of the run.

Every stream is a child of ``SeedSequence(seed)`` addressed by a fixed spawn key
``(role, purpose, index)``, so adding a new purpose or vehicle never changes the streams the
others get, and the order in which parts ask for their streams does not matter. The role keeps a
training run's streams apart from an evaluation run's even when the two scenarios share a seed
(otherwise a test run would replay the training data's sensor noise).
"""

from __future__ import annotations

import enum

import numpy as np


class Role(enum.IntEnum):
    """Which kind of run the streams are for (the first element of every spawn key)."""

    RUN = 0
    TRAINING = 1


class Purpose(enum.IntEnum):
    """What a stream is for (the first element of its spawn key). Never renumber."""

    MOTION = 0
    SENSOR = 1
    MAC_BACKOFF = 2
    LINK_FADING = 3
    RX_DECISION = 4
    SAMPLING_PHASE = 5
    FILTER = 6
    TRAINING = 7
    LINK_STATE = 8
    """Root of the counter-based draws of the stateful channel stages (keyed by vehicle ids)."""


class Streams:
    """Generators for the parts of one run, derived from a single seed.

    Parameters
    ----------
    seed : int
        The scenario's root seed (≥ 0).
    role : Role
        A run to evaluate, or the run that produces training data.
    """

    def __init__(self, seed: int, role: Role = Role.RUN) -> None:
        self.seed = int(seed)
        self.role = Role(role)
        self._root = np.random.SeedSequence(self.seed)

    def sequence(self, purpose: Purpose, *index: int) -> np.random.SeedSequence:
        """The child ``SeedSequence`` of ``(purpose, *index)``."""
        key = (*self._root.spawn_key, int(self.role), int(purpose), *(int(i) for i in index))
        return np.random.SeedSequence(self._root.entropy, spawn_key=key)

    def generator(self, purpose: Purpose, *index: int) -> np.random.Generator:
        """A fresh ``Generator`` (PCG64) on the stream ``(purpose, *index)``."""
        return np.random.Generator(np.random.PCG64(self.sequence(purpose, *index)))

    def generators(self, purpose: Purpose, count: int) -> list[np.random.Generator]:
        """One generator per index ``0 .. count-1`` for ``purpose``."""
        return [self.generator(purpose, i) for i in range(count)]
