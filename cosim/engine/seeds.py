"""One scenario seed → one independent random stream per part of the run, keyed by vehicle id.

Every stream is a child of ``SeedSequence(seed)`` addressed by a fixed spawn key
``(role, purpose, *index)``. Vehicles are addressed by their **id** (a string: the world's vehicle
name, a recorded log's id, a SUMO vehicle id), hashed to two 32-bit words, never by their slot:
with a population that changes during a run, a vehicle's streams do not depend on which slot it
got or on who else exists, and a slot reused by another vehicle inherits nothing. Adding a new
purpose or vehicle never changes the streams the others get, and the order in which parts ask
for their streams does not matter. The role keeps a training run's streams apart from an
evaluation run's even when the two scenarios share a seed (otherwise a test run would replay the
training data's sensor noise).

For draws per link or per (link, frame) at scale — hundreds of vehicles are ~10⁵ directed links
— :meth:`Streams.counter_key` gives the 128-bit key of a counter-based generator
(``numpy.random.Philox``): a stage keyed by it can derive a link's draws from
``(vehicle keys, counter)`` without holding a ``Generator`` per link.
"""

from __future__ import annotations

import enum
import hashlib

import numpy as np
from numpy.typing import NDArray

Index = int | str
"""A spawn-key element: a number, or a vehicle id (hashed by :func:`id_words`)."""


class Role(enum.IntEnum):
    """Which kind of run the streams are for (the first element of every spawn key)."""

    RUN = 0
    TRAINING = 1


class Purpose(enum.IntEnum):
    """What a stream is for (the second element of its spawn key). Never renumber."""

    MOTION = 0
    SENSOR = 1
    MAC_BACKOFF = 2
    LINK_FADING = 3
    RX_DECISION = 4
    SAMPLING_PHASE = 5
    FILTER = 6
    TRAINING = 7
    CHANNEL_STATE = 8
    """Counter-based draws of channel stages with per-link state (shadowing, correlated fading)."""


def id_words(vehicle_id: str) -> tuple[int, int]:
    """Two 32-bit words identifying ``vehicle_id`` in spawn keys (SHA-256 of its UTF-8 bytes).

    Two ids collide with probability 2⁻⁶⁴ per pair.
    """
    digest = hashlib.sha256(vehicle_id.encode("utf-8")).digest()
    return int.from_bytes(digest[0:4], "little"), int.from_bytes(digest[4:8], "little")


def _key_words(index: tuple[Index, ...]) -> tuple[int, ...]:
    words: list[int] = []
    for item in index:
        if isinstance(item, str):
            words.extend(id_words(item))
        else:
            words.append(int(item))
    return tuple(words)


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

    def sequence(self, purpose: Purpose, *index: Index) -> np.random.SeedSequence:
        """The child ``SeedSequence`` of ``(purpose, *index)``; string indices are vehicle ids."""
        key = (*self._root.spawn_key, int(self.role), int(purpose), *_key_words(index))
        return np.random.SeedSequence(self._root.entropy, spawn_key=key)

    def generator(self, purpose: Purpose, *index: Index) -> np.random.Generator:
        """A fresh ``Generator`` (PCG64) on the stream ``(purpose, *index)``."""
        return np.random.Generator(np.random.PCG64(self.sequence(purpose, *index)))

    def generators(self, purpose: Purpose, ids: tuple[str, ...]) -> list[np.random.Generator]:
        """One generator per vehicle id, in the order given."""
        return [self.generator(purpose, vehicle_id) for vehicle_id in ids]

    def counter_key(self, purpose: Purpose, *index: Index) -> NDArray[np.uint64]:
        """The 128-bit key, shape (2,), of a counter-based (Philox) stream for ``purpose``."""
        state = self.sequence(purpose, *index).generate_state(2, np.uint64)
        return np.asarray(state, dtype=np.uint64)
