"""The paper's three communication figures as PNG: distance, delay and received power vs time."""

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


def save_figure(fig: Figure, path: Path) -> None:
    """Render ``fig`` to PNG and write it atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())


def link_rows(columns: Mapping[str, NDArray[Any]]) -> dict[tuple[int, int], NDArray[np.bool_]]:
    """Row masks of the frame log per directed link (sender, receiver)."""
    sender = np.asarray(columns["sender"])
    receiver = np.asarray(columns["receiver"])
    if sender.size == 0:
        return {}
    pairs = np.unique(np.stack([sender, receiver], axis=1), axis=0)
    return {(int(s), int(r)): (sender == s) & (receiver == r) for s, r in pairs}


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
        ``distance_m``, ``rx_power_dbm``).
    names : sequence of str
        Vehicle names by station index.
    sensitivity_dbm : float
        The data rate's sensitivity, drawn as a line on the power plot.
    mean_rx_power_dbm : callable
        Distance (m) → mean received power without fading (dBm), the "free space" line.
    out_dir : Path
        Directory the PNGs are written to.
    """
    links = link_rows(columns)
    t = np.asarray(columns["tx_start_s"], dtype=float) if links else np.empty(0)
    rx = np.asarray(columns["rx_time_s"], dtype=float) if links else np.empty(0)
    created = np.asarray(columns["created_s"], dtype=float) if links else np.empty(0)
    dist = np.asarray(columns["distance_m"], dtype=float) if links else np.empty(0)
    power = np.asarray(columns["rx_power_dbm"], dtype=float) if links else np.empty(0)
    paths = [out_dir / "distance.png", out_dir / "delay.png", out_dir / "rx_power.png"]

    fig, ax = plt.subplots(figsize=(10, 3))
    for (s, r), rows in links.items():
        if s < r or (r, s) not in links:
            ax.plot(t[rows], dist[rows], lw=1, label=f"{names[s]}–{names[r]}")
    finish(ax, "distance (m)", "Distance vs time", bool(links))
    save_figure(fig, paths[0])

    fig, ax = plt.subplots(figsize=(10, 3))
    for (s, r), rows in links.items():
        ok = rows & ~np.isnan(rx)
        ax.plot(t[ok], (rx[ok] - created[ok]) * 1e3, ".", ms=2, label=f"{names[s]} → {names[r]}")
    finish(ax, "delay (ms)", "Delay vs time", bool(links))
    save_figure(fig, paths[1])

    fig, ax = plt.subplots(figsize=(10, 4))
    for (s, r), rows in links.items():
        order = np.argsort(t[rows])
        ts, ps, ds = t[rows][order], power[rows][order], dist[rows][order]
        lost = np.isnan(rx[rows][order])
        ax.plot(ts, ps, lw=0.6, label=f"received {names[s]} → {names[r]}")
        ax.plot(ts, mean_rx_power_dbm(ds), lw=1.2, label=f"no fading {names[s]} → {names[r]}")
        ax.plot(ts[lost], ps[lost], "x", ms=4, label=f"lost ({int(lost.sum())})")
    ax.axhline(
        sensitivity_dbm, color="tab:cyan", ls="--", label=f"sensitivity {sensitivity_dbm:g} dBm"
    )
    finish(ax, "received power (dBm)", "Received power and packet losses", True)
    save_figure(fig, paths[2])
    return paths


def finish(ax: Any, ylabel: str, title: str, legend: bool) -> None:
    """Common axis decoration."""
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="best", fontsize=7)
