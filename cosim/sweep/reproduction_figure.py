"""The figure of the reproduction report: AUC drop against packet loss, per mechanism."""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.ticker import NullFormatter

from cosim.outputs.atomic import atomic_write_bytes

FIGURE = "auc_drop_vs_loss.png"
STYLES = {
    "hold": ("o", "-", "tab:blue", 10),
    "drop": ("s", "--", "tab:green", 5),
    "zero": ("^", ":", "tab:orange", 7),
    "zero_observation": ("D", "-.", "tab:red", 7),
}
"""Marker, line, colour, size: hold and drop coincide, so hold's circle rings drop's square."""
LABELS = {
    "hold": "hold last θ",
    "drop": "drop lost samples",
    "zero": "score lost as θ = 0",
    "zero_observation": "zero-observation feed",
}


def plot_auc_drop(
    roc: Sequence[Mapping[str, Any]],
    paper: Mapping[int, Mapping[float, tuple[float, float]]],
    out_dir: Path,
) -> Path:
    """AUC drop from no loss (paired by seed, 95 % interval) against the loss ratio.

    Parameters
    ----------
    roc : the ``roc`` rows of ``reproduction.json`` (whole-run window only are drawn)
    paper : per data rate, per K: (packet-loss ratio, AUC drop) of the paper's tables
    out_dir : where ``auc_drop_vs_loss.png`` is written
    """
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, rate in zip(axes, sorted(paper), strict=True):
        for mechanism, (marker, line, colour, size) in STYLES.items():
            rows = [
                r
                for r in roc
                if r["mechanism"] == mechanism and r["window"] == 0 and r["data_rate_mbps"] == rate
            ]
            rows.sort(key=lambda r: r["loss_ratio"]["mean"])
            x = [r["loss_ratio"]["mean"] for r in rows]
            y = [r["auc_drop"]["mean"] for r in rows]
            err = [
                [r["auc_drop"]["mean"] - r["auc_drop"]["low"] for r in rows],
                [r["auc_drop"]["high"] - r["auc_drop"]["mean"] for r in rows],
            ]
            ax.errorbar(
                x,
                y,
                yerr=err,
                marker=marker,
                linestyle=line,
                color=colour,
                capsize=3,
                markerfacecolor="none",
                markersize=size,
                label=LABELS[mechanism],
            )
        points = sorted(paper[rate].values())
        ax.plot(
            [p[0] for p in points],
            [p[1] for p in points],
            marker="*",
            markersize=11,
            color="black",
            linestyle="none",
            label="paper (its loss table, its ROC tables)",
        )
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("packet-loss ratio, leader → follower")
        ax.set_title(f"{rate} Mbps")
        ax.axhline(0.0, color="grey", linewidth=0.6)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("AUC drop from no loss (paired by seed)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    path = out_dir / FIGURE
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
    return path
