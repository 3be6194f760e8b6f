"""An 802.11p EDCA station sending broadcast frames: queue, AIFS, backoff, post-tx backoff.

The station is an event-driven state machine (no SimPy process): it schedules one timeout each
time a countdown starts and ignores timeouts that a later freeze made stale.

States: ``IDLE`` (nothing to send), ``FROZEN`` (a frame waits for the medium to turn idle, its
backoff counter frozen), ``COUNTDOWN`` (the medium is idle: AIFS then the remaining backoff
slots are running towards the access instant), ``TX`` (on the air).
"""

from __future__ import annotations

import enum
import math
from collections import deque

import numpy as np
import simpy

from cosim.net.edca import access_category as lookup_access_category
from cosim.net.frames import Frame, StationCounters
from cosim.net.medium import Medium
from cosim.net.phy import SLOT_S

SAME_SLOT_S: float = 1e-9
"""A busy edge this close (s) to a station's access instant is not sensed in time: it transmits."""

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
        Data rate of this station's frames (Mbps).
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
            Data rate of this frame (Mbps); default the station's.
        tx_power_dbm : float, optional
            Transmit power of this frame (dBm); default the station's.

        Returns
        -------
        Frame or None
            The queued frame, or ``None`` if the queue was full (counted, logged ``QUEUE_FULL``).

        Raises
        ------
        ValueError
            If ``size_bytes`` is not a whole number of bytes ≥ 1.
        """
        whole = isinstance(size_bytes, int | np.integer) and not isinstance(size_bytes, bool)
        if not (whole and size_bytes >= 1):
            raise ValueError(f"size_bytes must be an integer >= 1 byte, got {size_bytes!r}")
        rate = self.rate_mbps if rate_mbps is None else rate_mbps
        frame = self.medium.new_frame(self.index, size_bytes, rate, payload, tx_power_dbm)
        if len(self._queue) >= self.queue_limit:
            self.counters.dropped += 1
            self.medium.record_drop(frame)
            return None
        self._queue.append(frame)
        self.counters.queued += 1
        if self._state is MacState.IDLE:
            self._begin_access()
        return frame

    # --- access procedure ---------------------------------------------------------------------

    def _begin_access(self) -> None:
        self.medium.set_contending(self.index, True)
        if self.medium.is_busy(self.index):
            self._draw_backoff()
            self._state = MacState.FROZEN
        else:
            self._immediate = True
            self._remaining = 0
            self._start_countdown(self.env.now)

    def _draw_backoff(self) -> None:
        b = int(self.rng.integers(0, self._cw + 1))
        self._queue[0].backoff_slots = b
        self._remaining = b
        self._immediate = False

    def _start_countdown(self, now_s: float) -> None:
        self._state = MacState.COUNTDOWN
        self._countdown_start_s = now_s
        delay = self._aifs_s + self._remaining * SLOT_S
        self._access_s = now_s + delay
        self._generation += 1
        timer = self.env.timeout(delay, value=self._generation)
        timer.callbacks.append(self._on_timer)

    def _on_timer(self, event: simpy.Event) -> None:
        if event.value != self._generation or self._state is not MacState.COUNTDOWN:
            return
        frame = self._queue.popleft()
        self._state = MacState.TX
        self.medium.set_contending(self.index, False)
        self.counters.transmitted += 1
        self.medium.start_transmission(frame)

    # --- medium callbacks ---------------------------------------------------------------------

    def on_medium_busy(self, now_s: float) -> None:
        """Freeze the countdown (or leave immediate access for a backoff)."""
        if self._state is not MacState.COUNTDOWN:
            return
        if self._access_s - now_s <= SAME_SLOT_S:
            return
        if self._immediate:
            self._draw_backoff()
        else:
            counted_from = self._countdown_start_s + self._aifs_s
            if now_s > counted_from:
                elapsed = math.floor((now_s - counted_from) / SLOT_S + _SLOT_ROUNDING)
                self._remaining = max(0, self._remaining - elapsed)
        self._generation += 1
        self._state = MacState.FROZEN

    def on_medium_idle(self, now_s: float) -> None:
        """Resume: AIFS, then the remaining backoff slots."""
        if self._state is MacState.FROZEN:
            self._start_countdown(now_s)

    def on_tx_end(self, now_s: float) -> None:
        """Own transmission over: post-transmission backoff if more frames wait."""
        self._state = MacState.IDLE
        if not self._queue:
            return
        self.medium.set_contending(self.index, True)
        self._draw_backoff()
        if self.medium.is_busy(self.index):
            self._state = MacState.FROZEN
        else:
            self._start_countdown(now_s)
