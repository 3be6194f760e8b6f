"""The shared 802.11p medium: SimPy events around the on-air state, reception and delivery.

One :class:`Medium` serves ``N`` stations (indices ``0 .. N-1``). Each transmission costs two
SimPy events (start, end) and one vectorised channel evaluation over the active stations whose
mean received power is above the cut-off; decoded frames are handed to ``on_deliver`` at their
arrival time, one event per distinct arrival time. What is on the air where (powers, locks,
interference, carrier sense) is :class:`cosim.net.on_air.OnAirState`; the channel busy ratio is
:class:`cosim.net.cbr.BusyRatioTracker`.

Why this module is long: the physics is elsewhere (on-air state, links, CBR); what remains is
the constructor's documented and checked contract (17 parameters, about a third of the file)
and the two event handlers that tie the parts together, which read best next to each other.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, Protocol, cast

import numpy as np
import simpy
from numpy.typing import NDArray

from channel.protocols import FadingModel, LossCause, PathLossModel
from channel.reception import as_reception_model
from cosim.net.cbr import CBR_THRESHOLD_DBM, CBR_WINDOW_S, BusyRatioTracker
from cosim.net.frames import Frame, FrameSubscriber, IndexArray
from cosim.net.links import FadingRows, LinkTable, SenderLinks, fading_rows
from cosim.net.on_air import SEN, OnAirState, combine_causes
from cosim.net.phy import airtime_s

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

_NONE: IndexArray = np.zeros(0, dtype=np.intp)
_PRO = np.int8(LossCause.PRO)


class MediumConfigError(ValueError):
    """A :class:`Medium` argument has the wrong shape, length or value."""


class MediumStateError(RuntimeError):
    """A station asked the medium for something its state does not allow."""


class MacListener(Protocol):
    """What the medium calls back on a station (see :class:`cosim.net.station.Station`)."""

    index: int

    def on_medium_busy(self, now_s: float, window_s: float) -> None:
        """Carrier sense turned busy at this station now (called only while it contends).

        ``window_s`` is the collision window of the frame that made it busy: the station
        perceives the edge ``window_s`` later (CCA time, RX/TX turnaround, d/c).
        """
        ...

    def on_medium_idle(self, now_s: float) -> None:
        """Carrier sense turned idle at this station (called only while it contends)."""
        ...

    def on_tx_end(self, now_s: float) -> None:
        """This station's own transmission ended."""
        ...


PostReception = Callable[[int, IndexArray], NDArray[np.bool_]]
"""``lost(sender, receivers)``: a post-reception stage's losses of one frame (True = lost), stepped
once per frame at its end; a decoded frame it loses is recorded as ``PRO``."""


class CarrierSense(NamedTuple):
    """Carrier-sense state of one station now (:meth:`Medium.carrier_sense`).

    Attributes
    ----------
    busy : bool
        Busy now (transmitting, locked, or energy ≥ ED).
    edge_s : float
        When it last turned busy (s).
    window_s : float
        Collision window of that edge (s): the station sees it from ``edge_s + window_s``.
    idle_since_s : float
        When it last turned idle (s; −inf if never busy).
    """

    busy: bool
    edge_s: float
    window_s: float
    idle_since_s: float


DeliverCallback = Callable[[Frame, int, float], Any]
"""``on_deliver(frame, receiver_index, rx_time_s)``, called at ``rx_time_s``."""


