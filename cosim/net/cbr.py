"""Channel busy ratio as ETSI TS 102 687 defines it, per station and 100 ms window.

A station's channel is *busy* (for CBR) while the total received power of the frames on the air
there is ≥ ``threshold_dbm`` (−85 dBm) or while it transmits itself (its own transmissions are
counted as busy: the radio cannot measure the channel then, and ETSI's CBR is the fraction of
time the channel is in use as seen by that station). CBR of window ``k`` is the busy time in
``[k·T, (k+1)·T)`` divided by ``T`` (``T`` = 100 ms).

The tracker is updated only at busy/idle transitions, with index arrays, so its cost per frame
is a few NumPy calls on the frame's receivers; busy intervals are added to a (stations × windows)
matrix that grows by doubling.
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
        self.since_s = np.zeros(n)
        self._acc = np.zeros((n, 64))

    def turn_busy(self, stations: IntArray, now_s: float) -> None:
        """Mark ``stations`` (currently idle) busy from ``now_s``."""
        self.busy[stations] = True
        self.since_s[stations] = now_s

    def turn_idle(self, stations: IntArray, now_s: float) -> None:
        """Mark ``stations`` (currently busy) idle from ``now_s``, adding their busy interval."""
        self.busy[stations] = False
        self._add(stations, self.since_s[stations], now_s)

    def _add(self, stations: IntArray, start_s: FloatArray, end_s: float) -> None:
        w = self.window_s
        k_end = int(end_s // w)
        if k_end >= self._acc.shape[1]:
            grown = np.zeros((self.n, max(k_end + 1, 2 * self._acc.shape[1])))
            grown[:, : self._acc.shape[1]] = self._acc
            self._acc = grown
        k_start = (start_s // w).astype(np.intp)
        same = k_start == k_end
        self._acc[stations[same], k_end] += end_s - start_s[same]
        if not np.all(same):
            for i, a, k in zip(
                stations[~same].tolist(),
                start_s[~same].tolist(),
                k_start[~same].tolist(),
                strict=True,
            ):
                self._acc[i, k] += (k + 1) * w - a
                self._acc[i, k + 1 : k_end] += w
                self._acc[i, k_end] += end_s - k_end * w

    def ratios(self, end_s: float) -> FloatArray:
        """CBR of every complete window up to ``end_s``: shape (n, K), ``K = floor(end_s / T)``.

        Busy intervals still open at ``end_s`` are counted up to it (the state is not changed).
        """
        k = math.floor(end_s / self.window_s + 1e-9)
        open_ = np.flatnonzero(self.busy)
        saved = self._acc
        self._acc = saved.copy()
        try:
            if open_.shape[0]:
                self._add(open_, self.since_s[open_], end_s)
            acc = self._acc
        finally:
            self._acc = saved
        if acc.shape[1] < k:
            acc = np.pad(acc, ((0, 0), (0, k - acc.shape[1])))
        return np.clip(acc[:, :k] / self.window_s, 0.0, 1.0)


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
