"""An 802.11p EDCA station sending broadcast frames: queue, AIFS, backoff, post-backoff.

The station is an event-driven state machine (no SimPy process): it schedules one timeout each
time a countdown starts and ignores timeouts that a later freeze made stale.

States: ``IDLE`` (no frame and no backoff pending), ``FROZEN`` (a frame or a post-transmission
backoff waits for the medium to turn idle, its counter frozen), ``COUNTDOWN`` (the medium is
idle: AIFS then the remaining backoff slots are running towards the access instant), ``TX``.

Rules (IEEE 802.11-2016; each is in ``docs/mac-phy.md`` with the clause):

- immediate access: a frame arriving at an idle station whose medium has been idle for ≥ AIFS
  is sent at once; idle for less, it is sent when the medium has been idle for AIFS;
- a medium busy on arrival, or turning busy before that instant: a backoff is drawn;
- the counter runs only in idle slots after a full AIFS, frozen while busy; a busy edge at ``t``
  is perceived at ``t + W`` (collision window: CCA time, RX/TX turnaround, d/c), so a station
  whose access instant lies less than ``W`` after it transmits anyway;
- post-transmission backoff after every own transmission, even with an empty queue.
"""

from __future__ import annotations

import enum
import math
from collections import deque

import numpy as np
import simpy

from cosim.net.edca import access_category as lookup_access_category
from cosim.net.frames import Frame, StationCounters
from cosim.net.medium import Medium, MediumStateError
from cosim.net.phy import SLOT_S

SAME_INSTANT_S: float = 1e-9
"""Float tolerance (s) added to the collision window, so equal access instants always collide."""

_SLOT_ROUNDING = 1e-6
"""Relative tolerance on whole slots elapsed, so float error never loses a slot boundary."""


class MacState(enum.IntEnum):
    """State of a station's channel access."""

    IDLE = 0
    FROZEN = 1
    COUNTDOWN = 2
    TX = 3


