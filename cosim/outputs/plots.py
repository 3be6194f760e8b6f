"""The paper's three communication figures as PNG: distance, delay and received power.

A run with at most :data:`MAX_LINK_CURVES` directed links (four vehicles that all hear each
other) gets one curve per link, as in the paper. Above that, one artist per link would neither
read nor scale (100 parked vehicles have 9 900 links), so the same three files show aggregates
over all links instead, with a fixed number of artists (:mod:`cosim.outputs.fleet_plots`).
"""

from __future__ import annotations

import io
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from cosim.outputs.atomic import atomic_write_bytes

MeanPower = Callable[[NDArray[np.float64]], NDArray[np.float64]]

MAX_LINK_CURVES = 12
"""Most directed links drawn one curve each; above it the figures show aggregates over links."""

# Later curves are drawn thinner and in another dash pattern, so that a curve lying exactly on
# an earlier one (two directions of a symmetric link) stays visible around it.
STYLES = (
    {"lw": 3.2, "ls": "-", "alpha": 0.55},
    {"lw": 1.4, "ls": "--", "alpha": 1.0},
    {"lw": 1.0, "ls": ":", "alpha": 1.0},
    {"lw": 0.9, "ls": "-.", "alpha": 1.0},
)


def style(k: int, of: int = 2) -> dict[str, Any]:
    """Line style of the ``k``-th of ``of`` curves of a figure (cycles after four).

    A figure's only curve is drawn plain (nothing to stay visible under).
    """
    if of == 1:
        return {"lw": 1.2, "ls": "-", "alpha": 1.0}
    return dict(STYLES[k % len(STYLES)])


