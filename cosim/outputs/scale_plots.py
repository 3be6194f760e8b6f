"""Figures computed from the run's aggregates, so their cost does not grow with frames.

- ``pdr_distance.png``: packet delivery ratio per distance bin, at the mean distance of the bin's
  rows, with its 95 % Wilson interval;
- ``loss_causes.png``: per distance bin, the share of (frame, receiver) rows received and lost
  to each cause, stacked to 1;
- ``cbr.png`` (when the medium tracks CBR): the distribution (ECDF) of the channel busy ratio
  over all stations and 100 ms windows, and of each station's mean.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from cosim.outputs.plots import save_figure

CAUSE_COLOURS = {
    "received": "tab:green",
    "below_sensitivity": "tab:grey",
    "sen": "tab:grey",
    "interference": "tab:red",
    "col": "tab:red",
    "bit_errors": "tab:orange",
    "pro": "tab:orange",
    "half_duplex": "tab:purple",
    "not_synchronised": "tab:brown",
    "rxb": "tab:brown",
    "queue_full": "tab:pink",
}


def plot_scale(
    distances: Mapping[str, NDArray[Any]], ratios: NDArray[np.float64] | None, out_dir: Path
) -> list[Path]:
    """Write the figures of this module into ``out_dir``; return their paths.

    Parameters
    ----------
    distances : mapping of str to ndarray
        :func:`cosim.outputs.distance_stats.distance_table` (bins that had rows).
    ratios : ndarray, shape (stations, windows), or None
        CBR per station and window; no ``cbr.png`` when None.
    out_dir : Path
        Directory the PNGs go to.
    """
    paths = [plot_pdr_distance(distances, out_dir / "pdr_distance.png")]
    paths.append(plot_loss_causes(distances, out_dir / "loss_causes.png"))
    if ratios is not None:
        paths.append(plot_cbr(ratios, out_dir / "cbr.png"))
    return paths


def centres_and_width(distances: Mapping[str, NDArray[Any]]) -> tuple[NDArray[np.float64], float]:
    """Bin centres (m) and the bin width (m)."""
    lo = np.asarray(distances["distance_lo_m"], dtype=float)
    hi = np.asarray(distances["distance_hi_m"], dtype=float)
    width = float(hi[0] - lo[0]) if lo.size else 1.0
    return 0.5 * (lo + hi), width


def mean_distances(distances: Mapping[str, NDArray[Any]]) -> NDArray[np.float64]:
    """Mean distance of each bin's rows (m): where its PDR is measured."""
    return np.asarray(distances["distance_mean_m"], dtype=float)


def plot_pdr_distance(distances: Mapping[str, NDArray[Any]], path: Path) -> Path:
    """PDR per distance bin at the bin's mean distance: markers, a line, and the interval as
    band and error bars."""
    _, width = centres_and_width(distances)
    x = mean_distances(distances)
    pdr = np.asarray(distances["pdr"], dtype=float)
    lo = np.asarray(distances["pdr_lo"], dtype=float)
    hi = np.asarray(distances["pdr_hi"], dtype=float)
    fig, ax = plt.subplots(figsize=(8, 4))
    if x.size:
        ax.fill_between(x, lo, hi, color="tab:blue", alpha=0.2, lw=0, label="95 % Wilson interval")
        ax.errorbar(
            x,
            pdr,
            yerr=np.stack([pdr - lo, hi - pdr]),
            fmt="o-",
            ms=3,
            lw=1.2,
            capsize=2,
            color="tab:blue",
            label="PDR",
        )
        ax.set_xlim(max(0.0, float(x.min()) - width), float(x.max()) + width)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    else:
        ax.text(0.5, 0.5, "no frames", ha="center", va="center", transform=ax.transAxes)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel(f"distance sender–receiver (m), bins of {width:g} m")
    ax.set_ylabel("packet delivery ratio")
    ax.set_title("Packet delivery ratio vs distance")
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)
    return path


def plot_loss_causes(distances: Mapping[str, NDArray[Any]], path: Path) -> Path:
    """Share of rows received and lost per cause, stacked bars per distance bin."""
    x, width = centres_and_width(distances)
    rows = np.asarray(distances["rows"], dtype=float)
    parts = {"received": np.asarray(distances["received"], dtype=float)}
    for name, values in distances.items():
        if name.startswith("lost_") and np.any(np.asarray(values) > 0):
            parts[name.removeprefix("lost_")] = np.asarray(values, dtype=float)
    fig, ax = plt.subplots(figsize=(8, 4))
    bottom = np.zeros_like(rows)
    with np.errstate(invalid="ignore", divide="ignore"):
        for name, values in parts.items():
            share = np.where(rows > 0, values / rows, 0.0)
            ax.bar(
                x,
                share,
                width=0.9 * width,
                bottom=bottom,
                color=CAUSE_COLOURS.get(name),
                label=name.replace("_", " "),
            )
            bottom = bottom + share
    ax.set_ylim(0, 1.0)
    ax.set_xlabel(f"distance sender–receiver (m), bins of {width:g} m")
    ax.set_ylabel("share of (frame, receiver) rows")
    ax.set_title("Received and lost frames by cause vs distance")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    save_figure(fig, path)
    return path


def ecdf(values: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sorted values and their empirical CDF (i / n)."""
    v = np.sort(np.asarray(values, dtype=float).ravel())
    return v, np.arange(1, v.size + 1) / max(v.size, 1)


def plot_cbr(ratios: NDArray[np.float64], path: Path) -> Path:
    """ECDF of CBR over all (station, window), and of each station's mean CBR."""
    fig, ax = plt.subplots(figsize=(7, 4))
    if ratios.size:
        v, p = ecdf(ratios)
        ax.step(v, p, where="post", lw=2.4, alpha=0.6, label="every station and 100 ms window")
        m, q = ecdf(ratios.mean(axis=1))
        ax.step(m, q, where="post", lw=1.2, ls="--", color="k", label="mean of each station")
        ax.legend(loc="lower right", fontsize=8)
        # CBR spans [0, 1], but a light load sits near 0: the axis ends just past the largest
        ax.set_xlim(0, min(1.0, max(1.1 * float(ratios.max()), 1e-4)))
    else:
        ax.text(0.5, 0.5, "run shorter than one window", ha="center", transform=ax.transAxes)
        ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("channel busy ratio")
    ax.set_ylabel("fraction ≤ x")
    ax.set_title("Channel busy ratio distribution")
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)
    return path