class Station:
    """The EDCA MAC of one vehicle, for broadcast frames (no ACK, no retry, CW = CWmin).

    Parameters
    ----------
    env : simpy.Environment
        Simulation environment (time in s).
    medium : Medium
        The shared medium; the station attaches itself under ``index``.
    index : int
        Station index in ``0 .. medium.n_stations - 1``.
    access_category : str
        ``"AC_BK"``, ``"AC_BE"``, ``"AC_VI"`` or ``"AC_VO"``; sets AIFSN and CW.
    rate_mbps : float
        Default data rate of this station's frames (Mbps).
    rng : numpy.random.Generator
        Stream of backoff draws.
    queue_limit : int
        Frames the queue holds, the one contending included (the one on the air excluded).
    """

    def __init__(
        self,
        env: simpy.Environment,
        medium: Medium,
        index: int,
        access_category: str = "AC_BE",
        rate_mbps: float = 18.0,
        *,
        rng: np.random.Generator,
        queue_limit: int = 16,
    ) -> None:
        if queue_limit < 1:
            raise ValueError(f"queue_limit must be >= 1 frame, got {queue_limit!r}")
        ac = lookup_access_category(access_category)
        medium.airtime_s(1, rate_mbps)  # raises now for a rate 802.11p does not have
        self.env = env
        self.medium = medium
        self.index = int(index)
        self.access_category = ac
        self.rate_mbps = float(rate_mbps)
        self.rng = rng
        self.queue_limit = int(queue_limit)
        self.counters = StationCounters()
        self._aifs_s = ac.aifs_s
        self._cw = ac.cw_min
        self._queue: deque[Frame] = deque()
        self._state = MacState.IDLE
        self._remaining = 0
        self._immediate = False
        self._countdown_start_s = 0.0
        self._access_s = math.inf
        self._generation = 0
        self._pending_draw = -1
        """The backoff drawn last (a frame arriving during a post-tx backoff waits for it)."""
        medium.attach(self)

    @property
    def state(self) -> MacState:
        """Current access state."""
        return self._state

    @property
    def queue_length(self) -> int:
        """Frames waiting (the one contending included)."""
        return len(self._queue)

    @property
    def backoff_remaining_slots(self) -> int:
        """Backoff slots still to count (as of the last freeze or countdown start)."""
        return self._remaining

    def rekey(self, rng: np.random.Generator) -> None:
        """Draw backoffs from ``rng`` from now on (a new vehicle took this station's slot)."""
        self.rng = rng

    def send(
        self,
        size_bytes: int,
        payload: object = None,
        *,
        rate_mbps: float | None = None,
        tx_power_dbm: float | None = None,
    ) -> Frame | None:
        """Hand a broadcast frame to the MAC now.

        Parameters
        ----------
        size_bytes : int
            PSDU length on air (bytes).
        payload : object
            Opaque content, delivered with the frame.
        rate_mbps : float, optional
            Data rate of this frame (Mbps); the station's rate if None.
        tx_power_dbm : float, optional
            Transmit power of this frame (dBm); the station's power if None.

        Returns
        -------
        Frame or None
            The queued frame, or ``None`` if the queue was full (counted, logged ``QUEUE_FULL``).

        Raises
        ------
        ValueError
            If ``size_bytes`` is not a whole number of bytes ≥ 1, or the rate is not 802.11p's.
        MediumStateError
            If the station is inactive (:meth:`Medium.set_active`).
        """
        whole = isinstance(size_bytes, int | np.integer) and not isinstance(size_bytes, bool)
        if not (whole and size_bytes >= 1):
            raise ValueError(f"size_bytes must be an integer >= 1 byte, got {size_bytes!r}")
        if not self.medium.active[self.index]:
            raise MediumStateError(f"station {self.index} is inactive and cannot send")
        rate = self.rate_mbps if rate_mbps is None else float(rate_mbps)
        if rate_mbps is not None:
            self.medium.airtime_s(1, rate)  # raises for a rate 802.11p does not have
        frame = self.medium.new_frame(self.index, size_bytes, rate, payload, tx_power_dbm)
        if len(self._queue) >= self.queue_limit:
            self.counters.dropped += 1
            self.medium.record_drop(frame)
            return None
        self._queue.append(frame)
        self.counters.queued += 1
        if self._state is MacState.IDLE:
            self._begin_access()
        elif len(self._queue) == 1 and self._state is not MacState.TX:
            frame.backoff_slots = self._pending_draw  # it waits for the post-tx backoff
        return frame

    # --- access procedure ---------------------------------------------------------------------

    def _begin_access(self) -> None:
        now = self.env.now
        self.medium.set_contending(self.index, True)
        sense = self.medium.carrier_sense(self.index)
        if sense.busy and now - sense.edge_s >= sense.window_s:
            self._draw_backoff()
            self._state = MacState.FROZEN
            return
        self._immediate = True
        self._remaining = 0
        start = sense.idle_since_s if sense.idle_since_s > -math.inf else now - self._aifs_s
        if now - start >= self._aifs_s:
            self._transmit()  # immediate access (an unseen busy edge makes it a collision)
            return
        self._start_countdown(start)
        if sense.busy:  # a busy edge this station has not perceived yet
            self.on_medium_busy(sense.edge_s, sense.window_s)

    def _draw_backoff(self) -> None:
        b = int(self.rng.integers(0, self._cw + 1))
        if self._queue:
            self._queue[0].backoff_slots = b
        self._pending_draw = b
        self._remaining = b
        self._immediate = False

    def _start_countdown(self, from_s: float) -> None:
        """Count AIFS and the remaining slots from the idle edge ``from_s``."""
        self._state = MacState.COUNTDOWN
        self._countdown_start_s = from_s
        self._access_s = from_s + self._aifs_s + self._remaining * SLOT_S
        self._generation += 1
        timer = self.env.timeout(max(0.0, self._access_s - self.env.now), value=self._generation)
        timer.callbacks.append(self._on_timer)

    def _on_timer(self, event: simpy.Event) -> None:
        if event.value != self._generation or self._state is not MacState.COUNTDOWN:
            return
        self._remaining = 0
        if not self._queue:
            self._state = MacState.IDLE  # post-transmission backoff over, nothing to send
            self.medium.set_contending(self.index, False)
            return
        if not self.medium.active[self.index]:
            self._queue.clear()  # the vehicle has left: its pending frames are never sent
            self._state = MacState.IDLE
            self.medium.set_contending(self.index, False)
            return
        self._transmit()

    def _transmit(self) -> None:
        frame = self._queue.popleft()
        self._state = MacState.TX
        self._generation += 1
        self.medium.set_contending(self.index, False)
        self.counters.transmitted += 1
        self.medium.start_transmission(frame)

    # --- medium callbacks ---------------------------------------------------------------------

    def on_medium_busy(self, now_s: float, window_s: float = 0.0) -> None:
        """A busy edge at ``now_s``, perceived ``window_s`` later: freeze the countdown (or
        leave immediate access for a backoff) unless the access instant comes first."""
        if self._state is not MacState.COUNTDOWN:
            return
        if self._access_s - now_s < window_s + SAME_INSTANT_S:
            return  # decided before the edge could be sensed: it transmits (and collides)
        if self._immediate:
            self._draw_backoff()
        else:
            counted_from = self._countdown_start_s + self._aifs_s
            perceived = now_s + window_s
            if perceived > counted_from:
                elapsed = math.floor((perceived - counted_from) / SLOT_S + _SLOT_ROUNDING)
                self._remaining = max(0, self._remaining - elapsed)
        self._generation += 1
        self._state = MacState.FROZEN

    def on_medium_idle(self, now_s: float) -> None:
        """Resume: AIFS, then the remaining backoff slots."""
        if self._state is MacState.FROZEN:
            self._start_countdown(now_s)

    def on_tx_end(self, now_s: float) -> None:
        """Own transmission over: post-transmission backoff, whether or not frames wait."""
        self.medium.set_contending(self.index, True)
        self._draw_backoff()
        sense = self.medium.carrier_sense(self.index)
        if sense.busy:
            self._state = MacState.FROZEN
        else:
            self._start_countdown(now_s)
