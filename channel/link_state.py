"""Per-link memory and counter-based draws for the stateful (v2) channel stages.

One :class:`LinkState` serves one stage of one run. It holds, for every directed link (or every
unordered pair when ``reciprocal``), a few float fields the model declares (``state_fields``),
NaN until the model first stores them, and hands out random draws addressed by
``(seed, stream, tx_key, rx_key, counter)`` (:mod:`channel.counter_rng`).

Links are keyed by integer vehicle keys (:func:`vehicle_key` of a vehicle's id), never by
array slot, so a vehicle that enters or leaves does not shift anyone's state or draws. Keys
get a dense slot on first sight; fields live in ``(n_fields, cap, cap)`` arrays that double
when a new vehicle arrives (8 B × fields per directed link: 600 vehicles and 4 fields take
11.5 MB).

The counter of a draw is the number of earlier updates of the transmitter in this state (its
frame number, for a stage called once per frame): unique per link and update, and a property
of the transmitter alone, so a link's draws do not depend on which other links were
evaluated. That shared counter lets the draws of one transmitter be generated in blocks of
many frames at once, which is what makes them cheap (one Philox call per block, not per frame).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from channel.counter_rng import complex_normal_block, link_keys
from channel.errors import ChannelParameterError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
KeyArray = NDArray[np.int64]

DRAWS_PER_BLOCK: int = 8192
"""Complex normals generated per transmitter and block: ``max(1, 8192 // n)`` updates of n links."""


def vehicle_key(vehicle_id: str) -> int:
    """The integer key of a vehicle id: the first 4 bytes of its BLAKE2b digest (0 ≤ k < 2³²).

    Use :func:`vehicle_keys` for a population: it also rejects collisions.
    """
    return int.from_bytes(hashlib.blake2b(vehicle_id.encode(), digest_size=4).digest(), "little")


def vehicle_keys(vehicle_ids: Iterable[str]) -> KeyArray:
    """Keys of ``vehicle_ids`` (shape (N,), int64), checking that no two ids share a key.

    Raises
    ------
    ChannelParameterError
        Two distinct ids hash to the same key (probability ≈ N²/2³³: 4·10⁻⁵ for 600 vehicles),
        or an id repeats.
    """
    ids = list(vehicle_ids)
    keys = np.array([vehicle_key(v) for v in ids], dtype=np.int64)
    if np.unique(keys).size != keys.size:
        seen: dict[int, str] = {}
        for v, k in zip(ids, keys.tolist(), strict=True):
            if k in seen:
                raise ChannelParameterError(
                    [("vehicle_id", f"ids {seen[k]!r} and {v!r} share link key {k}; rename one")]
                )
            seen[k] = v
    return keys


class LinkRows:
    """The links of one call: their stored fields, this update's draws, and the write-back.

    Attributes
    ----------
    values : ndarray, shape (n_fields, n)
        Stored fields of the links (a copy), NaN for a link never stored.
    """

    __slots__ = ("_draws", "_state", "_where", "values")

    def __init__(
        self, state: LinkState, where: tuple[Any, ...], draws: NDArray[np.complex128]
    ) -> None:
        self._state = state
        self._where = where
        self._draws = draws
        self.values: FloatArray = np.array(state._data[(slice(None), *where)])

    def normals(self) -> NDArray[np.complex128]:
        """This update's circular complex normals ``w ~ CN(0, 1)``, shape (n,) (read-only)."""
        return self._draws

    def store(self, values: FloatArray) -> None:
        """Write the links' new fields, shape (n_fields, n)."""
        self._state._data[(slice(None), *self._where)] = values


class LinkState:
    """Memory and draws of one stateful stage for one run.

    Parameters
    ----------
    fields : sequence of str
        Names of the float fields kept per link (the model's ``state_fields``).
    seed : int
        Root of the draws (e.g. 64 bits of the run's ``SeedSequence``).
    stream : int
        Distinguishes the stages sharing a seed.
    reciprocal : bool
        Keep one entry per unordered pair (both directions read and write it).
    draws_per_block : int
        See :data:`DRAWS_PER_BLOCK`.
    """

    def __init__(
        self,
        fields: Sequence[str],
        seed: int,
        stream: int,
        reciprocal: bool = False,
        draws_per_block: int = DRAWS_PER_BLOCK,
    ) -> None:
        self.fields = tuple(fields)
        self.seed = int(seed)
        self.stream = int(stream)
        self.reciprocal = reciprocal
        self._per_block = max(1, int(draws_per_block))
        self._slot: dict[int, int] = {}
        self._keys: list[int] = []
        self._data = np.full((len(self.fields), 0, 0), np.nan)
        self._updates: dict[int, int] = {}
        """Transmitter slot → number of its updates so far (the next draw counter)."""
        self._blocks: dict[int, tuple[int, NDArray[np.complex128]]] = {}
        """Transmitter slot → (counter of row 0, complex normals (rows, known slots))."""
        self._last_rx: KeyArray | None = None
        self._last_rx_given: KeyArray | None = None
        """The array object last passed: the same object again is taken as the same keys."""
        self._last_slots: IntArray = np.zeros(0, dtype=np.intp)
        self._last_where: dict[int, tuple[Any, ...]] = {}
        self._sorted: tuple[KeyArray, IntArray] | None = None
        """Known keys sorted, and their slots (rebuilt when a key is added)."""
        self._last_slice: slice | None = None
        """``slice(0, n)`` when the last receivers' slots are exactly ``0 .. n-1``."""

    def __len__(self) -> int:
        """Number of vehicles seen."""
        return len(self._keys)

    def _slots(self, keys: KeyArray) -> IntArray:
        if keys is self._last_rx_given:
            return self._last_slots
        last = self._last_rx
        if last is not None and np.array_equal(keys, last):
            self._last_rx_given = keys
            return self._last_slots
        slots = self._known_slots(keys)
        if slots is None:
            found = self._slot
            slots = np.empty(keys.shape[0], dtype=np.intp)
            for i, k in enumerate(keys.tolist()):
                s = found.get(k)
                if s is None:
                    s = self._add(k)
                slots[i] = s
        self._last_rx = keys.copy()
        self._last_rx_given = keys
        self._last_slots = slots
        n = slots.shape[0]
        contiguous = n > 0 and slots[0] == 0 and bool(np.all(np.diff(slots) == 1))
        self._last_slice = slice(0, n) if contiguous else None
        self._last_where = {}
        return slots

    def _known_slots(self, keys: KeyArray) -> IntArray | None:
        """Slots of ``keys`` by binary search when every key is known, else None."""
        if self._sorted is None or self._sorted[0].shape[0] != len(self._keys):
            known = np.asarray(self._keys, dtype=np.int64)
            order = np.argsort(known)
            self._sorted = (known[order], order.astype(np.intp))
        sorted_keys, sorted_slots = self._sorted
        if sorted_keys.shape[0] == 0:
            return None
        at = np.searchsorted(sorted_keys, keys)
        np.minimum(at, sorted_keys.shape[0] - 1, out=at)
        if not np.array_equal(sorted_keys[at], keys):
            return None
        return sorted_slots[at]

    def _add(self, key: int) -> int:
        s = len(self._keys)
        self._slot[key] = s
        self._keys.append(key)
        cap = self._data.shape[1]
        if s >= cap:
            new_cap = max(8, 2 * cap)
            grown = np.full((len(self.fields), new_cap, new_cap), np.nan)
            grown[:, :cap, :cap] = self._data
            self._data = grown
        return s

    def _where(self, tx: int, rx: IntArray) -> tuple[Any, ...]:
        where = self._last_where.get(tx)
        if where is None:
            columns = self._last_slice if rx is self._last_slots else None
            if self.reciprocal:
                where = (np.minimum(rx, tx), np.maximum(rx, tx))
            elif columns is not None:
                where = (tx, columns)
            else:
                where = (tx, rx)
            self._last_where[tx] = where
        return where

    def _draw(self, tx: int, tx_key: int, rx: IntArray) -> NDArray[np.complex128]:
        count = self._updates.get(tx, 0)
        self._updates[tx] = count + 1
        block = self._blocks.get(tx)
        known = len(self._keys)
        if block is None or count - block[0] >= block[1].shape[0] or block[1].shape[1] < known:
            rows = max(1, self._per_block // known)
            keys = link_keys(self.seed, self.stream, tx_key, np.asarray(self._keys, np.int64))
            block = (count, complex_normal_block(keys, count, rows))
            self._blocks[tx] = block
        columns = self._last_slice if rx is self._last_slots else None
        return block[1][count - block[0], rx if columns is None else columns]

    def rows(self, tx_key: int, rx_keys: KeyArray) -> LinkRows:
        """The links ``tx_key → rx_keys`` for one update (advances the transmitter's counter).

        Parameters
        ----------
        tx_key : int
            Key of the transmitter.
        rx_keys : ndarray of int64, shape (n,)
            Keys of the receivers (distinct). Passing the same array object again is taken to
            mean the same keys (so do not change a keys array in place between calls).

        Returns
        -------
        LinkRows
        """
        rx = self._slots(np.asarray(rx_keys, dtype=np.int64))
        tx = self._slot.get(int(tx_key))
        if tx is None:
            tx = self._add(int(tx_key))
        where = self._where(tx, rx)
        return LinkRows(self, where, self._draw(tx, int(tx_key), rx))