class Medium:
    """Broadcast radio medium shared by ``N`` stations.

    Parameters
    ----------
    env : simpy.Environment
        Simulation environment (time in s).
    positions_m : callable () -> ndarray, shape (N, 2)
        Current station positions (m); called once per transmitted frame.
    path_loss, fading, reception
        Channel stages (:mod:`channel.protocols`); a version-1 reception plug-in is adapted
        (:func:`channel.reception.as_reception_model`).
    freq_hz : float
        Carrier frequency (Hz).
    tx_power_dbm : array_like, shape (N,)
        Default transmit power of each station (dBm), for frames that do not set their own.
    link_rngs : sequence of numpy.random.Generator, length N
        Fading stream of each sender; a frame from ``s`` draws one gain for every station
        ``0..N-1`` in index order (pre-drawn in blocks), so the gain of link ``s → r`` for the
        ``k``-th frame of ``s`` does not depend on who else is in range.
    decision_rngs : sequence of numpy.random.Generator, length N
        Bit-error stream of each sender, passed to ``reception.decide`` for its frames.
    cca_threshold_dbm : float
        Preamble detection: a frame at or above this (dBm) makes carrier sense busy and locks an
        idle receiver, whatever its data rate (default −85 dBm, 10 MHz).
    ed_threshold_dbm : float
        Energy-detection carrier-sense threshold on the total power present (dBm).
    cca_time_s, rx_tx_turnaround_s : float
        The collision window ``W = cca_time_s + rx_tx_turnaround_s + d / c``: a station whose
        access instant is less than ``W`` after another's transmission began transmits anyway.
    frame_capture_db : float, optional
        Frame capture (off by default): a receiver locked on a frame re-locks on a new one that
        arrives at least this much stronger (dB); the first is then lost there (``COL``).
    cutoff_dbm : float
        Stations whose mean received power (before fading) is below this (dBm) are neither
        receivers nor interferers of the frame. Default −110 dBm: 25 dB under the preamble
        detection threshold and 13 dB under the thermal noise floor.
    min_distance_m : float
        Distances are clamped to at least this (m) before path loss (co-located stations).
    subscribers : sequence of FrameSubscriber
        Told of every frame put on the air or dropped at a queue, and of its per-receiver
        outcomes when it ends (the frame log is one of them).
    on_deliver : callable, optional
        ``on_deliver(frame, receiver_index, rx_time_s)`` for each decoded frame, at its arrival.
    wants_deliveries : callable () -> bool, optional
        Asked at each frame's end: when it says False, no delivery event is scheduled (nobody
        consumes them; at a few hundred stations they are most of the kernel's events).
        Default: always when ``on_deliver`` is given.
    period_x_m : float, optional
        The world wraps around in x with this period (m; :class:`agents.periodic.PeriodicWorld`):
        distances are taken the short way round. None: a plane.
    cbr_window_s, cbr_threshold_dbm : float
        Channel busy ratio window (s) and threshold (dBm), ETSI TS 102 687: 0.1 s, −85 dBm.
    post_reception : callable, optional
        A post-reception loss stage (:data:`PostReception`, e.g. Gilbert–Elliott).
    """

    def __init__(
        self,
        env: simpy.Environment,
        positions_m: Callable[[], NDArray[np.float64]],
        path_loss: PathLossModel,
        fading: FadingModel | FadingRows,
        reception: object,
        freq_hz: float,
        tx_power_dbm: NDArray[np.float64] | Sequence[float],
        link_rngs: Sequence[np.random.Generator],
        decision_rngs: Sequence[np.random.Generator],
        *,
        cca_threshold_dbm: float = -85.0,
        ed_threshold_dbm: float = -65.0,
        cca_time_s: float = 8e-6,
        rx_tx_turnaround_s: float = 2e-6,
        frame_capture_db: float | None = None,
        cutoff_dbm: float = -110.0,
        min_distance_m: float = 1.0,
        subscribers: Sequence[FrameSubscriber] = (),
        on_deliver: DeliverCallback | None = None,
        wants_deliveries: Callable[[], bool] | None = None,
        period_x_m: float | None = None,
        post_reception: PostReception | None = None,
        cbr_window_s: float = CBR_WINDOW_S,
        cbr_threshold_dbm: float = CBR_THRESHOLD_DBM,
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
        for name, value in (
            ("cca_threshold_dbm", cca_threshold_dbm),
            ("ed_threshold_dbm", ed_threshold_dbm),
            ("cutoff_dbm", cutoff_dbm),
            ("cbr_threshold_dbm", cbr_threshold_dbm),
        ):
            if not math.isfinite(value):
                raise MediumConfigError(f"{name} must be a finite dBm value, got {value!r}")
        for name, value in (("cca_time_s", cca_time_s), ("rx_tx_turnaround_s", rx_tx_turnaround_s)):
            if not (0.0 <= value < 40e-6):
                raise MediumConfigError(
                    f"{name} must be in [0, 40 µs) (shorter than a preamble), got {value!r}"
                )
        if frame_capture_db is not None and not math.isfinite(frame_capture_db):
            raise MediumConfigError(
                f"frame_capture_db must be a finite dB value or None, got {frame_capture_db!r}"
            )
        self.env = env
        self.n_stations = n
        self.freq_hz = float(freq_hz)
        self.tx_power_dbm = power
        self.cca_threshold_dbm = float(cca_threshold_dbm)
        self.ed_threshold_dbm = float(ed_threshold_dbm)
        self.window_base_s = float(cca_time_s) + float(rx_tx_turnaround_s)
        """``cca_time_s + rx_tx_turnaround_s`` (s); the collision window adds d/c."""
        self.frame_capture_db = frame_capture_db
        self.cutoff_dbm = float(cutoff_dbm)
        self.min_distance_m = float(min_distance_m)
        self.subscribers = tuple(subscribers)
        self._out_of_range_wanted = any(sub.wants_out_of_range for sub in self.subscribers)
        self.on_deliver = on_deliver
        self._wants_deliveries = wants_deliveries
        self._post_reception = post_reception
        self._links = LinkTable(
            positions_m,
            path_loss,
            self.freq_hz,
            n,
            self.cutoff_dbm,
            self.min_distance_m,
            self.window_base_s,
            period_x_m,
        )
        self._fading = fading_rows(fading, link_rngs, n)
        self._reception = as_reception_model(reception)
        self._decision_rngs = list(decision_rngs)
        self.air = OnAirState(n, cca_threshold_dbm, ed_threshold_dbm, frame_capture_db)
        """What is on the air where (read-only for everybody but the medium)."""
        self.cbr = BusyRatioTracker(n, cbr_window_s)
        """Channel busy ratio per station and window."""
        self._cbr_mw = 10.0 ** (float(cbr_threshold_dbm) / 10.0)
        self._ed_implies_detection = ed_threshold_dbm >= cca_threshold_dbm
        self._cbr_is_detection = self._ed_implies_detection and (
            cbr_threshold_dbm == cca_threshold_dbm
        )
        """A frame alone on the air then makes CBR busy exactly where it makes CCA busy."""
        self.active = np.ones(n, dtype=bool)
        """Stations that may send, receive and interfere (:meth:`set_active`)."""
        self._contending = np.zeros(n, dtype=bool)
        self._n_contending = 0
        """Stations that want carrier-sense transitions: when none, none is reported."""
        self._listeners: list[MacListener | None] = [None] * n
        self._next_frame_id = 0
        self._airtime_cache: dict[tuple[int, float], float] = {}

    # --- station side -------------------------------------------------------------------------

    def attach(self, station: MacListener) -> None:
        """Register the MAC of station ``station.index`` for carrier-sense callbacks."""
        i = station.index
        if not 0 <= i < self.n_stations:
            raise MediumConfigError(f"station index must be in 0..{self.n_stations - 1}, got {i}")
        if self._listeners[i] is not None:
            raise MediumConfigError(f"station {i} is already attached to this medium")
        self._listeners[i] = station

    def set_active(self, active: NDArray[np.bool_] | Sequence[bool]) -> None:
        """Which stations take part from now on (shape (N,)): the others neither send, receive
        nor interfere. Frames already on the air end as they started."""
        mask = np.asarray(active, dtype=bool)
        if mask.shape != (self.n_stations,):
            raise MediumConfigError(
                f"active must be a boolean array of shape ({self.n_stations},), got {mask.shape}"
            )
        self.active = mask.copy()
        self._links.set_active(self.active)

    def new_frame(
        self,
        sender: int,
        size_bytes: int,
        rate_mbps: float,
        payload: object,
        tx_power_dbm: float | None = None,
    ) -> Frame:
        """Create a frame with the next id, created now (power: the sender's default if None)."""
        fid = self._next_frame_id
        self._next_frame_id = fid + 1
        power = float(self.tx_power_dbm[sender]) if tx_power_dbm is None else float(tx_power_dbm)
        if not math.isfinite(power):
            raise MediumConfigError(f"tx_power_dbm must be a finite dBm value, got {power!r}")
        return Frame(fid, sender, size_bytes, rate_mbps, payload, self.env.now, tx_power_dbm=power)

    def record_drop(self, frame: Frame) -> None:
        """Record a frame refused by its sender's full queue."""
        for subscriber in self.subscribers:
            subscriber.on_frame(frame, LossCause.QUEUE_FULL)

    def set_contending(self, index: int, contending: bool) -> None:
        """Whether station ``index`` wants carrier-sense transitions (it runs an access or a
        backoff)."""
        if bool(self._contending[index]) != contending:
            self._contending[index] = contending
            self._n_contending += 1 if contending else -1

    def is_busy(self, index: int) -> bool:
        """Carrier sense at station ``index`` now: transmitting, locked on a frame, or ED."""
        return bool(self.air.busy[index])

    def carrier_sense(self, index: int) -> CarrierSense:
        """Carrier sense of station ``index`` with its last busy and idle edges."""
        air = self.air
        return CarrierSense(
            bool(air.busy[index]),
            float(air.busy_edge_s[index]),
            float(air.busy_window_s[index]),
            float(air.idle_since_s[index]),
        )

    def power_present_dbm(self, index: int) -> float:
        """Total power of other stations' frames present at station ``index`` now (dBm)."""
        p = float(self.air.power_mw[index])
        return 10.0 * math.log10(p) if p > 0.0 else -math.inf

    def airtime_s(self, size_bytes: int, rate_mbps: float) -> float:
        """Airtime (s) of a frame, cached per (size, rate)."""
        key = (size_bytes, rate_mbps)
        t = self._airtime_cache.get(key)
        if t is None:
            t = airtime_s(size_bytes, rate_mbps)
            self._airtime_cache[key] = t
        return t

    def busy_time_s(self) -> FloatArray:
        """Carrier-sense busy time of every station so far (s), shape (N,)."""
        return self.air.busy_time_until(self.env.now)

    def rate_sensitivity_dbm(self, rate_mbps: float) -> float:
        """The reception model's sensitivity at ``rate_mbps`` (dBm)."""
        return float(self._reception.rate_sensitivity_dbm(rate_mbps))

    # --- transmission start -------------------------------------------------------------------

    def start_transmission(self, frame: Frame) -> None:
        """Put ``frame`` on the air now (called by its sender's MAC when it wins access)."""
        now = self.env.now
        s = frame.sender
        if self.air.transmitting[s]:
            raise MediumStateError(f"station {s} started a transmission while transmitting")
        if not self.active[s]:
            raise MediumStateError(f"station {s} is inactive and cannot transmit")
        airtime = self.airtime_s(frame.size_bytes, frame.rate_mbps)
        frame.tx_start_s = now
        frame.tx_end_s = now + airtime
        fid = frame.frame_id

        self._links.refresh()
        power = frame.tx_power_dbm
        links = self._links.links(s, float(self.tx_power_dbm[s]) if power is None else power)
        cand = links.receivers
        if self._out_of_range_wanted or (
            self._fading.whole_rows_cheaper and cand.shape[0] + 1 == self.n_stations
        ):
            # The out-of-range rows need every station's gain; and fading with memory computes a
            # whole row faster than one of every station but the sender. The whole row, indexed
            # (equal on the candidates: tests/cosim/net/test_candidate_rows.py).
            zeta, fade_db = self._fading.next_row(s)
            rx_dbm = links.mean_rx_dbm + fade_db[cand]
            rx_mw = links.mean_rx_mw * zeta[cand]
        else:
            zeta, fade_db = self._fading.next_row(s, cand)
            last = links.rx_cache
            if last is not None and last[0] is fade_db:
                # The same (frozen) row as this sender's last frame: the same powers.
                _, rx_dbm, rx_mw = last
            else:
                rx_dbm = links.mean_rx_dbm + fade_db
                rx_mw = links.mean_rx_mw * zeta
                if not fade_db.flags.writeable:
                    rx_dbm.flags.writeable = False
                    rx_mw.flags.writeable = False
                    links.rx_cache = (fade_db, rx_dbm, rx_mw)
        air = self.air
        empty = not air.frames
        turned_busy = air.begin(fid, s, cand, rx_dbm, rx_mw, links.window_s, now)
        cbr = self.cbr
        if empty:
            # Alone on an idle channel: the stations at or above the CBR threshold.
            busy_cbr = turned_busy if self._cbr_is_detection else cand[rx_mw >= self._cbr_mw]
            cbr.busy_alone(s, busy_cbr, now)
        else:
            cbr.materialize()
            on = cand[(air.power_mw[cand] >= self._cbr_mw) & ~cbr.busy[cand]]
            if on.shape[0]:
                cbr.turn_busy(on, now)
            if not cbr.busy[s]:
                cbr.turn_busy_one(s, now)

        for subscriber in self.subscribers:
            subscriber.on_frame(frame, LossCause.NONE)
        if self._n_contending and turned_busy.shape[0]:
            notify = turned_busy[self._contending[turned_busy]]
            if notify.shape[0]:
                listeners = self._listeners
                windows = air.busy_window_s[notify].tolist()
                for j, w in zip(notify.tolist(), windows, strict=True):
                    listener = listeners[j]
                    if listener is not None:
                        listener.on_medium_busy(now, w)

        end = self.env.timeout(airtime, value=(fid, frame, links, fade_db))
        end.callbacks.append(self._end_transmission)

    # --- transmission end ---------------------------------------------------------------------

    def _end_transmission(self, event: simpy.Event) -> None:
        now = self.env.now
        fid, frame, links, fade_db = cast(tuple[int, Frame, SenderLinks, FloatArray], event.value)
        air = self.air
        fr, turned_idle, _sender_idle = air.finish(fid, now)
        s = frame.sender
        cand = fr.receivers

        cbr = self.cbr
        if fr.alone:
            cbr.idle_alone(now)
        else:
            busy_cbr = cbr.busy[cand]
            if air.frames:
                busy_cbr &= air.power_mw[cand] < self._cbr_mw
                busy_cbr &= ~air.transmitting[cand]
            off = cand[busy_cbr]
            if off.shape[0]:
                cbr.turn_idle(off, now)
            if air.power_mw[s] < self._cbr_mw:
                cbr.turn_idle_one(s, now)

        outcome = self._reception.decide(
            fr.rx_power_dbm,
            fr.peak_interference_mw,
            frame.rate_mbps,
            frame.size_bytes,
            self._decision_rngs[s],
        )
        n = cand.shape[0]
        all_detected = (
            fr.turned_busy.shape[0] == n
            if fr.alone and self._ed_implies_detection
            else bool(np.count_nonzero(fr.detected) == n)
        )
        cause = combine_causes(outcome.cause, fr.status, fr.touched, fr.detected, all_detected)
        decoded = cause == 0
        if self._post_reception is not None:
            lost = self._post_reception(s, cand) & decoded
            if np.count_nonzero(lost):
                cause = np.array(cause, dtype=np.int8)
                cause[lost] = _PRO
                decoded = decoded & ~lost

        if self.subscribers:
            rx_time = now + links.delay_s
            rx_time[~decoded] = np.nan
            self._each_receptions(
                frame, cand, rx_time, cause, links.distance_m, fr.rx_power_dbm, outcome.sinr_db
            )
            out = links.out_of_range() if self._out_of_range_wanted else _NONE
            if out.shape[0]:
                m = out.shape[0]
                nan = np.full(m, np.nan)
                sen = np.full(m, SEN, dtype=np.int8)
                out_dbm = links.all_mean_rx_dbm[out] + fade_db[out]
                self._each_receptions(frame, out, nan, sen, links.all_distance_m[out], out_dbm, nan)

        wanted = self._wants_deliveries
        if (
            self.on_deliver is not None
            and (wanted is None or wanted())
            and np.count_nonzero(decoded)
        ):
            self._schedule_deliveries(frame, cand[decoded], links.delay_s[decoded])

        listener = self._listeners[s]
        if listener is not None:
            listener.on_tx_end(now)
        if self._n_contending and turned_idle.shape[0]:
            notify = turned_idle[self._contending[turned_idle]]
            listeners = self._listeners
            for j in notify.tolist():
                other = listeners[j]
                if other is not None:
                    other.on_medium_idle(now)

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
