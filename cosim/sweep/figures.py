"""Sweep figures (PNG, Agg): average ROC per K per data rate, loss ratio vs K, AUC vs K."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from cosim.outputs.plots import save_figure, style
from cosim.outputs.table_read import find_table
from cosim.sweep.aggregate import ConfigStats
from cosim.sweep.expand import PlannedRun, SweepPlan
from cosim.sweep.intervals import PROPORTIONS, few_seeds_note
from cosim.sweep.roc import FPR_GRID, read_roc, vertical_average
from cosim.sweep.tables import K_AXIS, as_number, at_rate, rate_name, rates_of

MARKERS = ("o", "s", "^", "D", "v")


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
    stats: Sequence[ConfigStats], metric: str, ylabel: str, out: Path, name: str, title: str
) -> Path:
    """Write ``out / name`` (see :func:`metric_vs_k_figure`); return its path."""
    path = out / name
    save_figure(metric_vs_k_figure(stats, metric, ylabel, title), path)
    return path


def metric_vs_k_figure(
    stats: Sequence[ConfigStats], metric: str, ylabel: str, title: str
) -> Figure:
    """``metric`` vs K per data rate with 95 % interval bars; references as horizontal lines.

    The bars are the intervals of :mod:`cosim.sweep.intervals` (asymmetric for proportions,
    inside [0, 1]); the title warns when they rest on fewer than five seeds.
    """
    rates = rates_of(stats)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    seeds = 0
    all_ks = [as_number(s.config.value(K_AXIS)) for s in stats if not s.config.reference]
    # points of different rates at one K are set apart a little, so that no bar hides another
    dodge = 0.015 * ((max(all_ks) - min(all_ks)) if all_ks else 1.0)
    for k, rate in enumerate(rates):
        grid = sorted(
            (s for s in stats if not s.config.reference and at_rate(s, rate)),
            key=lambda s: as_number(s.config.value(K_AXIS)),
        )
        ks = [as_number(s.config.value(K_AXIS)) for s in grid]
        cis = [s.metrics[metric] for s in grid]
        seeds = max([seeds, *(ci.n for ci in cis)])
        means = [ci.mean for ci in cis]
        below = [0.0 if math.isnan(ci.low) else ci.mean - ci.low for ci in cis]
        above = [0.0 if math.isnan(ci.high) else ci.high - ci.mean for ci in cis]
        shift = (k - (len(rates) - 1) / 2) * dodge
        line = ax.errorbar(
            [x + shift for x in ks],
            means,
            yerr=[below, above],
            marker=MARKERS[k % len(MARKERS)],
            capsize=3,
            label=f"{rate_name(rate)} (n = {max((ci.n for ci in cis), default=0)} seeds)",
        )
        for s in stats:
            if s.config.reference and at_rate(s, rate) and not math.isnan(s.metrics[metric].mean):
                ax.axhline(
                    s.metrics[metric].mean,
                    **style(k),
                    color=line.lines[0].get_color(),
                    label=f"{s.config.reference.replace('_', ' ')}, {rate_name(rate)}",
                )
    ax.set_xlabel("Rician K factor (linear)")
    ax.set_ylabel(ylabel)
    note = few_seeds_note(seeds)
    full = f"{title}\nmean over seeds, bars: 95 % interval (t on the logit scale)"
    ax.set_title(full + (f"\nwarning: {note}" if note else ""), fontsize=9)
    low, high = ax.get_ylim()
    top = min(high, 1.0) if metric in PROPORTIONS else high
    bottom = max(low, 0.0)
    # a little room beyond the bounds so that a value at 0 or 1 is not drawn on the frame
    margin = 0.02 * (top - bottom)
    ax.set_ylim(bottom - margin, top + margin)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return fig


def write_figures(
    plan: SweepPlan, stats: Sequence[ConfigStats], runs_dir: Path, out: Path
) -> list[Path]:
    """Every sweep figure (only when the grid has a K axis); returns the files written."""
    if K_AXIS not in plan.spec.axes:
        return []
    return [
        plot_roc_curves(plan, stats, runs_dir, out),
        plot_metric_vs_k(
            stats,
            "packet_loss_ratio",
            "packet loss ratio",
            out,
            "loss_vs_k.png",
            f"Packet loss ratio {plan.spec.observed} → {plan.spec.observer} vs K",
        ),
        plot_metric_vs_k(
            stats,
            "auc",
            "AUC",
            out,
            "auc_vs_k.png",
            f"AUC of {plan.spec.observer}'s model of {plan.spec.observed} vs K",
        ),
    ]
