"""Where the medium calls the channel stages: link geometry, path loss, shadowing and fading.

The medium asks for the current positions once per frame. When they are unchanged since the last
frame (parked vehicles, or several frames between two motion ticks), each sender's distances and
path gains are reused instead of recomputed. The transmit power is the frame's: a sender's links
are kept per power it used since the last move (usually one), each built from the cached gains
with one addition and one comparison. Inactive stations (:meth:`LinkTable.set_active`) are never
candidates.

Per frame, the medium takes one row of gains of the sender to every station from a
:class:`FadingRows` source: :class:`FadingDraws` for a stateless (v1) fading model alone, as
before, or :class:`~cosim.net.link_stages.LinkStages` when a stage needs time, vehicle ids and
kinematics (shadowing, fading with memory, post-reception losses). Every stage's output is
checked where it is called (:mod:`channel.guard`): a model that raises or returns a wrong
shape, NaN/inf or negative gains stops the run with one
:class:`~channel.errors.ChannelStageError` naming the model, the stage and what was wrong.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from agents.periodic import wrapped_offsets_m
from channel.guard import call, checked
from channel.path_loss import SPEED_OF_LIGHT_MPS
from channel.protocols import FadingModel, PathLossModel
from channel.stages import is_link_fading
from cosim.net.frames import IndexArray

FloatArray = NDArray[np.float64]

FADING_BLOCK_DRAWS: int = 8192
"""Fading gains pre-drawn per sender and block: ``max(1, 8192 // N)`` frames of ``N`` links."""


_NO_STATIONS: IndexArray = np.zeros(0, dtype=np.intp)
_NO_STATIONS.flags.writeable = False


class PositionsShapeError(ValueError):
    """``positions_m()`` returned an array that is not of shape (N, 2)."""


@dataclass(slots=True, eq=False)
class SenderLinks:
    """Links from one sender to the stations inside its power cut-off.

    Attributes
    ----------
    sender : int
        Index of the sender.
    receivers : ndarray of intp, shape (n,)
        Candidate receivers (sorted indices, sender excluded).
    distance_m, delay_s, mean_rx_dbm, mean_rx_mw : ndarray, shape (n,)
        Distance (m), propagation delay d/c (s) and mean received power before fading (dBm,
        and mW) of the candidates.
    window_s : ndarray, shape (n,)
        Collision window ``cca_time + rx_tx_turnaround + d/c`` of each candidate (s).
    all_distance_m, all_mean_rx_dbm : ndarray, shape (N,)
        The same for every station (the sender's own entry is meaningless).
    within : ndarray of bool, shape (N,)
        Candidate mask.
    active : ndarray of bool, shape (N,)
        Stations active when these links were built (the others are not even out of range).
    """

    sender: int
    receivers: IndexArray
    distance_m: FloatArray
    delay_s: FloatArray
    mean_rx_dbm: FloatArray
    mean_rx_mw: FloatArray
    window_s: FloatArray
    all_distance_m: FloatArray
    all_mean_rx_dbm: FloatArray
    within: NDArray[np.bool_]
    active: NDArray[np.bool_]
    _out_of_range: IndexArray | None = field(default=None, init=False, repr=False)

    def out_of_range(self) -> IndexArray:
        """The stations outside the cut-off, sender excluded (sorted indices; computed once)."""
        out = self._out_of_range
        if out is None:
            if self.receivers.shape[0] == self.within.shape[0] - 1:
                out = _NO_STATIONS  # every other station is in range
            else:
                out = np.flatnonzero(~self.within & self.active)
                out = out[out != self.sender]
            self._out_of_range = out
        return out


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
    n_stations : int
        Number of stations N.
    cutoff_dbm : float
        Mean received power (dBm) below which a station is not a candidate receiver.
    min_distance_m : float
        Distances are clamped to at least this (m) before path loss.
    window_base_s : float
        CCA time + RX/TX turnaround (s), to which each link's d/c is added.
    period_x_m : float, optional
        The world wraps around in x with this period (m): x offsets are folded the short way
        round (:func:`agents.periodic.wrapped_offsets_m`) before distances are taken. None: a
        plane.
    """

    def __init__(
        self,
        positions_m: Callable[[], NDArray[np.float64]],
        path_loss: PathLossModel,
        freq_hz: float,
        n_stations: int,
        cutoff_dbm: float,
        min_distance_m: float,
        window_base_s: float = 0.0,
        period_x_m: float | None = None,
    ) -> None:
        if period_x_m is not None and not (period_x_m > 0.0 and np.isfinite(period_x_m)):
            raise ValueError(
                f"period_x_m must be a finite length > 0 m or None, got {period_x_m!r}"
            )
        self._period_x_m = period_x_m
        self._window_base_s = window_base_s
        self._positions_m = positions_m
        self._path_loss = path_loss
        self._freq_hz = freq_hz
        self._cutoff_dbm = cutoff_dbm
        self._min_distance_m = min_distance_m
        n = n_stations
        self._n = n
        self._snapshot: FloatArray | None = None
        self._snapshot_bytes = b""
        self._snapshot_shape: tuple[int, ...] = ()
        self._gains: list[tuple[FloatArray, FloatArray] | None] = [None] * n
        self._cache: list[dict[float, SenderLinks]] = [{} for _ in range(n)]
        self._active = np.ones(n, dtype=bool)

    def set_active(self, active: NDArray[np.bool_]) -> None:
        """Only stations with ``active[i]`` are candidate receivers from now on (shape (N,))."""
        self._active = np.array(active, dtype=bool)
        self._cache = [{} for _ in range(self._n)]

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
        self._gains = [None] * self._n
        self._cache = [{} for _ in range(self._n)]

    def links(self, sender: int, tx_power_dbm: float) -> SenderLinks:
        """Links of ``sender`` at ``tx_power_dbm`` for the positions of the last :meth:`refresh`."""
        per_power = self._cache[sender]
        found = per_power.get(tx_power_dbm)
        if found is not None:
            return found
        gains = self._gains[sender]
        if gains is None:
            pos = self._snapshot
            if pos is None:
                raise PositionsShapeError("LinkTable.refresh() must be called before links()")
            delta = pos - pos[sender]
            if self._period_x_m is not None:
                delta[:, 0] = wrapped_offsets_m(delta[:, 0], self._period_x_m)
            dist = np.sqrt(np.einsum("ij,ij->i", delta, delta))
            model = self._path_loss
            gain = call(
                "path_loss",
                model,
                model.gain_db,
                np.maximum(dist, self._min_distance_m),
                self._freq_hz,
            )
            gains = (dist, checked("path_loss", model, gain, self._n))
            self._gains[sender] = gains
        dist, gain_db = gains
        mean_dbm = gain_db + tx_power_dbm
        within = mean_dbm >= self._cutoff_dbm
        within &= self._active
        within[sender] = False
        cand = np.flatnonzero(within)
        cand_dist = dist[cand]
        cand_dbm = mean_dbm[cand]
        delay = cand_dist / SPEED_OF_LIGHT_MPS
        found = SenderLinks(
            sender,
            cand,
            cand_dist,
            delay,
            cand_dbm,
            np.power(10.0, cand_dbm / 10.0),
            delay + self._window_base_s,
            dist,
            mean_dbm,
            within,
            self._active,
        )
        per_power[tx_power_dbm] = found
        return found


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
        if is_link_fading(fading):
            raise TypeError("FadingDraws draws stateless (v1) models only; use LinkStages")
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
            size = self._rows * self._n
            model = self._fading
            drawn = call("fading", model, model.power_gain, self._rngs[sender], size)
            zeta = checked("fading", model, drawn, size, non_negative=True).reshape(
                self._rows, self._n
            )
            self._linear[sender] = zeta
            with np.errstate(divide="ignore"):
                self._db[sender] = 10.0 * np.log10(zeta)
            k = 0
        self._next[sender] = k + 1
        return self._linear[sender][k], self._db[sender][k]


class FadingRows(Protocol):
    """Where the medium takes per-frame gains from: :class:`FadingDraws` or :class:`LinkStages`."""

    def next_row(self, sender: int) -> tuple[FloatArray, FloatArray]:
        """Gains (linear) and the same in dB of the next frame of ``sender``, (N,) each."""
        ...


def fading_rows(
    fading: FadingModel | FadingRows, rngs: Sequence[np.random.Generator], n_stations: int
) -> FadingRows:
    """``fading`` if it already gives rows (a :class:`LinkStages`), else :class:`FadingDraws`."""
    if callable(getattr(fading, "next_row", None)):
        return fading  # type: ignore[return-value]
    return FadingDraws(fading, list(rngs), n_stations)  # type: ignore[arg-type]
