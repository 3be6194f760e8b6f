"""The shared 802.11p medium: who hears whom, carrier sense, overlaps and reception.

One :class:`Medium` serves ``N`` stations (indices ``0 .. N-1``). Each transmission costs two
SimPy events (start, end) and one vectorised channel evaluation over the stations whose mean
received power is above the cut-off; decoded frames are handed to ``on_deliver`` at their
arrival time, one event per distinct arrival time.

Why this module is long: the on-air state and the SimPy event code are still one class; they
are being separated (the on-air state as pure arrays).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, cast

import numpy as np
import simpy
from numpy.typing import NDArray

from channel.protocols import FadingModel, LossCause, PathLossModel, ReceptionModel
from cosim.net.frames import Frame, FrameSubscriber, IndexArray
from cosim.net.links import FadingRows, LinkTable, SenderLinks, fading_rows
from cosim.net.phy import airtime_s

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

_HALF_DUPLEX = np.int8(LossCause.HALF_DUPLEX)
_NOT_SYNCHRONISED = np.int8(LossCause.NOT_SYNCHRONISED)
_BELOW = np.int8(LossCause.BELOW_SENSITIVITY)
_INTERFERENCE = np.int8(LossCause.INTERFERENCE)
_BIT_ERRORS = np.int8(LossCause.BIT_ERRORS)
_NONE: NDArray[np.intp] = np.zeros(0, dtype=np.intp)


class MediumConfigError(ValueError):
    """A :class:`Medium` argument has the wrong shape, length or value."""


class MediumStateError(RuntimeError):
    """A station asked the medium for something its state does not allow."""


class MacListener(Protocol):
    """What the medium calls back on a station (see :class:`cosim.net.station.Station`)."""

    index: int

    def on_medium_busy(self, now_s: float) -> None:
        """The medium turned busy at this station (called only while it contends)."""
        ...

    def on_medium_idle(self, now_s: float) -> None:
        """The medium turned idle at this station (called only while it contends)."""
        ...

    def on_tx_end(self, now_s: float) -> None:
        """This station's own transmission ended."""
        ...


PostReception = Callable[[int, IndexArray], NDArray[np.bool_]]
"""``lost(sender, receivers)``: a post-reception stage's losses of one frame (True = lost), stepped
once per frame at its end; a decoded frame it loses is recorded as ``BIT_ERRORS``."""

DeliverCallback = Callable[[Frame, int, float], Any]
"""``on_deliver(frame, receiver_index, rx_time_s)``, called at ``rx_time_s``."""


@dataclass(slots=True, eq=False)
class _OnAir:
    """Book-keeping of one frame while it is on the air (arrays over its candidate receivers)."""

    frame: Frame
    links: SenderLinks
    rx_power_dbm: FloatArray
    rx_power_mw: FloatArray
    status: NDArray[np.int8]
    """0, or a loss cause known before the end (half duplex, not synchronised)."""
    peak_interference_mw: FloatArray
    fade_db: FloatArray
    """The sender's fading row for this frame, shape (N,)."""
    touched: bool
    """Whether ``status`` holds any non-zero entry."""


