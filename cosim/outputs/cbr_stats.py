"""Channel busy ratio per station: the series the medium measures, summarised for ``cbr.csv``.

The medium's tracker (``Simulation.medium.cbr``, a ``cosim.net.cbr.BusyRatioTracker``: ETSI TS
102 687 CBR per station and 100 ms window) is the one source of the series;
:func:`channel_busy_ratios` is the one place that reads it. A run without it (the ideal link, or
a medium that does not track CBR) has no ``cbr.csv`` and no CBR figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

CBR_PERCENTILES = (50.0, 90.0, 99.0)


def channel_busy_ratios(sim: Any) -> NDArray[np.float64] | None:
    """CBR per station and complete window, shape (stations, windows), or None if not tracked.

    Parameters
    ----------
    sim : Simulation
        A finished simulation; its medium's ``cbr`` tracker gives ``ratios(end_s)``.
    """
    tracker = getattr(getattr(sim, "medium", None), "cbr", None)
    if tracker is None or not hasattr(tracker, "ratios"):
        return None
    ratios = np.asarray(tracker.ratios(float(sim.env.now)), dtype=np.float64)
    if ratios.ndim != 2:
        raise ValueError(f"the CBR tracker returned shape {ratios.shape}: expected (stations, K)")
    return ratios


def cbr_table(ratios: NDArray[np.float64], names: Sequence[str]) -> dict[str, NDArray[Any]]:
    """Per station: windows, mean, 50th/90th/99th percentile and maximum of its CBR series.

    Parameters
    ----------
    ratios : ndarray, shape (stations, windows)
        CBR in [0, 1] per station and window.
    names : sequence of str, length stations
        Station names.

    Returns
    -------
    dict of str to ndarray, each shape (stations,)
        Statistics are NaN for a run shorter than one window.
    """
    n, k = ratios.shape
    table: dict[str, NDArray[Any]] = {
        "station": np.arange(n),
        "name": np.asarray(list(names), dtype=object),
        "windows": np.full(n, k, dtype=np.int64),
    }
    if k == 0:
        nan = np.full(n, np.nan)
        table.update({"mean": nan, **{f"p{q:g}": nan for q in CBR_PERCENTILES}, "max": nan})
        return table
    table["mean"] = ratios.mean(axis=1)
    for q, values in zip(
        CBR_PERCENTILES, np.percentile(ratios, CBR_PERCENTILES, axis=1), strict=True
    ):
        table[f"p{q:g}"] = values
    table["max"] = ratios.max(axis=1)
    return table