def save_figure(fig: Figure, path: Path) -> None:
    """Render ``fig`` to PNG and write it atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())


def link_ids(columns: Mapping[str, NDArray[Any]]) -> tuple[NDArray[np.int64], NDArray[np.intp]]:
    """The distinct directed links (rows of ``[sender, receiver]``) and each row's link index.

    Returns
    -------
    pairs : ndarray, shape (links, 2)
        (sender, receiver) station indices, sorted.
    inverse : ndarray, shape (rows,)
        Index into ``pairs`` of every row of the frame log.
    """
    sender = np.asarray(columns["sender"], dtype=np.int64)
    receiver = np.asarray(columns["receiver"], dtype=np.int64)
    if sender.size == 0:
        return np.empty((0, 2), dtype=np.int64), np.empty(0, dtype=np.intp)
    pairs, inverse = np.unique(np.stack([sender, receiver], axis=1), axis=0, return_inverse=True)
    return pairs, inverse.reshape(-1)


def link_rows(columns: Mapping[str, NDArray[Any]]) -> dict[tuple[int, int], NDArray[np.bool_]]:
    """Row masks of the frame log per directed link (sender, receiver)."""
    pairs, inverse = link_ids(columns)
    return {(int(s), int(r)): inverse == k for k, (s, r) in enumerate(pairs)}


def plot_communication(
    columns: Mapping[str, NDArray[Any]],
    names: Sequence[str],
    sensitivity_dbm: float,
    mean_rx_power_dbm: MeanPower,
    out_dir: Path,
) -> list[Path]:
    """Write ``distance.png``, ``delay.png`` and ``rx_power.png``; return their paths.

    Parameters
    ----------
    columns : mapping of str to ndarray
        The frame log (``sender``, ``receiver``, ``tx_start_s``, ``created_s``, ``rx_time_s``,
        ``distance_m``, ``rx_power_dbm``), each shape (rows,).
    names : sequence of str
        Vehicle names by station index.
    sensitivity_dbm : float
        The data rate's sensitivity, drawn as a line on the power plot.
    mean_rx_power_dbm : callable
        Distance (m) → mean received power without fading (dBm), the "no fading" line.
    out_dir : Path
        Directory the PNGs are written to.
    """
    figures = communication_figures(columns, names, sensitivity_dbm, mean_rx_power_dbm)
    paths = []
    for name, fig in figures.items():
        save_figure(fig, out_dir / name)
        paths.append(out_dir / name)
    return paths


def communication_figures(
    columns: Mapping[str, NDArray[Any]],
    names: Sequence[str],
    sensitivity_dbm: float,
    mean_rx_power_dbm: MeanPower,
) -> dict[str, Figure]:
    """The figures of :func:`plot_communication` by file name, not yet saved.

    One curve per link up to :data:`MAX_LINK_CURVES` links, aggregates over links above.
    """
    pairs, _ = link_ids(columns)
    if len(pairs) > MAX_LINK_CURVES:
        from cosim.outputs.fleet_plots import fleet_figures

        return fleet_figures(columns, len(names), sensitivity_dbm, mean_rx_power_dbm)
    links = link_rows(columns)
    t = np.asarray(columns["tx_start_s"], dtype=float)
    rx = np.asarray(columns["rx_time_s"], dtype=float)
    created = np.asarray(columns["created_s"], dtype=float)
    dist = np.asarray(columns["distance_m"], dtype=float)
    power = np.asarray(columns["rx_power_dbm"], dtype=float)
    figures: dict[str, Figure] = {}
    symmetric = [(s, r) for s, r in links if s < r or (r, s) not in links]

    fig, ax = plt.subplots(figsize=(10, 3))
    for k, (s, r) in enumerate(symmetric):
        rows = links[(s, r)]
        ax.plot(t[rows], dist[rows], **style(k, len(symmetric)), label=f"{names[s]}–{names[r]}")
    finish(ax, "distance (m)", "Distance between vehicles vs time", bool(links))
    ax.set_ylim(bottom=0)
    figures["distance.png"] = fig

    fig, ax = plt.subplots(figsize=(10, 3))
    top_ms = 0.0
    for k, ((s, r), rows) in enumerate(links.items()):
        ok = rows & ~np.isnan(rx)
        order = np.argsort(t[ok])
        delay_ms = (rx[ok] - created[ok])[order] * 1e3
        top_ms = max(top_ms, float(delay_ms.max(initial=0.0)))
        ax.plot(t[ok][order], delay_ms, **style(k, len(links)), label=f"{names[s]} → {names[r]}")
    finish(ax, "delay (ms)", "Delay from frame creation to reception vs time", bool(links))
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax.set_ylim(0, 1.3 * top_ms if top_ms > 0 else 1.0)
    figures["delay.png"] = fig

    fig, ax = plt.subplots(figsize=(10, 4))
    for (s, r), rows in links.items():
        order = np.argsort(t[rows])
        ts, ps = t[rows][order], power[rows][order]
        lost = np.isnan(rx[rows][order])
        line = ax.plot(ts, ps, lw=0.6, alpha=0.8, label=f"received {names[s]} → {names[r]}")
        ax.plot(
            ts[lost],
            ps[lost],
            "x",
            ms=6,
            mew=1.5,
            color=line[0].get_color(),
            label=f"lost frames {names[s]} → {names[r]}: {int(lost.sum())}",
        )
    for k, (s, r) in enumerate(symmetric):
        rows = links[(s, r)]
        order = np.argsort(t[rows])
        both = f"{names[s]} ↔ {names[r]}" if (r, s) in links else f"{names[s]} → {names[r]}"
        ax.plot(
            t[rows][order],
            mean_rx_power_dbm(dist[rows][order]),
            color="black",
            zorder=5,
            **{**style(k), "lw": 1.6 if k == 0 else style(k)["lw"], "alpha": 1.0},
            label=f"no fading (mean), {both}",
        )
    ax.axhline(
        sensitivity_dbm, color="tab:cyan", ls="--", label=f"sensitivity {sensitivity_dbm:g} dBm"
    )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("received power (dBm)")
    ax.set_title("Received power per frame and packet losses")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    figures["rx_power.png"] = fig
    return figures


def finish(ax: Any, ylabel: str, title: str, legend: bool) -> None:
    """Common axis decoration; the legend goes outside the axes, right of the data."""
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