class Medium:
    """Broadcast radio medium shared by ``N`` stations.

    Parameters
    ----------
    env : simpy.Environment
        Simulation environment (time in s).
    positions_m : callable () -> ndarray, shape (N, 2)
        Current station positions (m); called once per transmitted frame.
    path_loss, fading, reception
        Channel stages (:mod:`channel.protocols`).
    freq_hz : float
        Carrier frequency (Hz).
    tx_power_dbm : array_like, shape (N,)
        Transmit power of each station (dBm).
    link_rngs : sequence of numpy.random.Generator, length N
        Fading stream of each sender; a frame from ``s`` draws one gain for every station
        ``0..N-1`` in index order (pre-drawn in blocks), so the gain of link ``s → r`` for the
        ``k``-th frame of ``s`` does not depend on who else is in range.
    decision_rngs : sequence of numpy.random.Generator, length N
        Bit-error stream of each sender, passed to ``reception.decide`` for its frames.
    ed_threshold_dbm : float
        Energy-detection carrier-sense threshold (dBm) on the total power present.
    cutoff_dbm : float
        Stations whose mean received power (before fading) is below this (dBm) are neither
        receivers nor interferers of the frame. Default −110 dBm: 25 dB under the most sensitive
        rate's sync threshold and 13 dB under the thermal noise floor.
    min_distance_m : float
        Distances are clamped to at least this (m) before path loss (co-located stations).
    subscribers : sequence of FrameSubscriber
        Told of every frame put on the air or dropped at a queue, and of its per-receiver
        outcomes when it ends (the frame log is one of them).
    on_deliver : callable, optional
        ``on_deliver(frame, receiver_index, rx_time_s)`` for each decoded frame, at its arrival.
    capture_threshold_db : float, optional
        Frame capture (off by default): a receiver decoding a frame switches to a new one that
        arrives at least this much stronger (dB); the first is then lost (``INTERFERENCE``).
    post_reception : callable, optional
        A post-reception loss stage (:data:`PostReception`, e.g. Gilbert–Elliott).
    """

    def __init__(
        self,
        env: simpy.Environment,
        positions_m: Callable[[], NDArray[np.float64]],
        path_loss: PathLossModel,
        fading: FadingModel | FadingRows,
        reception: ReceptionModel,
        freq_hz: float,
        tx_power_dbm: NDArray[np.float64] | Sequence[float],
        link_rngs: Sequence[np.random.Generator],
        decision_rngs: Sequence[np.random.Generator],
        ed_threshold_dbm: float = -65.0,
        cutoff_dbm: float = -110.0,
        min_distance_m: float = 1.0,
        subscribers: Sequence[FrameSubscriber] = (),
        on_deliver: DeliverCallback | None = None,
        capture_threshold_db: float | None = None,
        post_reception: PostReception | None = None,
    ) -> None:
        power = np.asarray(tx_power_dbm, dtype=np.float64)
        if power.ndim != 1 or power.size == 0 or not np.all(np.isfinite(power)):
            raise MediumConfigError(
                f"tx_power_dbm must be a non-empty 1-D array of finite dBm values, got shape "
                f"{power.shape}"
            )
        n = power.size
        if len(link_rngs) != n or len(decision_rngs) != n:
            raise MediumConfigError(
                f"expected one link and one decision Generator per station ({n}); got "
                f"{len(link_rngs)} and {len(decision_rngs)}"
            )
        if not (freq_hz > 0.0 and math.isfinite(freq_hz)):
            raise MediumConfigError(f"freq_hz must be a finite frequency > 0 Hz, got {freq_hz!r}")
        if not min_distance_m > 0.0:
            raise MediumConfigError(f"min_distance_m must be > 0 m, got {min_distance_m!r}")
        for name, value in (("ed_threshold_dbm", ed_threshold_dbm), ("cutoff_dbm", cutoff_dbm)):
            if not math.isfinite(value):
                raise MediumConfigError(f"{name} must be a finite dBm value, got {value!r}")
        self.env = env
        self.n_stations = n
        self.freq_hz = float(freq_hz)
        self.tx_power_dbm = power
        self.ed_threshold_dbm = float(ed_threshold_dbm)
        self.cutoff_dbm = float(cutoff_dbm)
        self.min_distance_m = float(min_distance_m)
        self.subscribers = tuple(subscribers)
        self._out_of_range_wanted = any(s.wants_out_of_range for s in self.subscribers)
        self.on_deliver = on_deliver
        if capture_threshold_db is not None and not math.isfinite(capture_threshold_db):
            raise MediumConfigError(
                "capture_threshold_db must be a finite dB value or None, got "
                f"{capture_threshold_db!r}"
            )
        self.capture_threshold_db = capture_threshold_db
        self._post_reception = post_reception
        self._links = LinkTable(
            positions_m, path_loss, self.freq_hz, power, self.cutoff_dbm, self.min_distance_m
        )
        self._fading = fading_rows(fading, link_rngs, n)
        self._reception = reception
        self._decision_rngs = list(decision_rngs)
        self.fast_paths = True
        """Use the shortcuts for an empty medium (tests compare them with the general path)."""
        self._ed_mw = 10.0 ** (self.ed_threshold_dbm / 10.0)

        self._power_mw = np.zeros(n)
        """Total power of frames on air at each station (mW), own transmission excluded."""
        self._n_on_air = np.zeros(n, dtype=np.int32)
        """Number of frames on air contributing to ``_power_mw`` at each station."""
        self._locked = np.full(n, -1, dtype=np.int64)
        """Frame id each station is decoding, −1 if none."""
        self._transmitting = np.zeros(n, dtype=bool)
        self._busy = np.zeros(n, dtype=bool)
        """Carrier sense: transmitting, or locked on a frame, or power ≥ ED (kept up to date)."""
        self._contending = np.zeros(n, dtype=bool)
        self._n_contending = 0
        """Stations with a frame pending: when none, no carrier-sense transition is reported."""
        self._listeners: list[MacListener | None] = [None] * n
        self._on_air: dict[int, _OnAir] = {}
        self._next_frame_id = 0

        self._airtime_cache: dict[tuple[int, float], float] = {}
        self._sync_cache: dict[float, float] = {}
        self._ed_implies_sync: dict[float, bool] = {}

    # --- station side -------------------------------------------------------------------------

    def attach(self, station: MacListener) -> None:
        """Register the MAC of station ``station.index`` for carrier-sense callbacks."""
        i = station.index
        if not 0 <= i < self.n_stations:
            raise MediumConfigError(f"station index must be in 0..{self.n_stations - 1}, got {i}")
        if self._listeners[i] is not None:
            raise MediumConfigError(f"station {i} is already attached to this medium")
        self._listeners[i] = station

    def new_frame(
        self,
        sender: int,
        size_bytes: int,
        rate_mbps: float,
        payload: object,
        tx_power_dbm: float | None = None,
    ) -> Frame:
        """Create a frame with the next id, created now."""
        fid = self._next_frame_id
        self._next_frame_id = fid + 1
        return Frame(
            fid, sender, size_bytes, rate_mbps, payload, self.env.now, tx_power_dbm=tx_power_dbm
        )

    def record_drop(self, frame: Frame) -> None:
        """Record a frame refused by its sender's full queue."""
        for subscriber in self.subscribers:
            subscriber.on_frame(frame, LossCause.QUEUE_FULL)

    def set_contending(self, index: int, contending: bool) -> None:
        """Whether station ``index`` wants carrier-sense transitions (it has a frame pending)."""
        if bool(self._contending[index]) != contending:
            self._contending[index] = contending
            self._n_contending += 1 if contending else -1

    def is_busy(self, index: int) -> bool:
        """Carrier sense at station ``index``: transmitting, decoding a frame, or energy ≥ ED."""
        return bool(self._busy[index])

    def power_present_dbm(self, index: int) -> float:
        """Total power of other stations' frames present at station ``index`` now (dBm)."""
        p = float(self._power_mw[index])
        return 10.0 * math.log10(p) if p > 0.0 else -math.inf

    def airtime_s(self, size_bytes: int, rate_mbps: float) -> float:
        """Airtime (s) of a frame, cached per (size, rate)."""
        key = (size_bytes, rate_mbps)
        t = self._airtime_cache.get(key)
        if t is None:
            t = airtime_s(size_bytes, rate_mbps)
            self._airtime_cache[key] = t
        return t

    # --- transmission start -------------------------------------------------------------------

    def _sync_threshold_dbm(self, rate_mbps: float) -> float:
        t = self._sync_cache.get(rate_mbps)
        if t is None:
            t = float(self._reception.sync_threshold_dbm(rate_mbps))
            self._sync_cache[rate_mbps] = t
            # Then on an empty medium, energy detection never adds to what locking makes busy.
            self._ed_implies_sync[rate_mbps] = self.ed_threshold_dbm >= t
        return t

    def start_transmission(self, frame: Frame) -> None:
        """Put ``frame`` on the air now (called by its sender's MAC when it wins access)."""
        now = self.env.now
        s = frame.sender
        if self._transmitting[s]:
            raise MediumStateError(f"station {s} started a transmission while transmitting")
        airtime = self.airtime_s(frame.size_bytes, frame.rate_mbps)
        frame.tx_start_s = now
        frame.tx_end_s = now + airtime
        fid = frame.frame_id

        self._links.refresh()
        links = self._links.links(s)
        cand = links.receivers
        zeta, fade_db = self._fading.next_row(s)
        rx_dbm = links.mean_rx_dbm + fade_db[cand]
        rx_mw = links.mean_rx_mw * zeta[cand]
        lockable = rx_dbm >= self._sync_threshold_dbm(frame.rate_mbps)
        busy = self._busy
        contending = self._contending

        if not self._on_air and self.fast_paths:
            # Empty medium: nobody else transmits, decodes or has power present.
            self._transmitting[s] = True
            busy[s] = True
            self._power_mw[cand] = rx_mw
            self._n_on_air[cand] = 1
            self._locked[cand[lockable]] = fid
            now_busy = (
                lockable
                if self._ed_implies_sync[frame.rate_mbps]
                else (lockable | (rx_mw >= self._ed_mw))
            )
            busy[cand] = now_busy
            status = np.zeros(cand.shape[0], dtype=np.int8)
            interference = np.zeros(cand.shape[0])
            touched = False
            turned_busy = cand[now_busy & contending[cand]] if self._n_contending else _NONE
        else:
            # The sender stops decoding whatever it was locked on (same-slot access) and every
            # frame on air that reaches it is marked half duplex there.
            self._locked[s] = -1
            for other in self._on_air.values():
                r = other.links.receivers
                k = int(np.searchsorted(r, s))
                if k < r.shape[0] and r[k] == s and other.status[k] == 0:
                    other.status[k] = _HALF_DUPLEX
                    other.touched = True
            self._transmitting[s] = True
            busy[s] = True

            was_busy = busy[cand]
            power = self._power_mw[cand] + rx_mw
            self._power_mw[cand] = power
            count = self._n_on_air[cand] + 1
            self._n_on_air[cand] = count

            status = np.zeros(cand.shape[0], dtype=np.int8)
            tx_there = self._transmitting[cand]
            status[tx_there] = _HALF_DUPLEX
            lockable &= ~tx_there
            locked = self._locked[cand]
            already = locked >= 0
            status[lockable & already] = _NOT_SYNCHRONISED
            locks = lockable & ~already
            locked[locks] = fid
            self._locked[cand[locks]] = fid
            if self.capture_threshold_db is not None:
                self._capture(fid, cand, rx_dbm, lockable & already, locked, status)

            interference = power - rx_mw
            interference[count == 1] = 0.0
            np.maximum(interference, 0.0, out=interference)
            for other in self._on_air.values():
                present = self._power_mw[other.links.receivers] - other.rx_power_mw
                np.maximum(other.peak_interference_mw, present, out=other.peak_interference_mw)

            now_busy = tx_there | (locked >= 0) | (power >= self._ed_mw)
            busy[cand] = now_busy
            touched = bool(np.count_nonzero(status))
            turned_busy = (
                cand[now_busy & ~was_busy & contending[cand]] if self._n_contending else _NONE
            )

        self._on_air[fid] = _OnAir(
            frame, links, rx_dbm, rx_mw, status, interference, fade_db, touched
        )
        for subscriber in self.subscribers:
            subscriber.on_frame(frame, LossCause.NONE)
        if turned_busy.shape[0]:
            listeners = self._listeners
            for j in turned_busy.tolist():
                listener = listeners[j]
                if listener is not None:
                    listener.on_medium_busy(now)

        end = self.env.timeout(airtime, value=fid)
        end.callbacks.append(self._end_transmission)

    def _capture(
        self,
        fid: int,
        cand: IndexArray,
        rx_dbm: FloatArray,
        contested: NDArray[np.bool_],
        locked: NDArray[np.int64],
        status: NDArray[np.int8],
    ) -> None:
        """Frame capture: re-lock receivers where the new frame is stronger by the threshold.

        The frame they were decoding is then lost there as ``INTERFERENCE``.
        """
        margin_db = cast(float, self.capture_threshold_db)
        for k in np.flatnonzero(contested).tolist():
            old = self._on_air[int(locked[k])]
            r = int(cand[k])
            j = int(np.searchsorted(old.links.receivers, r))
            if rx_dbm[k] >= old.rx_power_dbm[j] + margin_db:
                if old.status[j] == 0:
                    old.status[j] = _INTERFERENCE
                    old.touched = True
                status[k] = 0
                locked[k] = fid
                self._locked[r] = fid

    # --- transmission end ---------------------------------------------------------------------

    def _end_transmission(self, event: simpy.Event) -> None:
        now = self.env.now
        on_air = self._on_air.pop(cast(int, event.value))
        frame = on_air.frame
        s = frame.sender
        links = on_air.links
        cand = links.receivers
        busy = self._busy

        self._transmitting[s] = False
        if not self._on_air and self.fast_paths:
            # It was the only frame on air: the medium is empty again.
            self._power_mw[cand] = 0.0
            self._n_on_air[cand] = 0
            self._locked[cand] = -1
            turned_idle = cand[busy[cand] & self._contending[cand]] if self._n_contending else _NONE
            busy[cand] = False
            busy[s] = False
        else:
            was_busy = busy[cand]
            power = self._power_mw[cand] - on_air.rx_power_mw
            count = self._n_on_air[cand] - 1
            power[count == 0] = 0.0
            self._power_mw[cand] = power
            self._n_on_air[cand] = count
            locked = self._locked[cand]
            mine = locked == frame.frame_id
            locked[mine] = -1
            self._locked[cand[mine]] = -1
            now_busy = self._transmitting[cand] | (locked >= 0) | (power >= self._ed_mw)
            busy[cand] = now_busy
            busy[s] = self._locked[s] >= 0 or self._power_mw[s] >= self._ed_mw
            turned_idle = (
                cand[was_busy & ~now_busy & self._contending[cand]] if self._n_contending else _NONE
            )

        outcome = self._reception.decide(
            on_air.rx_power_dbm,
            on_air.peak_interference_mw,
            frame.rate_mbps,
            frame.size_bytes,
            self._decision_rngs[s],
        )
        cause = outcome.cause
        if on_air.touched:
            cause = np.array(cause, dtype=np.int8)
            status = on_air.status
            override = (status != 0) & (cause != _BELOW)
            cause[override] = status[override]
            decoded = cause == 0
        else:
            decoded = outcome.decoded
        if self._post_reception is not None:
            lost = self._post_reception(s, cand) & decoded
            if np.count_nonzero(lost):
                cause = np.array(cause, dtype=np.int8)
                cause[lost] = _BIT_ERRORS
                decoded = decoded & ~lost

        if self.subscribers:
            self._report_receptions(frame, on_air, cause, decoded, outcome.sinr_db, now)

        if self.on_deliver is not None and np.count_nonzero(decoded):
            self._schedule_deliveries(frame, cand[decoded], links.delay_s[decoded])

        listener = self._listeners[s]
        if listener is not None:
            listener.on_tx_end(now)
        if turned_idle.shape[0]:
            listeners = self._listeners
            for j in turned_idle.tolist():
                other = listeners[j]
                if other is not None:
                    other.on_medium_idle(now)

    def _report_receptions(
        self,
        frame: Frame,
        on_air: _OnAir,
        cause: NDArray[np.int8],
        decoded: NDArray[np.bool_],
        sinr_db: FloatArray,
        now: float,
    ) -> None:
        """Tell the subscribers each candidate's outcome (and, if wanted, the out-of-range rows)."""
        links = on_air.links
        cand = links.receivers
        rx_time = now + links.delay_s
        rx_time[~decoded] = np.nan
        self._each_receptions(
            frame, cand, rx_time, cause, links.distance_m, on_air.rx_power_dbm, sinr_db
        )
        out = links.out_of_range() if self._out_of_range_wanted else _NONE
        if out.shape[0]:
            m = out.shape[0]
            nan = np.full(m, np.nan)
            below = np.full(m, _BELOW, dtype=np.int8)
            out_dbm = links.all_mean_rx_dbm[out] + on_air.fade_db[out]
            self._each_receptions(frame, out, nan, below, links.all_distance_m[out], out_dbm, nan)

    def _each_receptions(self, frame: Frame, *columns: NDArray[Any]) -> None:
        for subscriber in self.subscribers:
            subscriber.on_receptions(frame, *columns)

    def _schedule_deliveries(
        self, frame: Frame, receivers: IndexArray, delay_s: FloatArray
    ) -> None:
        if receivers.shape[0] == 1:
            ev = self.env.timeout(float(delay_s[0]), value=(frame, [int(receivers[0])]))
            ev.callbacks.append(self._deliver)
            return
        order = np.argsort(delay_s, kind="stable")
        delays = delay_s[order].tolist()
        who = receivers[order].tolist()
        start = 0
        n = len(delays)
        while start < n:
            stop = start + 1
            while stop < n and delays[stop] == delays[start]:
                stop += 1
            ev = self.env.timeout(delays[start], value=(frame, who[start:stop]))
            ev.callbacks.append(self._deliver)
            start = stop

    def _deliver(self, event: simpy.Event) -> None:
        frame, receivers = cast(tuple[Frame, list[int]], event.value)
        now = self.env.now
        callback = self.on_deliver
        if callback is not None:
            for r in receivers:
                callback(frame, r, now)
