"""The paper's abnormality figures: θ over time per pair, and ROC curves per pair.

At most :data:`MAX_PAIRS` (observer, observed) pairs are drawn (panels of ``abnormality.png``,
curves of ``roc.png``), in the order own filters first; the title says how many were left out.
Every pair is in ``awareness.csv``, ``roc.csv`` and ``summary.json``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from agents.evaluation import RocCurve
from cosim.awareness.evaluation import PairSeries
from cosim.outputs.plots import save_figure, style

Curves = Mapping[tuple[int, int], tuple[PairSeries, RocCurve | None]]

MAX_PAIRS = 12
"""Most (observer, observed) pairs drawn in ``abnormality.png`` and ``roc.png``."""


def pair_order(pairs: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
    """Pairs by observed vehicle, its own filter first, then observers in index order."""
    return sorted(pairs, key=lambda pair: (pair[1], pair[0] != pair[1], pair[0]))


def shade_abnormal(ax: plt.Axes, series: PairSeries) -> None:
    """Shade every interval where the observed vehicle is abnormal (ground truth)."""
    label = series.label.astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], label, [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(series.time_s[start], series.time_s[stop - 1], color="tab:red", alpha=0.15)


def plot_theta(curves: Curves, names: Sequence[str], threshold: float, out_dir: Path) -> Path:
    """Write ``abnormality.png`` (see :func:`theta_figure`); return its path."""
    path = out_dir / "abnormality.png"
    save_figure(theta_figure(curves, names, threshold), path)
    return path


def plot_roc(curves: Curves, names: Sequence[str], out_dir: Path) -> Path:
    """Write ``roc.png`` (see :func:`roc_figure`); return its path."""
    path = out_dir / "roc.png"
    save_figure(roc_figure(curves, names), path)
    return path


def theta_figure(curves: Curves, names: Sequence[str], threshold: float) -> Figure:
    """``abnormality.png``: one panel per (observer, observed) pair, one legend for all."""
    every = pair_order(list(curves))
    pairs = every[:MAX_PAIRS]
    fig, axes = plt.subplots(len(pairs), 1, figsize=(11, 2.2 * len(pairs) + 0.6), squeeze=False)
    for ax, pair in zip(axes[:, 0], pairs, strict=True):
        series, _ = curves[pair]
        i, j = pair
        shade_abnormal(ax, series)
        ax.plot(series.time_s, series.score, lw=0.8, color="tab:blue")
        got = series.evidence
        ax.plot(series.time_s[got], series.score[got], ".", ms=1.5, color="tab:blue")
        ax.axhline(threshold, color="black", ls=":", lw=1.0)
        who = "own filter" if i == j else f"seen by {names[i]}"
        ax.set_title(f"{names[j]} ({who})", fontsize=9)
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("Hellinger θ")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    handles = [
        Line2D(
            [],
            [],
            lw=0.8,
            color="tab:blue",
            label="θ (Hellinger distance); held at its last value while frames are lost",
        ),
        Line2D([], [], ls="", marker=".", color="tab:blue", label="θ computed from new evidence"),
        Line2D([], [], color="black", ls=":", lw=1.0, label=f"detection threshold {threshold:g}"),
        Patch(color="tab:red", alpha=0.15, label="observed vehicle abnormal (ground truth)"),
    ]
    title = "Abnormality θ per (observer, observed) pair"
    if len(every) > len(pairs):
        title += f" (first {len(pairs)} of {len(every)} pairs; all in awareness.csv)"
    height_in = fig.get_figheight()
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.55 / height_in))
    fig.suptitle(title, fontsize=10, y=1.0, va="top")
    fig.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 1 - 0.2 / height_in),
        ncol=3,
        fontsize=7,
        frameon=False,
    )
    return fig


def roc_figure(curves: Curves, names: Sequence[str]) -> Figure:
    """``roc.png``: the ROC curve of every pair that has both classes.

    Curves of the same observed vehicle get different widths and dash patterns, so an observer
    whose view equals the vehicle's own (no frame lost) stays visible on top of it.
    """
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    every = [
        (pair, curve) for pair in pair_order(list(curves)) if (curve := curves[pair][1]) is not None
    ]
    rank: dict[int, int] = {}
    for (i, j), curve in every[:MAX_PAIRS]:
        area = float(np.trapezoid(curve.tpr, curve.fpr))
        k = rank[j] = rank.get(j, -1) + 1
        who = "own filter" if i == j else f"by {names[i]}"
        ax.plot(curve.fpr, curve.tpr, **style(k), label=f"{names[j]}, {who} (AUC {area:.3f})")
    ax.plot([0, 1], [0, 1], color="grey", ls="--", lw=0.8, label="chance")
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    title = "ROC per (observed vehicle, observer)"
    if len(every) > MAX_PAIRS:
        title += f"\nfirst {MAX_PAIRS} of {len(every)} pairs; all in roc.csv"
    ax.set_title(title, fontsize=10)
    ax.set_xlim(-0.01, 1.01)
    ax.set_ylim(-0.01, 1.01)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7, ncol=1)
    ax.grid(True, alpha=0.3)
    return fig
