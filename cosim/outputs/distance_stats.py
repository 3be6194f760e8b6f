"""PDR and loss causes per distance bin, with binomial intervals, for ``distance_bins.csv``."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cosim.outputs.aggregates import RunAggregates

Z_95 = 1.959963984540054
"""Two-sided 95 % standard normal quantile (``scipy.stats.norm.ppf(0.975)``)."""


def wilson_interval(
    successes: NDArray[np.int64], trials: NDArray[np.int64], z: float = Z_95
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Wilson score interval of a binomial proportion, within [0, 1]; NaN where trials = 0.

    Parameters
    ----------
    successes, trials : ndarray of int, shape (B,)
        Received rows and rows per bin.
    z : float
        Normal quantile of the confidence level (default 95 %).
    """
    n = np.asarray(trials, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.asarray(successes, dtype=float) / n
        denom = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denom
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom
        # the interval holds p exactly; rounding at p = 0 or 1 must not push it out
        lo = np.clip(np.minimum(centre - half, p), 0.0, 1.0)
        hi = np.clip(np.maximum(centre + half, p), 0.0, 1.0)
    return lo, hi


def distance_table(aggregates: RunAggregates) -> dict[str, NDArray[Any]]:
    """The bins that had rows: counters, PDR and its 95 % Wilson interval.

    The interval treats the rows of a bin as independent trials. They are not quite (a link's
    fading is correlated in time, a collision hits every receiver of a frame), so it understates
    the uncertainty of a bin dominated by few links.

    Returns
    -------
    dict of str to ndarray, each shape (bins with rows,)
        ``distance_lo_m``, ``distance_hi_m``, ``distance_mean_m``, ``rows``, ``received``,
        ``pdr``, ``pdr_lo``, ``pdr_hi``, then ``lost_<cause>`` per loss cause.
    """
    table = aggregates.distance_table()
    keep = table["rows"] > 0
    table = {name: values[keep] for name, values in table.items()}
    lo, hi = wilson_interval(table["received"], table["rows"])
    out: dict[str, NDArray[Any]] = {}
    for name, values in table.items():
        out[name] = values
        if name == "received":
            with np.errstate(invalid="ignore", divide="ignore"):
                out["pdr"] = values / table["rows"]
            out["pdr_lo"] = lo
            out["pdr_hi"] = hi
    return out
