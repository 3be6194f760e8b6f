"""Channel busy ratio as ETSI TS 102 687 defines it, per station and 100 ms window.

A station's channel is *busy* (for CBR) while the total received power of the frames on the air
there is ≥ ``threshold_dbm`` (−85 dBm) or while it transmits itself (its own transmissions are
counted as busy: the radio cannot measure the channel then, and ETSI's CBR is the fraction of
time the channel is in use as seen by that station). CBR of window ``k`` is the busy time in
``[k·T, (k+1)·T)`` divided by ``T`` (``T`` = 100 ms).

The tracker is updated only at busy/idle transitions, with index arrays; busy intervals are
added to a (stations × windows) matrix that grows by doubling. A frame alone on the air (the
common case) costs one array operation at its end: the medium hands over the stations it made
busy at its start (:meth:`BusyRatioTracker.busy_alone`) and they all turn idle at its end
(:meth:`BusyRatioTracker.idle_alone`); the per-station state is written only when a second
frame overlaps it (:meth:`BusyRatioTracker.materialize`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

CBR_WINDOW_S: float = 0.1
"""ETSI TS 102 687 CBR measurement window (s)."""

CBR_THRESHOLD_DBM: float = -85.0
"""ETSI TS 102 687 busy threshold on the received signal strength (dBm)."""


class BusyRatioTracker:
    """Busy time of ``n`` stations per window, fed with transitions.

    Parameters
    ----------
    n : int
        Number of stations.
    window_s : float
        Window length ``T`` (s).
    """

    def __init__(self, n: int, window_s: float = CBR_WINDOW_S) -> None:
        if not window_s > 0.0:
            raise ValueError(f"window_s must be > 0 s, got {window_s!r}")
        self.n = n
        self.window_s = float(window_s)
        self.busy = np.zeros(n, dtype=bool)
        """Busy stations (valid once :meth:`materialize` has run)."""
        self.since_s = np.zeros(n)
        self._acc = np.zeros((64, n))
        """Busy time (s) per window (rows) and station (columns): a row is contiguous."""
        self._alone: tuple[int, IntArray, float] | None = None

    def busy_alone(self, sender: int, stations: IntArray, now_s: float) -> None:
        """A frame starts on an idle channel: ``sender`` and ``stations`` are busy from now."""
        self._alone = (sender, stations, now_s)

    def idle_alone(self, now_s: float) -> None:
        """That frame ends with nothing else having started: they all turn idle now."""
        alone = self._alone
        if alone is None:
            raise RuntimeError("idle_alone() without busy_alone()")
        sender, stations, start_s = alone
        self._alone = None
        w = self.window_s
        k = int(now_s // w)
        if int(start_s // w) == k and k < self._acc.shape[0]:
            row = self._acc[k]
            row[stations] += now_s - start_s
            row[sender] += now_s - start_s
        else:
            self._add_same(np.append(stations, sender), start_s, now_s)

    def materialize(self) -> None:
        """Write a pending :meth:`busy_alone` into the per-station state."""
        alone = self._alone
        if alone is not None:
            sender, stations, start_s = alone
            self._alone = None
            self.busy[stations] = True
            self.since_s[stations] = start_s
            self.busy[sender] = True
            self.since_s[sender] = start_s

    def turn_busy(self, stations: IntArray, now_s: float) -> None:
        """Mark ``stations`` (currently idle) busy from ``now_s``."""
        self.materialize()
        self.busy[stations] = True
        self.since_s[stations] = now_s

    def turn_busy_one(self, station: int, now_s: float) -> None:
        """:meth:`turn_busy` of one station (a frame's sender: no index array to build)."""
        self.materialize()
        self.busy[station] = True
        self.since_s[station] = now_s

    def turn_idle(self, stations: IntArray, now_s: float) -> None:
        """Mark ``stations`` (currently busy) idle from ``now_s``, adding their busy interval."""
        self.materialize()
        self.busy[stations] = False
        self._add(stations, self.since_s[stations], now_s)

    def turn_idle_one(self, station: int, now_s: float) -> None:
        """:meth:`turn_idle` of one station, with the same arithmetic per window."""
        self.materialize()
        self.busy[station] = False
        w = self.window_s
        start_s = float(self.since_s[station])
        k_end = int(now_s // w)
        self._grow(k_end)
        k = int(start_s // w)
        if k == k_end:
            self._acc[k_end, station] += now_s - start_s
        else:
            self._acc[k, station] += (k + 1) * w - start_s
            self._acc[k + 1 : k_end, station] += w
            self._acc[k_end, station] += now_s - k_end * w

    def _grow(self, k_end: int) -> None:
        if k_end >= self._acc.shape[0]:
            grown = np.zeros((max(k_end + 1, 2 * self._acc.shape[0]), self.n))
            grown[: self._acc.shape[0]] = self._acc
            self._acc = grown

    def _add_same(self, stations: IntArray, start_s: float, end_s: float) -> None:
        """Add ``[start_s, end_s)`` to every station of ``stations``."""
        w = self.window_s
        k_start, k_end = int(start_s // w), int(end_s // w)
        self._grow(k_end)
        if k_start == k_end:
            self._acc[k_end][stations] += end_s - start_s
        else:
            self._add(stations, np.full(stations.shape[0], start_s), end_s)

    def _add(self, stations: IntArray, start_s: FloatArray, end_s: float) -> None:
        w = self.window_s
        k_end = int(end_s // w)
        self._grow(k_end)
        if stations.shape[0] == 0:
            return
        # The usual case: all within the end's window.
        if int(np.minimum.reduce(start_s) // w) == k_end:
            self._acc[k_end][stations] += end_s - start_s
            return
        k_start = (start_s // w).astype(np.intp)
        same = k_start == k_end
        self._acc[k_end][stations[same]] += end_s - start_s[same]
        if not same.all():
            for i, a, k in zip(
                stations[~same].tolist(),
                start_s[~same].tolist(),
                k_start[~same].tolist(),
                strict=True,
            ):
                self._acc[k, i] += (k + 1) * w - a
                self._acc[k + 1 : k_end, i] += w
                self._acc[k_end, i] += end_s - k_end * w

    def ratios(self, end_s: float) -> FloatArray:
        """CBR of every complete window up to ``end_s``: shape (n, K), ``K = floor(end_s / T)``.

        Busy intervals still open at ``end_s`` are counted up to it (the state is not changed).
        """
        k = math.floor(end_s / self.window_s + 1e-9)
        saved, saved_alone = self._acc, self._alone
        self._acc = saved.copy()
        try:
            if saved_alone is not None:
                sender, stations, start_s = saved_alone
                self._add_same(np.append(stations, sender), start_s, end_s)
            open_ = np.flatnonzero(self.busy)
            if open_.shape[0]:
                self._add(open_, self.since_s[open_], end_s)
            acc = self._acc
        finally:
            self._acc = saved
        if acc.shape[0] < k:
            acc = np.pad(acc, ((0, k - acc.shape[0]), (0, 0)))
        return np.clip(acc[:k].T / self.window_s, 0.0, 1.0)


def cbr_summary(
    ratios: FloatArray, names: tuple[str, ...] | list[str], window_s: float = CBR_WINDOW_S
) -> dict[str, Any]:
    """``summary.json`` entry: per station mean and percentiles of CBR, and over all stations.

    Parameters
    ----------
    ratios : ndarray, shape (n, K)
        CBR per station and window (:meth:`BusyRatioTracker.ratios`).
    names : sequence of str, length n
        Station names.
    """

    def stats(x: FloatArray) -> dict[str, float] | None:
        if x.size == 0:
            return None
        return {
            "mean": float(np.mean(x)),
            "p50": float(np.percentile(x, 50)),
            "p90": float(np.percentile(x, 90)),
            "p99": float(np.percentile(x, 99)),
            "max": float(np.max(x)),
        }

    return {
        "window_s": window_s,
        "threshold_dbm": CBR_THRESHOLD_DBM,
        "windows": int(ratios.shape[1]) if ratios.ndim == 2 else 0,
        "all_stations": stats(ratios.ravel()),
        "per_station": {name: stats(ratios[i]) for i, name in enumerate(names)},
    }


def cbr_columns(ratios: FloatArray, window_s: float = CBR_WINDOW_S) -> dict[str, NDArray[Any]]:
    """The CBR time series as columns (one row per station and window, window-major).

    Returns ``station`` (index), ``window_start_s`` (s) and ``cbr`` (0..1), shape (n·K,) each.
    """
    n, k = ratios.shape
    return {
        "window_start_s": np.repeat(np.arange(k) * window_s, n),
        "station": np.tile(np.arange(n), k),
        "cbr": ratios.T.ravel(),
    }
