"""Communication figures of runs with many links: aggregates over links, a fixed number of artists.

Used by :func:`cosim.outputs.plots.plot_communication` above
:data:`cosim.outputs.plots.MAX_LINK_CURVES` directed links. The files keep their names:

- ``distance.png``: distance between sender and receiver of every frame, per time bin: median,
  5–95 % and min–max bands over all (frame, receiver) rows.
- ``delay.png``: delay of the received frames per time bin (ms): median, 99th percentile, maximum.
- ``rx_power.png``: received power of every (frame, receiver) row against distance as a 2-D
  histogram, the mean power without fading, the sensitivity; below, the fraction lost per
  distance bin.

Cost is a sort and a few histograms of the frame log: linear in rows, independent of the number
of links.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

MeanPower = Callable[[NDArray[np.float64]], NDArray[np.float64]]
TIME_BINS = 100
DISTANCE_BINS = 60


def binned_percentiles(
    x: NDArray[np.float64], y: NDArray[np.float64], edges: NDArray[np.float64], qs: list[float]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Percentiles ``qs`` of ``y`` within each bin of ``x``.

    Returns
    -------
    centres : ndarray, shape (bins,)
        Bin centres of ``x`` (NaN rows where a bin is empty are kept, as gaps).
    values : ndarray, shape (len(qs), bins)
        The percentiles per bin; NaN for an empty bin.
    """
    bins = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
    order = np.lexsort((y, bins))
    bins, y = bins[order], y[order]
    starts = np.searchsorted(bins, np.arange(edges.size - 1), side="left")
    stops = np.searchsorted(bins, np.arange(edges.size - 1), side="right")
    values = np.full((len(qs), edges.size - 1), np.nan)
    for b, (lo, hi) in enumerate(zip(starts, stops, strict=True)):
        if hi > lo:
            values[:, b] = np.percentile(y[lo:hi], qs)
    return 0.5 * (edges[:-1] + edges[1:]), values


def time_edges(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """``TIME_BINS`` equal bins spanning the frame times."""
    lo, hi = (float(t.min()), float(t.max())) if t.size else (0.0, 1.0)
    return np.linspace(lo, hi if hi > lo else lo + 1.0, TIME_BINS + 1)


def fleet_figures(
    columns: Mapping[str, NDArray[Any]],
    n_vehicles: int,
    sensitivity_dbm: float,
    mean_rx_power_dbm: MeanPower,
) -> dict[str, Figure]:
    """The aggregate ``distance.png``, ``delay.png`` and ``rx_power.png`` figures, not yet saved.

    Parameters are those of :func:`cosim.outputs.plots.communication_figures` (``n_vehicles``
    instead of the names: no link is named).
    """
    t = np.asarray(columns["tx_start_s"], dtype=float)
    rx = np.asarray(columns["rx_time_s"], dtype=float)
    created = np.asarray(columns["created_s"], dtype=float)
    dist = np.asarray(columns["distance_m"], dtype=float)
    power = np.asarray(columns["rx_power_dbm"], dtype=float)
    who = f"all links of {n_vehicles} vehicles, {t.size} (frame, receiver) rows"
    figures: dict[str, Figure] = {}
    edges = time_edges(t)

    fig, ax = plt.subplots(figsize=(10, 3))
    centres, q = binned_percentiles(t, dist, edges, [0, 5, 50, 95, 100])
    ax.fill_between(centres, q[0], q[4], color="tab:blue", alpha=0.15, lw=0, label="min–max")
    ax.fill_between(centres, q[1], q[3], color="tab:blue", alpha=0.35, lw=0, label="5–95 %")
    ax.plot(centres, q[2], color="tab:blue", lw=1.5, label="median")
    decorate(ax, "time (s)", "distance (m)", f"Sender–receiver distance per time bin ({who})")
    ax.set_ylim(bottom=0)
    figures["distance.png"] = fig

    fig, ax = plt.subplots(figsize=(10, 3))
    ok = ~np.isnan(rx)
    centres, q = binned_percentiles(t[ok], (rx[ok] - created[ok]) * 1e3, edges, [50, 99, 100])
    ax.plot(centres, q[1], color="tab:orange", lw=3.2, alpha=0.55, label="99th percentile")
    ax.plot(centres, q[2], color="tab:red", lw=0.9, ls="--", label="max")
    ax.plot(centres, q[0], color="tab:blue", lw=1.6, label="median")
    decorate(ax, "time (s)", "delay (ms)", f"Delay of received frames per time bin ({who})")
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax.set_ylim(bottom=0)
    figures["delay.png"] = fig

    fig, (ax, ax_loss) = plt.subplots(
        2, 1, figsize=(10, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]}
    )
    finite = np.isfinite(power)
    d_hi = float(dist.max()) if dist.size else 1.0
    d_edges = np.linspace(0.0, d_hi if d_hi > 0 else 1.0, DISTANCE_BINS + 1)
    if finite.any():
        p_edges = np.linspace(float(power[finite].min()), float(power[finite].max()) + 1e-9, 61)
        counts, _, _ = np.histogram2d(dist[finite], power[finite], bins=(d_edges, p_edges))
        mesh = ax.pcolormesh(
            d_edges, p_edges, np.ma.masked_equal(counts.T, 0), cmap="viridis", shading="flat"
        )
        fig.colorbar(mesh, ax=[ax, ax_loss], label="(frame, receiver) rows", pad=0.01)
    d_line = np.linspace(max(d_edges[1] / 10, 1e-3), d_edges[-1], 200)
    ax.plot(d_line, mean_rx_power_dbm(d_line), color="black", lw=1.5, label="no fading (mean)")
    ax.axhline(
        sensitivity_dbm, color="tab:cyan", ls="--", label=f"sensitivity {sensitivity_dbm:g} dBm"
    )
    ax.set_ylabel("received power (dBm)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=2, fontsize=7, borderaxespad=0.0)
    fig.suptitle(f"Received power vs distance ({who})", fontsize=10)
    sent, _ = np.histogram(dist, bins=d_edges)
    lost, _ = np.histogram(dist[~ok], bins=d_edges)
    share = np.divide(lost, sent, out=np.full(sent.shape, np.nan), where=sent > 0)
    ax_loss.step(d_edges[:-1], share, where="post", color="tab:red", lw=1.2)
    ax_loss.set_ylim(0, 1.02)
    ax_loss.set_ylabel("fraction lost\nper distance bin")
    ax_loss.set_xlabel("distance (m)")
    ax_loss.grid(True, alpha=0.3)
    figures["rx_power.png"] = fig
    return figures


def decorate(ax: Any, xlabel: str, ylabel: str, title: str) -> None:
    """Labels, grid and a small legend outside the data, right of the axes."""
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
