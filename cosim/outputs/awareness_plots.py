"""The paper's abnormality figures: θ over time per pair, and ROC curves per pair."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from agents.evaluation import RocCurve
from cosim.awareness.evaluation import PairSeries
from cosim.outputs.plots import save_figure

Curves = Mapping[tuple[int, int], tuple[PairSeries, RocCurve | None]]


def shade_abnormal(ax: plt.Axes, series: PairSeries) -> None:
    """Shade every interval where the observed vehicle is abnormal (ground truth)."""
    label = series.label.astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], label, [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(series.time_s[start], series.time_s[stop - 1], color="tab:red", alpha=0.15)


def plot_theta(
    curves: Curves, names: Sequence[str], thresholds: Sequence[float], out_dir: Path
) -> Path:
    """``abnormality.png``: one panel per (observer, observed) pair (threshold per observed)."""
    pairs = sorted(curves, key=lambda pair: (pair[1], pair[0] != pair[1], pair[0]))
    fig, axes = plt.subplots(len(pairs), 1, figsize=(11, 2.2 * len(pairs)), squeeze=False)
    for ax, pair in zip(axes[:, 0], pairs, strict=True):
        series, _ = curves[pair]
        i, j = pair
        shade_abnormal(ax, series)
        ax.plot(series.time_s, series.score, lw=0.8, color="tab:blue", label="θ (held)")
        got = series.evidence
        ax.plot(series.time_s[got], series.score[got], ".", ms=1.5, color="tab:blue")
        threshold = thresholds[j]
        ax.axhline(threshold, color="tab:blue", ls=":", label=f"threshold {threshold:.3g}")
        who = "own filter" if i == j else f"seen by {names[i]}"
        ax.set_title(f"{names[j]} ({who})", fontsize=9)
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("Hellinger θ")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    path = out_dir / "abnormality.png"
    save_figure(fig, path)
    return path


def plot_roc(curves: Curves, names: Sequence[str], out_dir: Path) -> Path:
    """``roc.png``: the ROC curve of every pair that has both classes."""
    fig, ax = plt.subplots(figsize=(5, 5))
    for (i, j), (_series, curve) in sorted(curves.items()):
        if curve is None:
            continue
        area = float(np.trapezoid(curve.tpr, curve.fpr))
        ax.plot(curve.fpr, curve.tpr, lw=1.2, label=f"{names[j]} by {names[i]} (AUC {area:.3f})")
    ax.plot([0, 1], [0, 1], color="grey", ls="--", lw=0.8)
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_title("ROC per (observer, observed)")
    if ax.get_legend_handles_labels()[1]:
        ax.legend(loc="lower right", fontsize=7)
    ax.grid(True, alpha=0.3)
    path = out_dir / "roc.png"
    save_figure(fig, path)
    return path
