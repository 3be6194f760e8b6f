"""Reductions per integer key, merged a block at a time: sparse sums and per-link counters.

:class:`SparseSums` keeps sorted keys and values (a sum or maximum per key). :class:`LinkCounters`
counts reception rows per (sender, receiver, slot): a dense array while
``stations² × slots ≤`` :data:`DENSE_LINK_SLOTS_MAX` (one ``np.add.at`` per block, no sort), a
:class:`SparseSums` beyond (memory bounded by the links that exist).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

DENSE_LINK_SLOTS_MAX = 1 << 24
"""Most entries (int64, 128 MiB) of the dense per-link counters: 1024 stations at 16 slots."""
LINK_BASE = 1 << 16
"""Sparse link key = sender · LINK_BASE + receiver (station indices below 65 536)."""


class SparseSums:
    """A sum (or maximum) per integer key, merged a batch at a time.

    Parameters
    ----------
    dtype : dtype
        Type of the values.
    reduce : numpy ufunc
        ``np.add`` (sums) or ``np.maximum`` (maxima).
    """

    def __init__(self, dtype: Any = np.int64, reduce: Any = np.add) -> None:
        self.keys = np.empty(0, dtype=np.int64)
        self.values = np.empty(0, dtype=dtype)
        self._reduce = reduce

    def add(
        self, keys: NDArray[np.int64], values: NDArray[Any], *, unique_sorted: bool = False
    ) -> None:
        """Merge ``values`` (shape (m,)) into the entries of ``keys`` (shape (m,)).

        ``unique_sorted``: the caller's keys are already sorted and distinct (as from
        ``np.unique``), so they need no reduction.
        """
        if keys.shape[0] == 0:
            return
        if unique_sorted:
            k, v = keys, values.astype(self.values.dtype, copy=False)
        else:
            k, v = reduce_by_key(keys, values.astype(self.values.dtype, copy=False), self._reduce)
        # Merge by binary search, not by sorting everything again: once the keys seen so far
        # hold most of a batch's, a batch costs O(m log n), not O(n log n).
        have = self.keys
        at = np.searchsorted(have, k)
        found = at < have.shape[0]
        found[found] = have[at[found]] == k[found]
        hit = at[found]
        self.values[hit] = self._reduce(self.values[hit], v[found])
        if not found.all():
            new = ~found
            self.keys = np.insert(have, at[new], k[new])
            self.values = np.insert(self.values, at[new], v[new])


def reduce_by_key(
    keys: NDArray[np.int64], values: NDArray[Any], reduce: Any
) -> tuple[NDArray[np.int64], NDArray[Any]]:
    """Sorted unique ``keys`` and ``reduce`` of the ``values`` of each."""
    order = np.argsort(keys, kind="stable")
    k = keys[order]
    starts = np.flatnonzero(np.concatenate([[True], k[1:] != k[:-1]]))
    return k[starts], reduce.reduceat(values[order], starts)


class LinkCounters:
    """Reception rows per directed link and slot (a cause value, or the ``received`` slot).

    Parameters
    ----------
    slots : int
        Counter slots per link; the last one counts received rows.
    dense_max_entries : int
        Largest dense array (entries); beyond it the counters are sparse.
    """

    def __init__(self, slots: int, dense_max_entries: int = DENSE_LINK_SLOTS_MAX) -> None:
        self.slots = slots
        self.dense_max_entries = dense_max_entries
        self._n = 0
        self._dense: NDArray[np.int64] | None = np.zeros(0, dtype=np.int64)
        self._sparse = SparseSums()

    def add(
        self,
        sender: NDArray[np.int64],
        receiver: NDArray[np.int64],
        cause: NDArray[np.int64],
        received: NDArray[np.bool_],
    ) -> None:
        """Count a block of rows (shape (m,) each): every row under its cause, received rows
        once more under the last slot."""
        if sender.shape[0] == 0:
            return
        n = max(int(sender.max()), int(receiver.max())) + 1
        if self._dense is not None and n > self._n:
            self._dense = self._grown(self._dense, n)
        s = self.slots
        if self._dense is not None:
            link = sender * self._n + receiver
            np.add.at(self._dense, link * s + cause, 1)
            np.add.at(self._dense, link[received] * s + (s - 1), 1)
            return
        link = sender * LINK_BASE + receiver
        keys = np.concatenate([link * s + cause, link[received] * s + (s - 1)])
        k, c = np.unique(keys, return_counts=True)
        self._sparse.add(k, c, unique_sorted=True)

    def _grown(self, dense: NDArray[np.int64], n: int) -> NDArray[np.int64] | None:
        """``dense`` with room for ``n`` stations (rounded up to 64), or None after moving its
        counts into the sparse form if that would be too big."""
        new_n = -(-n // 64) * 64
        old = dense.reshape(self._n, self._n, self.slots)
        if new_n * new_n * self.slots > self.dense_max_entries:
            snd, rcv, slot = np.nonzero(old)
            self._sparse.add(
                (snd * LINK_BASE + rcv) * self.slots + slot, old[snd, rcv, slot],
                unique_sorted=True,
            )  # fmt: skip
            return None
        grown = np.zeros((new_n, new_n, self.slots), dtype=np.int64)
        grown[: self._n, : self._n] = old
        self._n = new_n
        return grown.reshape(-1)

    def counts(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Links that had rows, sorted by (sender, receiver), shape (L, 2), and their counters,
        shape (L, slots)."""
        if self._dense is not None:
            table = self._dense.reshape(self._n * self._n, self.slots)
            rows = np.flatnonzero(table.any(axis=1))
            links = np.stack([rows // self._n, rows % self._n], axis=1).astype(np.int64)
            return links, table[rows].copy()
        keys, values = self._sparse.keys, self._sparse.values
        link_keys, inverse = np.unique(keys // self.slots, return_inverse=True)
        counts = np.zeros((link_keys.size, self.slots), dtype=np.int64)
        counts[inverse.reshape(-1), keys % self.slots] = values
        links = np.stack([link_keys // LINK_BASE, link_keys % LINK_BASE], axis=1)
        return links, counts
