"""Figures of the highway validation: PDR per configuration, loss causes, CBR (see
:mod:`cosim.validation.highway_report`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cosim.outputs.plots import save_figure

Compared = Any
"""A :class:`cosim.validation.highway_report.Compared` (not imported: that module imports this)."""

CAUSE_COLOURS = {"sen": "tab:gray", "rxb": "tab:orange", "pro": "tab:green", "col": "tab:red"}


def pdr_figure(compared: Sequence[Compared], path: Path) -> str:
    """PDR vs distance per configuration: cosim (mean, 95 % band), paper, model."""
    n = len(compared)
    cols = 4
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.4 * rows), squeeze=False)
    for ax, c in zip(axes.flat, compared, strict=False):
        r = c.result
        ax.fill_between(r.centre_m, r.pdr_lo, r.pdr_hi, color="tab:blue", alpha=0.25, lw=0)
        ax.plot(r.centre_m, r.pdr, color="tab:blue", lw=1.6, label="cosim (95 % over seeds)")
        ax.plot(c.paper.distance_m, c.paper.pdr, "k--", lw=1.0, label="paper, simulated")
        ax.plot(
            c.analytical.distance_m, c.analytical.pdr, ":", color="tab:red", lw=1.4,
            label="analytical model",
        )  # fmt: skip
        ax.set_title(
            f"{r.config.name}\nmean|Δ| {c.vs_paper[0]:.3f}, max {c.vs_paper[1]:.3f}", fontsize=7
        )
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlim(0, 500)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("PDR", fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel("distance (m)", fontsize=8)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=8, bbox_to_anchor=(0.5, 1.0))
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    save_figure(fig, path)
    return str(path)


def cause_figure(compared: Sequence[Compared], path: Path, at_most: int = 8) -> str:
    """Loss causes per bin (fraction of transmitted frames): cosim solid, model dotted."""
    step = max(1, math.ceil(len(compared) / at_most))
    chosen = list(compared)[::step][:at_most]  # spread over densities, rates and loads
    cols = 4
    rows = math.ceil(len(chosen) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.4 * rows), squeeze=False)
    for ax, c in zip(axes.flat, chosen, strict=False):
        r = c.result
        for cause, colour in CAUSE_COLOURS.items():
            ax.plot(
                r.centre_m, r.causes[cause], color=colour, lw=1.6, label=f"{cause.upper()} cosim"
            )
            ax.plot(
                c.analytical.distance_m, getattr(c.analytical, cause), ":", color=colour, lw=1.4,
                label=f"{cause.upper()} model",
            )  # fmt: skip
        ax.set_title(r.config.name, fontsize=7)
        ax.set_xlim(0, 500)
        ax.set_ylim(-0.02, 1.02)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(chosen) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("fraction of frames lost", fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel("distance (m)", fontsize=8)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=4, fontsize=7, bbox_to_anchor=(0.5, 1.0))
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save_figure(fig, path)
    return str(path)


def cbr_figure(compared: Sequence[Compared], path: Path) -> str:
    """CBR of cosim against the model's, one point per configuration, with the diagonal."""
    fig, ax = plt.subplots(figsize=(4.2, 4.0))
    model_cbr = np.array([c.analytical.cbr for c in compared])
    sim_cbr = np.array([c.result.cbr for c in compared])
    top = float(np.nanmax(np.concatenate([model_cbr, sim_cbr, [0.1]]))) * 1.1
    ax.plot([0, top], [0, top], "k--", lw=0.8, label="equal")
    ax.plot(model_cbr, sim_cbr, "o", ms=5, mfc="none", color="tab:blue", label="configuration")
    ax.set_xlabel("CBR, analytical model (eq. 35)")
    ax.set_ylabel("CBR, cosim (mean over stations, 100 ms windows)")
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    save_figure(fig, path)
    return str(path)
