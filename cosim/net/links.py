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

Why this module is long: the link table's neighbour query (the reach of a power, the sorted-x
search on a plane and round a wrapped road) and its lazily computed all-station rows belong with
the candidates they bound, and the per-frame fading rows are the other half of the same
per-sender contract; split, each half would need the other's private caches.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from agents.periodic import wrapped_offsets_m
from channel.fading import NoFading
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


REACH_GRID_POINTS: int = 8192
"""Distances (log-spaced from ``min_distance_m`` to :data:`REACH_MAX_M`) on which the path-loss
model is evaluated once to find a power's reach (:meth:`LinkTable.reach_m`)."""
REACH_MAX_M: float = 1e6
"""Beyond this (m) no reach is looked for: a model still above the cut-off there gets none."""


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
    active : ndarray of bool, shape (N,)
        Stations active when these links were built (the others are not even out of range).

    The rows of every station (:attr:`all_distance_m`, :attr:`all_mean_rx_dbm`,
    :attr:`within`, :meth:`out_of_range`) are computed on first use only: a frame's cost
    grows with its candidates, not with ``N``, unless someone asks for them (a frame log
    with out-of-range rows).
    """

    __slots__ = (
        "_all",
        "_full",
        "_out_of_range",
        "_within",
        "active",
        "delay_s",
        "distance_m",
        "mean_rx_dbm",
        "mean_rx_mw",
        "receivers",
        "rx_cache",
        "sender",
        "tx_power_dbm",
        "window_s",
    )

    def __init__(
        self,
        sender: int,
        receivers: IndexArray,
        distance_m: FloatArray,
        delay_s: FloatArray,
        mean_rx_dbm: FloatArray,
        mean_rx_mw: FloatArray,
        window_s: FloatArray,
        active: NDArray[np.bool_],
        tx_power_dbm: float,
        full: Callable[[int], tuple[FloatArray, FloatArray]],
    ) -> None:
        self.sender = sender
        self.receivers = receivers
        self.distance_m = distance_m
        self.delay_s = delay_s
        self.mean_rx_dbm = mean_rx_dbm
        self.mean_rx_mw = mean_rx_mw
        self.window_s = window_s
        self.active = active
        self.tx_power_dbm = tx_power_dbm
        self._full = full
        self._all: tuple[FloatArray, FloatArray] | None = None
        self._within: NDArray[np.bool_] | None = None
        self._out_of_range: IndexArray | None = None
        self.rx_cache: tuple[FloatArray, FloatArray, FloatArray] | None = None
        """The medium's (gain row in dB, received dBm, received mW) of the last frame, kept
        when the row is read-only (a frozen row handed out again)."""

    def _rows(self) -> tuple[FloatArray, FloatArray]:
        rows = self._all
        if rows is None:
            dist, gain_db = self._full(self.sender)
            rows = (dist, gain_db + self.tx_power_dbm)
            self._all = rows
        return rows

    @property
    def all_distance_m(self) -> FloatArray:
        """Distance (m) to every station, shape (N,) (the sender's own entry is 0)."""
        return self._rows()[0]

    @property
    def all_mean_rx_dbm(self) -> FloatArray:
        """Mean received power (dBm) at every station, shape (N,) (the sender's is meaningless)."""
        return self._rows()[1]

    @property
    def within(self) -> NDArray[np.bool_]:
        """Candidate mask, shape (N,)."""
        mask = self._within
        if mask is None:
            mask = np.zeros(self.active.shape[0], dtype=bool)
            mask[self.receivers] = True
            self._within = mask
        return mask

    def out_of_range(self) -> IndexArray:
        """The stations outside the cut-off, sender excluded (sorted indices; computed once)."""
        out = self._out_of_range
        if out is None:
            if self.receivers.shape[0] == self.active.shape[0] - 1:
                out = _NO_STATIONS  # every other station is in range
            else:
                out = np.flatnonzero(~self.within & self.active)
                out = out[out != self.sender]
            self._out_of_range = out
        return out


class LinkTable:
    """Links of every sender for the current positions, computed for nearby stations only.

    A sender's candidates are the active stations whose mean received power (path gain plus
    transmit power, before shadowing and fading) is at least the cut-off. The path-loss model
    is evaluated only for the stations whose x lies within the power's *reach* of the sender
    (:meth:`reach_m`), found by a binary search in the stations' x coordinates, sorted once
    per move; the cut-off is then applied to their exact mean power, so the candidates are
    exactly those of an evaluation over all ``N`` stations (a test checks it). ``|Δx| ≤ d``
    is necessary for a distance ``≤ d``, on a plane and the short way round a wrapped road.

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
        self._near: list[tuple[float, IndexArray, FloatArray, FloatArray] | None] = [None] * n
        """Per sender: (reach, stations within it, their distances, their path gains)."""
        self._cache: list[dict[float, SenderLinks]] = [{} for _ in range(n)]
        self._active = np.ones(n, dtype=bool)
        self._reach: dict[float, float] = {}
        self._grid: tuple[FloatArray, FloatArray] | None = None
        self._order: IndexArray = np.arange(n)
        self._sorted_x: FloatArray = np.zeros(n)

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
        x = pos[:, 0]
        if self._period_x_m is not None:
            x = np.mod(x, self._period_x_m)
        self._order = np.argsort(x, kind="stable")
        self._sorted_x = x[self._order]
        self._near = [None] * self._n
        self._cache = [{} for _ in range(self._n)]

    def reach_m(self, tx_power_dbm: float) -> float:
        """Distance (m) beyond which a frame at ``tx_power_dbm`` is under the cut-off (inf: none).

        The path gain is evaluated once on :data:`REACH_GRID_POINTS` log-spaced distances (0.17 %
        apart) up to :data:`REACH_MAX_M`; the reach is the grid distance after the last one at
        or above the cut-off (times ``1 + 1e-9`` for rounding). It is exact for a gain that does
        not rise with distance between two neighbouring grid points beyond that one — true of
        every path-loss model shipped (log-distance, Friis, two-ray envelope, WINNER+ B1 with
        its free-space floor, all non-increasing). A model still at or above the cut-off at
        :data:`REACH_MAX_M` gets no reach: every station is evaluated.
        """
        reach = self._reach.get(tx_power_dbm)
        if reach is None:
            grid = self._grid
            if grid is None:
                d = np.geomspace(self._min_distance_m, REACH_MAX_M, REACH_GRID_POINTS)
                model = self._path_loss
                gain = call("path_loss", model, model.gain_db, d, self._freq_hz)
                grid = (d, checked("path_loss", model, gain, d.shape[0]))
                self._grid = grid
            d, gain = grid
            above = np.flatnonzero(gain + tx_power_dbm >= self._cutoff_dbm)
            if above.shape[0] == 0:
                reach = float(d[0]) * (1.0 + 1e-9)
            elif above[-1] + 1 >= d.shape[0]:
                reach = np.inf
            else:
                reach = float(d[above[-1] + 1]) * (1.0 + 1e-9)
            self._reach[tx_power_dbm] = reach
        return reach

    def _nearby(self, sender: int, reach: float) -> IndexArray | None:
        """Stations whose x is within ``reach`` of the sender's (sorted; None: all of them)."""
        period = self._period_x_m
        if not np.isfinite(reach) or (period is not None and 2.0 * reach >= period):
            return None
        xs = self._sorted_x
        pos = self._snapshot
        if pos is None:
            raise PositionsShapeError("LinkTable.refresh() must be called before links()")
        x0 = float(pos[sender, 0])
        if period is not None:
            x0 %= period
        lo, hi = x0 - reach, x0 + reach
        if period is None or (lo >= 0.0 and hi < period):
            idx = self._order[
                np.searchsorted(xs, lo, side="left") : np.searchsorted(xs, hi, side="right")
            ]
        elif lo < 0.0:
            idx = np.concatenate(
                (
                    self._order[: np.searchsorted(xs, hi, side="right")],
                    self._order[np.searchsorted(xs, lo + period, side="left") :],
                )
            )
        else:
            idx = np.concatenate(
                (
                    self._order[: np.searchsorted(xs, hi - period, side="right")],
                    self._order[np.searchsorted(xs, lo, side="left") :],
                )
            )
        return np.sort(idx)

    def _gains_of(
        self, sender: int, idx: IndexArray | None, pos: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Distances (m) and path gains (dB) from ``sender`` to ``idx`` (None: every station),
        at positions ``pos`` (default: the last snapshot)."""
        if pos is None:
            pos = self._snapshot
        if pos is None:
            raise PositionsShapeError("LinkTable.refresh() must be called before links()")
        delta = (pos if idx is None else pos[idx]) - pos[sender]
        if self._period_x_m is not None:
            delta[:, 0] = wrapped_offsets_m(delta[:, 0], self._period_x_m)
        dist = np.sqrt(np.einsum("ij,ij->i", delta, delta))
        model = self._path_loss
        gain = call(
            "path_loss", model, model.gain_db, np.maximum(dist, self._min_distance_m), self._freq_hz
        )
        return dist, checked("path_loss", model, gain, dist.shape[0])

    def _all_gains_now(self) -> Callable[[int], tuple[FloatArray, FloatArray]]:
        """Distances and gains to every station (shape (N,) each) at the current snapshot."""
        pos = self._snapshot
        return lambda sender: self._gains_of(sender, None, pos)

    def links(self, sender: int, tx_power_dbm: float) -> SenderLinks:
        """Links of ``sender`` at ``tx_power_dbm`` for the positions of the last :meth:`refresh`."""
        per_power = self._cache[sender]
        found = per_power.get(tx_power_dbm)
        if found is not None:
            return found
        reach = self.reach_m(tx_power_dbm)
        near = self._near[sender]
        if near is None or near[0] < reach:
            idx = self._nearby(sender, reach)
            dist, gain_db = self._gains_of(sender, idx)
            near = (reach, np.arange(self._n) if idx is None else idx, dist, gain_db)
            self._near[sender] = near
        _, idx, dist, gain_db = near
        mean_dbm = gain_db + tx_power_dbm
        keep = mean_dbm >= self._cutoff_dbm
        keep &= self._active[idx]
        keep &= idx != sender
        cand = idx[keep]
        cand_dist = dist[keep]
        cand_dbm = mean_dbm[keep]
        delay = cand_dist / SPEED_OF_LIGHT_MPS
        found = SenderLinks(
            sender,
            cand,
            cand_dist,
            delay,
            cand_dbm,
            np.power(10.0, cand_dbm / 10.0),
            delay + self._window_base_s,
            self._active,
            tx_power_dbm,
            self._all_gains_now(),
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
        self._unity: tuple[FloatArray, FloatArray] | None = None
        if isinstance(fading, NoFading):  # ζ = 1 and no draws: one read-only row for all
            ones, zeros = np.ones(n_stations), np.zeros(n_stations)
            ones.flags.writeable = False
            zeros.flags.writeable = False
            self._unity = (ones, zeros)
        self._rows = max(1, FADING_BLOCK_DRAWS // n_stations)
        self._linear: list[FloatArray] = [np.empty((0, n_stations))] * n_stations
        self._db: list[FloatArray] = [np.empty((0, n_stations))] * n_stations
        self._next = [self._rows] * n_stations

    whole_rows_cheaper = False
    """Pre-drawn rows: a subset is a view of the same block."""

    def next_row(
        self, sender: int, receivers: IndexArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Gains ζ (linear) and ``10 log10 ζ`` (dB) of the next frame of ``sender``.

        Shape (N,) each, or (n,) for the stations ``receivers`` (sorted indices): the row of
        every station is drawn either way, so the gains do not depend on who is asked for.
        """
        unity = self._unity
        if unity is not None:
            if receivers is None:
                return unity
            n = receivers.shape[0]
            return unity[0][:n], unity[1][:n]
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
        if receivers is None:
            return self._linear[sender][k], self._db[sender][k]
        return self._linear[sender][k, receivers], self._db[sender][k, receivers]


class FadingRows(Protocol):
    """Where the medium takes per-frame gains from: :class:`FadingDraws` or :class:`LinkStages`."""

    @property
    def whole_rows_cheaper(self) -> bool:
        """Whether a whole row costs less than a subset of nearly every station (stages with
        per-link state read their rows as views and step a sender's links with one lag)."""
        ...

    def next_row(
        self, sender: int, receivers: IndexArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Gains (linear) and the same in dB of the next frame of ``sender``: shape (N,) each,
        or (n,) for the stations ``receivers`` (sorted indices) only."""
        ...


def fading_rows(
    fading: FadingModel | FadingRows, rngs: Sequence[np.random.Generator], n_stations: int
) -> FadingRows:
    """``fading`` if it already gives rows (a :class:`LinkStages`), else :class:`FadingDraws`."""
    if callable(getattr(fading, "next_row", None)):
        return fading  # type: ignore[return-value]
    return FadingDraws(fading, list(rngs), n_stations)  # type: ignore[arg-type]
