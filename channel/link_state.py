"""Per-link memory and counter-based draws for the stateful (v2) channel stages.

One :class:`LinkState` serves one stage of one run. It holds, for every directed link (or every
unordered pair when ``reciprocal``), a few float fields the model declares (``state_fields``),
NaN until the model first stores them, and hands out random draws addressed by
``(seed, stream, tx_key, rx_key, counter)`` (:mod:`channel.counter_rng`).

Links are keyed by integer vehicle keys (:func:`vehicle_key` of a vehicle's id), never by
array slot, so a vehicle that enters or leaves does not shift anyone's state or draws. Keys
get a dense slot on first sight; fields live in ``(cap, cap, n_fields)`` arrays that double
when a new vehicle arrives (8 B × fields per directed link: 600 vehicles and 4 fields take
11.5 MB). A reciprocal state keeps both ``(a, b)`` and ``(b, a)`` of a pair equal (it writes
both), so that every call reads one contiguous row, whichever end transmits. Receiver keys map
to slots by one ``searchsorted`` on the sorted known keys, so a call with any subset of
receivers (the candidates of a frame) costs a few array operations, not a dict lookup per
link; passing the same array object again skips even that.

The counter of a draw is the number of earlier updates of the transmitter in this state (its
frame number, for a stage called once per frame): unique per link and update, and a property
of the transmitter alone, so a link's draws do not depend on which other links were
evaluated. That shared counter lets the draws of one transmitter be generated in blocks of
many frames at once, which is what makes them cheap (one vectorised hash per block, not per
frame). When a call asks for far fewer receivers than the vehicles seen (``DIRECT_MARGIN``),
its draws are hashed directly instead: a block would hash every vehicle seen. Both give the
same numbers (a draw's value is fixed by its address).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from channel.counter_rng import complex_normal_block, complex_normals, link_keys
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


DIRECT_MARGIN: int = 256
"""A call for ``n`` receivers hashes its draws directly when ``n`` < vehicles seen − this."""
REAL_COUNTERS: int = 2**62
"""Counters from here on serve :meth:`LinkRows.real_normals` (no update count reaches them)."""
_SQRT2 = math.sqrt(2.0)


class LinkRows:
    """The links of one call: their stored fields, this update's draws, and the write-back.

    Attributes
    ----------
    values : ndarray, shape (n_fields, n)
        Stored fields of the links, NaN for a link never stored. It may be a view of the state
        (write it only to store it, then call :meth:`store`).
    fresh : bool
        Whether some of these links have never been stored (so some ``values`` are NaN).
        False guarantees that none is: a model may then skip its first-update branch.
    together : bool
        Whether every ``values`` column was written by one and the same call: the previous
        store of this transmitter, for exactly these links (never for a reciprocal state, whose
        pairs the other end also writes). A field stored with one value per call (a time) is
        then the same in every column.
    """

    __slots__ = ("_cols", "_count", "_key", "_n", "_state", "_tx", "fresh", "together", "values")

    def __init__(
        self,
        state: LinkState,
        tx: int,
        key: int,
        cols: slice | IntArray,
        n: int,
        count: int,
        fresh: bool,
        together: bool,
    ) -> None:
        self._state = state
        self._tx = tx
        self._key = key
        self._cols = cols
        self._n = n
        self._count = count
        self.fresh = fresh
        self.together = together
        self.values: FloatArray = state._data[tx, cols].T

    def normals(self) -> NDArray[np.complex128]:
        """This update's circular complex normals ``w ~ CN(0, 1)``, shape (n,) (read-only).

        Draw ``k`` of a link (``k`` the transmitter's update number) is
        ``complex_normals(key, k)`` (:mod:`channel.counter_rng`).
        """
        return self._state._complex(self._tx, self._key, self._cols, self._n, self._count)

    def real_normals(self) -> FloatArray:
        """This update's standard normals N(0, 1), shape (n,) (read-only), for a model that
        needs one real number per link: half the work of :meth:`normals`.

        Real draw ``k`` of a link is √2 times the real (``k`` even) or imaginary (``k`` odd)
        part of ``complex_normals(key, REAL_COUNTERS + k // 2)``: counters no complex draw
        uses, and the two parts of one Box–Muller pair are independent.
        """
        return self._state._real(self._tx, self._key, self._cols, self._n, self._count)

    def store(self, values: FloatArray) -> None:
        """Write the links' new fields, shape (n_fields, n)."""
        self._state._store(self._tx, self._cols, values, self.fresh, values is self.values)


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
        Keep one value per unordered pair (both directions read and write it).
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
        self._sorted_keys: KeyArray = np.zeros(0, dtype=np.int64)
        self._sorted_slots: IntArray = np.zeros(0, dtype=np.intp)
        self._data = np.full((0, 0, len(self.fields)), np.nan)
        """Fields of link (tx, rx) at ``[tx, rx, :]``: one row of a transmitter is contiguous,
        and a reciprocal state's mirrored write touches one cache line per receiver."""
        self._known = np.zeros((0, 0), dtype=bool)
        """Links (or pairs) stored at least once."""
        self._updates: list[int] = []
        """Per transmitter slot: number of its updates so far (the next draw counter)."""
        self._blocks: list[tuple[int, NDArray[np.complex128]] | None] = []
        """Per transmitter slot: (counter of row 0, complex normals (rows, slots seen))."""
        self._real_blocks: list[tuple[int, FloatArray] | None] = []
        """Per transmitter slot: (update of row 0, real normals (rows, slots seen))."""
        self._link_keys: list[NDArray[np.uint64] | None] = []
        """Per transmitter slot: the keys of its links to the slots seen (for direct draws)."""
        self._complete: list[object] = []
        """Per transmitter slot: the columns object of a call whose links were all stored."""
        self._last_store: list[object] = []
        """Per transmitter slot: the columns object of its last store."""
        self._last_given: KeyArray | None = None
        self._last_keys: KeyArray | None = None
        self._last_cols: slice | IntArray = np.zeros(0, dtype=np.intp)
        """Columns of the last receivers: ``slice(0, n)`` when their slots are ``0 .. n-1``."""

    def __len__(self) -> int:
        """Number of vehicles seen."""
        return len(self._keys)

    def _columns(self, keys: KeyArray) -> slice | IntArray:
        if keys is self._last_given:
            return self._last_cols
        last = self._last_keys
        if last is not None and last.shape == keys.shape and np.array_equal(keys, last):
            self._last_given = keys
            return self._last_cols
        n = keys.shape[0]
        sorted_keys = self._sorted_keys
        where = np.searchsorted(sorted_keys, keys)
        np.minimum(where, max(sorted_keys.shape[0] - 1, 0), out=where)
        if sorted_keys.shape[0] and bool(np.all(sorted_keys[where] == keys)):
            slots = self._sorted_slots[where]
        else:
            slots = np.array([self._slot_of(k) for k in keys.tolist()], dtype=np.intp)
            self._index_keys()
        cols: slice | IntArray = slots
        if n and slots[0] == 0 and slots[-1] == n - 1 and bool(np.all(np.diff(slots) == 1)):
            cols = slice(0, n)
        self._last_keys = keys.copy()
        self._last_given = keys
        self._last_cols = cols
        return cols

    def _index_keys(self) -> None:
        keys = np.asarray(self._keys, dtype=np.int64)
        order = np.argsort(keys, kind="stable")
        self._sorted_keys = keys[order]
        self._sorted_slots = order.astype(np.intp)

    def _slot_of(self, key: int) -> int:
        s = self._slot.get(key)
        return self._add(key) if s is None else s

    def _add(self, key: int) -> int:
        s = len(self._keys)
        self._slot[key] = s
        self._keys.append(key)
        self._updates.append(0)
        self._blocks.append(None)
        self._real_blocks.append(None)
        self._link_keys.append(None)
        self._complete.append(None)
        self._last_store.append(None)
        cap = self._data.shape[0]
        if s >= cap:
            new_cap = max(8, 2 * cap)
            grown = np.full((new_cap, new_cap, len(self.fields)), np.nan)
            grown[:cap, :cap] = self._data
            self._data = grown
            known = np.zeros((new_cap, new_cap), dtype=bool)
            known[:cap, :cap] = self._known
            self._known = known
        return s

    def _store(
        self, tx: int, cols: slice | IntArray, values: FloatArray, fresh: bool, own: bool
    ) -> None:
        data = self._data
        if not (own and values.base is data):
            data[tx, cols] = values.T  # else ``values`` is a view of the row, written already
        self._last_store[tx] = cols
        if self.reciprocal:
            data[cols, tx] = values.T
        if fresh:
            self._known[tx, cols] = True
            if self.reciprocal:
                self._known[cols, tx] = True
            self._complete[tx] = cols

    def _tx_link_keys(self, tx: int, tx_key: int) -> NDArray[np.uint64]:
        keys = self._link_keys[tx]
        if keys is None or keys.shape[0] < len(self._keys):
            keys = link_keys(self.seed, self.stream, tx_key, np.asarray(self._keys, np.int64))
            self._link_keys[tx] = keys
        return keys

    def _complex(
        self, tx: int, tx_key: int, cols: slice | IntArray, n: int, count: int
    ) -> NDArray[np.complex128]:
        seen = len(self._keys)
        block = self._blocks[tx]
        if block is not None and 0 <= count - block[0] < block[1].shape[0]:
            if block[1].shape[1] >= seen:
                return block[1][count - block[0], cols]
        keys = self._tx_link_keys(tx, tx_key)
        if n < seen - DIRECT_MARGIN:
            return complex_normals(keys[cols], count)
        drawn = complex_normal_block(keys, count, max(1, self._per_block // seen))
        drawn.flags.writeable = False
        self._blocks[tx] = (count, drawn)
        return drawn[0, cols]

    def _real(self, tx: int, tx_key: int, cols: slice | IntArray, n: int, count: int) -> FloatArray:
        seen = len(self._keys)
        block = self._real_blocks[tx]
        if block is not None and 0 <= count - block[0] < block[1].shape[0]:
            if block[1].shape[1] >= seen:
                return block[1][count - block[0], cols]
        keys = self._tx_link_keys(tx, tx_key)
        if n < seen - DIRECT_MARGIN:
            pair = complex_normals(keys[cols], REAL_COUNTERS + (count >> 1))
            return (pair.imag if count & 1 else pair.real) * _SQRT2
        start = count & ~1
        pairs = max(1, self._per_block // (2 * seen))
        c = complex_normal_block(keys, REAL_COUNTERS + (start >> 1), pairs)
        both = np.empty((pairs, 2, seen))
        np.multiply(c.real, _SQRT2, out=both[:, 0])
        np.multiply(c.imag, _SQRT2, out=both[:, 1])
        drawn: FloatArray = both.reshape(2 * pairs, seen)
        drawn.flags.writeable = False
        self._real_blocks[tx] = (start, drawn)
        return drawn[count - start, cols]

    def rows(self, tx_key: int, rx_keys: KeyArray) -> LinkRows:
        """The links ``tx_key → rx_keys`` for one update (advances the transmitter's counter).

        Parameters
        ----------
        tx_key : int
            Key of the transmitter.
        rx_keys : ndarray of int64, shape (n,)
            Keys of the receivers (distinct; any subset of the vehicles, in any order). Passing
            the same array object again is taken to mean the same keys (so do not change a
            keys array in place between calls).

        Returns
        -------
        LinkRows
        """
        keys = rx_keys if type(rx_keys) is np.ndarray else np.asarray(rx_keys, dtype=np.int64)
        if keys.dtype != np.int64:
            keys = keys.astype(np.int64)
        cols = self._columns(keys)
        key = int(tx_key)
        tx = self._slot.get(key)
        if tx is None:
            tx = self._add(key)
            self._index_keys()
        if self._complete[tx] is cols:
            fresh = False
        else:
            fresh = not bool(self._known[tx, cols].all())
            if not fresh:
                self._complete[tx] = cols
        together = not self.reciprocal and self._last_store[tx] is cols
        count = self._updates[tx]
        self._updates[tx] = count + 1
        return LinkRows(self, tx, key, cols, keys.shape[0], count, fresh, together)
