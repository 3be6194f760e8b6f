"""Sweep figures (PNG, Agg): average ROC per K per data rate, loss ratio vs K, AUC vs K."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from cosim.outputs.plots import save_figure
from cosim.outputs.table_read import find_table
from cosim.sweep.aggregate import ConfigStats
from cosim.sweep.expand import PlannedRun, SweepPlan
from cosim.sweep.roc import FPR_GRID, read_roc, vertical_average
from cosim.sweep.tables import K_AXIS, as_number, at_rate, rate_name, rates_of


def runs_of(plan: SweepPlan, label: str) -> list[PlannedRun]:
    """The runs (one per seed) of the configuration ``label``."""
    return [run for run in plan.runs if run.config.label == label]


def plot_roc_curves(
    plan: SweepPlan, stats: Sequence[ConfigStats], runs_dir: Path, out: Path
) -> Path:
    """``roc_curves.png``: a panel per data rate, the seed-averaged ROC of each K and reference."""
    spec = plan.spec
    rates = rates_of(stats)
    fig, axes = plt.subplots(1, len(rates), figsize=(5.2 * len(rates), 4.6), squeeze=False)
    for ax, rate in zip(axes[0], rates, strict=True):
        rows = [s for s in stats if at_rate(s, rate)]
        rows.sort(key=lambda s: (s.config.reference == "", -as_number(s.config.value(K_AXIS))))
        for s in rows:
            curves = [
                c
                for run in runs_of(plan, s.config.label)
                if (
                    c := read_roc(
                        find_table(runs_dir / run.dir_name, "roc"), spec.observer, spec.observed
                    )
                )
            ]
            if not curves:
                continue
            name = (
                s.config.reference.replace("_", " ")
                if s.config.reference
                else f"K = {as_number(s.config.value(K_AXIS)):g}"
            )
            style = {"color": "black", "lw": 2.0} if s.config.reference else {"lw": 1.2}
            ax.plot(FPR_GRID, vertical_average(curves), label=f"{name} (n={len(curves)})", **style)
        ax.plot([0, 1], [0, 1], ls=":", color="grey", lw=0.8)
        ax.set_title(f"{spec.observer}'s model of {spec.observed}, {rate_name(rate)}", fontsize=9)
        ax.set_xlabel("false positive rate")
        ax.set_ylabel("true positive rate (vertical average over seeds)")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.01)
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    path = out / "roc_curves.png"
    save_figure(fig, path)
    return path


def plot_metric_vs_k(
    stats: Sequence[ConfigStats], metric: str, ylabel: str, out: Path, name: str
) -> Path:
    """``name``: ``metric`` vs K per data rate with 95 % CI error bars; references dashed."""
    rates = rates_of(stats)
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for rate in rates:
        grid = sorted(
            (s for s in stats if not s.config.reference and at_rate(s, rate)),
            key=lambda s: as_number(s.config.value(K_AXIS)),
        )
        ks = [as_number(s.config.value(K_AXIS)) for s in grid]
        means = [s.metrics[metric].mean for s in grid]
        errors = [0.0 if math.isnan(h) else h for h in (s.metrics[metric].half_width for s in grid)]
        line = ax.errorbar(ks, means, yerr=errors, marker="o", capsize=3, label=rate_name(rate))
        for s in stats:
            if s.config.reference and at_rate(s, rate) and not math.isnan(s.metrics[metric].mean):
                ax.axhline(
                    s.metrics[metric].mean,
                    ls="--",
                    lw=1.0,
                    color=line.lines[0].get_color(),
                    label=f"{s.config.reference.replace('_', ' ')}, {rate_name(rate)}",
                )
    ax.set_xlabel("Rician K factor (linear)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / name
    save_figure(fig, path)
    return path


def write_figures(
    plan: SweepPlan, stats: Sequence[ConfigStats], runs_dir: Path, out: Path
) -> list[Path]:
    """Every sweep figure (only when the grid has a K axis); returns the files written."""
    if K_AXIS not in plan.spec.axes:
        return []
    return [
        plot_roc_curves(plan, stats, runs_dir, out),
        plot_metric_vs_k(stats, "packet_loss_ratio", "packet loss ratio", out, "loss_vs_k.png"),
        plot_metric_vs_k(stats, "auc", "AUC", out, "auc_vs_k.png"),
    ]
