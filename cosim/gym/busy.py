"""What the gym measures on the air for its agents: airtime sent, channel busy ratio, links.

:class:`AirMeter` is a frame subscriber of the run (:class:`cosim.net.frames.FrameSubscriber`).
For the first ``watched`` stations (the awareness members) it keeps

- the airtime each put on the air (s, cumulative) — the reward's cost;
- the busy intervals each saw: its own transmissions and every frame it received at
  ≥ ``threshold_dbm`` (−85 dBm, ETSI TS 102 687), so that :meth:`AirMeter.cbr` is the busy share
  of the last ``window_s`` (100 ms). A frame is known here at its end (the medium reports
  receptions at tx end), so a frame still on the air counts once it ends; frames that are each
  below the threshold but together above it are not counted. Used only on an ideal link, which
  has no medium; on the EDCA medium the gym reads the medium's own tracker (:mod:`cosim.net.cbr`);
- the outcome of each frame between watched stations since the last :meth:`take_links`, for
  rendering.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from channel.protocols import LossCause
from cosim.net.frames import Frame, IndexArray
from cosim.net.phy import airtime_s

CBR_THRESHOLD_DBM = -85.0
"""ETSI TS 102 687 busy threshold on the received signal strength (dBm)."""
CBR_WINDOW_S = 0.1
"""ETSI TS 102 687 CBR window (s)."""


class AirMeter:
    """Airtime, CBR and link outcomes of the watched stations.

    Parameters
    ----------
    watched : int
        Stations ``0 .. watched − 1`` are measured.
    threshold_dbm : float
        Received power at or above which a frame makes the channel busy (dBm).
    window_s : float
        CBR window (s).
    """

    wants_out_of_range = False

    def __init__(
        self,
        watched: int,
        threshold_dbm: float = CBR_THRESHOLD_DBM,
        window_s: float = CBR_WINDOW_S,
    ) -> None:
        self.watched = watched
        self.threshold_dbm = threshold_dbm
        self.window_s = window_s
        self.airtime_s = np.zeros(watched)
        self.frames_sent = np.zeros(watched, dtype=np.int64)
        self._busy: list[deque[tuple[float, float]]] = [deque() for _ in range(watched)]
        self._links: list[tuple[int, int, bool]] = []

    def on_frame(self, frame: Frame, cause: LossCause) -> None:
        """Count a watched station's frame going on the air."""
        if cause != LossCause.NONE or frame.sender >= self.watched:
            return
        start = frame.tx_start_s
        end = frame.tx_end_s
        if not np.isfinite(end):
            end = start + airtime_s(frame.size_bytes, frame.rate_mbps)
        self.airtime_s[frame.sender] += end - start
        self.frames_sent[frame.sender] += 1
        self._busy[frame.sender].append((start, end))

    def on_receptions(
        self,
        frame: Frame,
        receiver: IndexArray,
        rx_time_s: NDArray[np.float64],
        cause: NDArray[np.int8],
        distance_m: NDArray[np.float64],
        rx_power_dbm: NDArray[np.float64],
        sinr_db: NDArray[np.float64],
    ) -> None:
        """Busy intervals at watched receivers; outcomes of frames between watched stations."""
        mine = receiver < self.watched
        if not mine.any():
            return
        interval = (frame.tx_start_s, frame.tx_end_s)
        for r in receiver[mine & (rx_power_dbm >= self.threshold_dbm)].tolist():
            self._busy[r].append(interval)
        if frame.sender < self.watched:
            for r, c in zip(receiver[mine].tolist(), cause[mine].tolist(), strict=True):
                self._links.append((frame.sender, r, c == LossCause.NONE))

    def cbr(self, station: int, now_s: float) -> float:
        """Busy share of ``[now_s − window_s, now_s]`` at ``station`` (0 … 1)."""
        start = now_s - self.window_s
        intervals = self._busy[station]
        while intervals and intervals[0][1] <= start:
            intervals.popleft()
        busy = 0.0
        reach = start
        for a, b in sorted(intervals):
            a = max(a, reach)
            b = min(b, now_s)
            if b > a:
                busy += b - a
                reach = b
        return min(1.0, busy / self.window_s)

    def take_links(self) -> list[tuple[int, int, bool]]:
        """``(sender, receiver, delivered)`` of frames ended since the last call."""
        links, self._links = self._links, []
        return links
