"""Link geometry of every sender: distances, mean received powers and the cut-off, per snapshot.

The medium asks for the current positions once per frame. When they are unchanged since the last
frame (parked vehicles, or several frames between two motion ticks) the links are reused. When
they moved, the first frame computes every sender's links at once, as (N, N) arrays in a fixed
number of NumPy calls, and the later senders of the same snapshot only slice them: per-sender
work would cost the same NumPy call overhead once per sender.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from channel.protocols import FadingModel, PathLossModel
from cosim.net.phy import SPEED_OF_LIGHT_MPS

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

FADING_BLOCK_DRAWS: int = 8192
"""Fading gains pre-drawn per sender and block: ``max(1, 8192 // N)`` frames of ``N`` links."""

PAIRS_PER_BLOCK: int = 1 << 16
"""Senders are computed in blocks of at most this many (sender, station) pairs, a block the
first time one of its senders transmits: N ≤ 256 is one block; beyond, a snapshot computes only
the blocks of the senders that transmit before the next motion tick (and memory stays bounded)."""


_NO_STATIONS: IntArray = np.zeros(0, dtype=np.intp)
_NO_STATIONS.flags.writeable = False


class PositionsShapeError(ValueError):
    """``positions_m()`` returned an array that is not of shape (N, 2)."""


@dataclass(slots=True, eq=False)
class SenderLinks:
    """Links from one sender to the stations inside its power cut-off.

    The arrays may be views into arrays shared with other senders: never modify them.

    Attributes
    ----------
    sender : int
        Index of the sender.
    receivers : ndarray of intp, shape (n,)
        Candidate receivers (sorted indices, sender excluded).
    distance_m, delay_s, mean_rx_dbm, mean_rx_mw : ndarray, shape (n,)
        Distance (m), propagation delay d/c (s) and mean received power before fading (dBm,
        and mW) of the candidates.
    all_distance_m, all_mean_rx_dbm : ndarray, shape (N,)
        The same for every station (the sender's own entry is meaningless).
    within : ndarray of bool, shape (N,)
        Candidate mask.
    """

    sender: int
    receivers: IntArray
    distance_m: FloatArray
    delay_s: FloatArray
    mean_rx_dbm: FloatArray
    mean_rx_mw: FloatArray
    all_distance_m: FloatArray
    all_mean_rx_dbm: FloatArray
    within: NDArray[np.bool_]
    _out_of_range: IntArray | None = field(default=None, repr=False)

    def out_of_range(self) -> IntArray:
        """The stations outside the cut-off, sender excluded (sorted indices; computed once)."""
        out = self._out_of_range
        if out is None and self.receivers.shape[0] == self.within.shape[0] - 1:
            out = self._out_of_range = _NO_STATIONS  # every other station is in range
        elif out is None:
            out = np.flatnonzero(~self.within)
            out = out[out != self.sender]
            self._out_of_range = out
        return out


@dataclass(slots=True, eq=False)
class _SenderRows:
    """Links of the senders ``first .. first + n_rows - 1`` of one snapshot, computed at once."""

    first: int
    distance_m: FloatArray
    """(n_rows, N) distances (m)."""
    mean_rx_dbm: FloatArray
    """(n_rows, N) mean received powers before fading (dBm)."""
    within: NDArray[np.bool_]
    """(n_rows, N) candidate masks."""
    receivers: IntArray
    """Candidate receivers of all rows, row after row (each row's sorted)."""
    bounds: list[int]
    """Row ``k``'s candidates are ``receivers[bounds[k]:bounds[k + 1]]``."""
    cand_distance_m: FloatArray
    cand_delay_s: FloatArray
    cand_mean_rx_dbm: FloatArray
    cand_mean_rx_mw: FloatArray


class LinkTable:
    """Links of every sender for the current positions.

    Parameters
    ----------
    positions_m : callable () -> ndarray, shape (N, 2)
        Current station positions (m).
    path_loss : PathLossModel
        Mean path gain model.
    freq_hz : float
        Carrier frequency (Hz).
    tx_power_dbm : ndarray, shape (N,)
        Transmit power of each station (dBm).
    cutoff_dbm : float
        Mean received power (dBm) below which a station is not a candidate receiver.
    min_distance_m : float
        Distances are clamped to at least this (m) before path loss.
    """

    def __init__(
        self,
        positions_m: Callable[[], NDArray[np.float64]],
        path_loss: PathLossModel,
        freq_hz: float,
        tx_power_dbm: FloatArray,
        cutoff_dbm: float,
        min_distance_m: float,
    ) -> None:
        self._positions_m = positions_m
        self._path_loss = path_loss
        self._freq_hz = freq_hz
        self._tx_power_dbm = tx_power_dbm
        self._cutoff_dbm = cutoff_dbm
        self._min_distance_m = min_distance_m
        n = tx_power_dbm.shape[0]
        self._n = n
        self._rows_per_block = max(1, min(n, PAIRS_PER_BLOCK // n))
        self._snapshot: FloatArray | None = None
        self._snapshot_bytes = b""
        self._snapshot_shape: tuple[int, ...] = ()
        self._cache: list[SenderLinks | None] = [None] * n
        self._blocks: dict[int, _SenderRows] = {}

    def refresh(self) -> None:
        """Read the positions (one call of ``positions_m``); forget the links if they moved."""
        pos = np.asarray(self._positions_m(), dtype=np.float64)
        raw = pos.tobytes()
        if raw == self._snapshot_bytes and pos.shape == self._snapshot_shape:
            return
        if pos.shape != (self._n, 2):
            raise PositionsShapeError(
                f"positions_m() must return shape ({self._n}, 2) in metres, got {pos.shape}"
            )
        self._snapshot = pos.copy()
        self._snapshot_bytes = raw
        self._snapshot_shape = pos.shape
        self._cache = [None] * self._n
        self._blocks = {}

    def links(self, sender: int) -> SenderLinks:
        """Links of ``sender`` for the positions read by the last :meth:`refresh`."""
        found = self._cache[sender]
        if found is not None:
            return found
        block_index = sender // self._rows_per_block
        rows = self._blocks.get(block_index)
        if rows is None:
            rows = self._compute_rows(block_index * self._rows_per_block)
            self._blocks[block_index] = rows
        k = sender - rows.first
        a, b = rows.bounds[k], rows.bounds[k + 1]
        found = SenderLinks(
            sender,
            rows.receivers[a:b],
            rows.cand_distance_m[a:b],
            rows.cand_delay_s[a:b],
            rows.cand_mean_rx_dbm[a:b],
            rows.cand_mean_rx_mw[a:b],
            rows.distance_m[k],
            rows.mean_rx_dbm[k],
            rows.within[k],
        )
        self._cache[sender] = found
        return found

    def _compute_rows(self, first: int) -> _SenderRows:
        """Links of the senders of the block starting at ``first``, (rows, N) arrays at once."""
        pos = self._snapshot
        if pos is None:
            raise PositionsShapeError("LinkTable.refresh() must be called before links()")
        stop = min(first + self._rows_per_block, self._n)
        n_rows = stop - first
        delta = pos[None, :, :] - pos[first:stop, None, :]
        dist = np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))
        gain_db = self._path_loss.gain_db(
            np.maximum(dist, self._min_distance_m).ravel(), self._freq_hz
        )
        # a new array: the model's result is not modified (it may be a model's own)
        mean_dbm = (
            np.asarray(gain_db, dtype=np.float64).reshape(n_rows, self._n)
            + self._tx_power_dbm[first:stop, None]
        )
        within = mean_dbm >= self._cutoff_dbm
        within.reshape(-1)[first :: self._n + 1][:n_rows] = False  # each sender's own entry
        row, receivers = np.nonzero(within)
        cand_dist = dist[row, receivers]
        cand_dbm = mean_dbm[row, receivers]
        bounds = list(itertools.accumulate(within.sum(axis=1).tolist(), initial=0))
        return _SenderRows(
            first,
            dist,
            mean_dbm,
            within,
            receivers,
            bounds,
            cand_dist,
            cand_dist / SPEED_OF_LIGHT_MPS,
            cand_dbm,
            np.power(10.0, cand_dbm / 10.0),
        )


class FadingDraws:
    """Per-sender fading gains (linear and dB), pre-drawn in blocks of whole frames.

    The ``k``-th frame of sender ``s`` uses row ``k`` of its stream: one gain for every station
    ``0..N-1`` in index order, so a link's gain never depends on which stations are in range.

    Parameters
    ----------
    fading : FadingModel
        Small-scale fading model.
    rngs : list of numpy.random.Generator, length N
        One stream per sender.
    n_stations : int
        Number of stations N.
    """

    def __init__(
        self, fading: FadingModel, rngs: list[np.random.Generator], n_stations: int
    ) -> None:
        self._fading = fading
        self._rngs = rngs
        self._n = n_stations
        self._rows = max(1, FADING_BLOCK_DRAWS // n_stations)
        self._linear: list[FloatArray] = [np.empty((0, n_stations))] * n_stations
        self._db: list[FloatArray] = [np.empty((0, n_stations))] * n_stations
        self._next = [self._rows] * n_stations

    def next_row(self, sender: int) -> tuple[FloatArray, FloatArray]:
        """Gains ζ (linear) and ``10 log10 ζ`` (dB) of the next frame of ``sender``, (N,) each."""
        k = self._next[sender]
        if k >= self._rows:
            zeta = np.asarray(
                self._fading.power_gain(self._rngs[sender], self._rows * self._n), dtype=np.float64
            ).reshape(self._rows, self._n)
            self._linear[sender] = zeta
            with np.errstate(divide="ignore"):
                self._db[sender] = 10.0 * np.log10(zeta)
            k = 0
        self._next[sender] = k + 1
        return self._linear[sender][k], self._db[sender][k]
