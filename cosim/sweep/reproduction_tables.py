"""The Markdown tables of the reproduction report (:mod:`cosim.sweep.reproduction`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from cosim.sweep.loss_ratio import ratio_interval
from cosim.sweep.paper_values import (
    CONVENTIONS,
    K_VALUES,
    MECHANISMS,
    PAPER_ACC,
    PAPER_AUC,
    PAPER_PLR,
    RATES,
    deep_fade_ratio_bound,
    effective_k,
)


def short(cell: dict[str, float] | None, digits: int = 3) -> str:
    """``mean ±half-width`` of an interval dict (``n/a`` when undefined)."""
    if cell is None or cell["n"] == 0 or not math.isfinite(cell["mean"]):
        return "n/a"
    text = f"{cell['mean']:.{digits}f}"
    if math.isfinite(cell["low"]) and math.isfinite(cell["high"]):
        text += f" ±{(cell['high'] - cell['low']) / 2:.{digits}f}"
    return text


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines.extend("| " + " | ".join(row) + " |" for row in rows)
    return "\n".join(lines) + "\n"


def loss_markdown(table: Sequence[dict[str, Any]]) -> str:
    """The packet-loss tables, one per convention, and the K = 0 / K = 3 ratios."""
    parts = []
    by = {(r["convention"], r["k_factor"], r["data_rate_mbps"]): r for r in table}
    for convention in CONVENTIONS:
        rows = []
        for k in K_VALUES:
            cells = [f"{k:g} (K_eff {effective_k(k, convention):.3g})"]
            for rate in RATES:
                r = by.get((convention, k, rate))
                cells.append(
                    "n/a"
                    if r is None
                    else f"{r['packet_loss_ratio']:.4f} [{r['low']:.4f}, {r['high']:.4f}] "
                    f"({r['lost']}/{r['sent']})"
                )
            cells.extend(f"{PAPER_PLR[rate][k]:.4f}" for rate in RATES)
            rows.append(cells)
        ratio = ["K = 0 / K = 3"]
        for rate in RATES:
            r0, r3 = by.get((convention, 0.0, rate)), by.get((convention, 3.0, rate))
            if r0 is None or r3 is None or r3["lost"] == 0:
                ratio.append("n/a")
            else:
                value, low, high = ratio_interval(r0["lost"], r0["sent"], r3["lost"], r3["sent"])
                ratio.append(f"{value:.2f} [{low:.2f}, {high:.2f}]")
        ratio.extend(f"{PAPER_PLR[rate][0.0] / PAPER_PLR[rate][3.0]:.1f}" for rate in RATES)
        rows.append(ratio)
        bound = deep_fade_ratio_bound(convention)
        parts.append(
            f"**K read as `{convention}`** (deep-fade bound on the K = 0 / K = 3 ratio: "
            f"{bound:.3g})\n\n"
            + markdown(
                ["K", "18 Mbps (ours)", "27 Mbps (ours)", "18 Mbps (paper)", "27 Mbps (paper)"],
                rows,
            )
        )
    return "\n".join(parts)


def roc_markdown(table: Sequence[dict[str, Any]], windows: Sequence[int]) -> str:
    """AUC, paired AUC drop and ACC per rate: one column per mechanism (and window for ACC)."""
    by = {(r["mechanism"], r["window"], r["k_factor"], r["data_rate_mbps"]): r for r in table}
    parts = []
    ks = ["no loss", *(f"{k:g}" for k in K_VALUES)]
    for rate in RATES:
        auc_rows, drop_rows, acc_rows = [], [], []
        for k in ks:
            paper_key: str | float = k if k == "no loss" else float(k)
            mechs = ("no loss",) if k == "no loss" else MECHANISMS
            cells = [by.get((m, 0, k, rate)) for m in mechs]
            loss = next((c for c in cells if c is not None), None)
            auc = [
                k,
                short(loss["loss_ratio"]) if loss else "n/a",
                f"{PAPER_AUC[rate][paper_key]:.4f}",
            ]
            auc += [short(c["auc"]) if c else "n/a" for c in cells] * (4 if k == "no loss" else 1)
            auc_rows.append(auc)
            if k != "no loss":
                paper_drop = PAPER_AUC[rate]["no loss"] - PAPER_AUC[rate][paper_key]
                drop_rows.append(
                    [k, f"{paper_drop:.3f}"] + [short(c["auc_drop"]) if c else "n/a" for c in cells]
                )
            acc = [k, f"{PAPER_ACC[rate][paper_key]:.4f}"]
            for m in ("hold", "zero_observation"):
                for w in windows:
                    c = by.get(("no loss" if k == "no loss" else m, w, k, rate))
                    acc.append(short(c["acc"]) if c else "n/a")
            never = by.get(("no loss" if k == "no loss" else "hold", windows[-1], k, rate))
            acc.append(short(never["acc_never_fire"]) if never else "n/a")
            acc_rows.append(acc)
        names = ["hold", "drop", "zero", "zero-observation feed"]
        parts.append(
            f"**AUC, {rate} Mbps** (whole run)\n\n"
            + markdown(["K", "loss ratio", "paper", *names], auc_rows)
            + f"\n**AUC drop from no loss, {rate} Mbps** (paired by seed)\n\n"
            + markdown(["K", "paper", *names], drop_rows)
            + f"\n**ACC, {rate} Mbps** (at the paper's threshold rule; windows in samples)\n\n"
            + markdown(
                [
                    "K",
                    "paper",
                    *(f"hold, {w or 'all'}" for w in windows),
                    *(f"zero-obs., {w or 'all'}" for w in windows),
                    f"never-fire, {windows[-1]}",
                ],
                acc_rows,
            )
        )
    return "\n".join(parts)


def distance_markdown(table: Sequence[dict[str, Any]], convention: str = "linear") -> str:
    """Loss ratio per distance bin, one row per (K, rate) of ``convention``."""
    rows_of = [r for r in table if r["convention"] == convention]
    bins = sorted({(r["distance_lo_m"], r["distance_hi_m"]) for r in rows_of})
    by = {(r["k_factor"], r["data_rate_mbps"], r["distance_lo_m"]): r for r in rows_of}
    rows = []
    for rate in RATES:
        for k in K_VALUES:
            cells = [f"{k:g}", str(rate)]
            for lo, _ in bins:
                r = by.get((k, rate, lo))
                cells.append(
                    "–"
                    if r is None or r["sent"] == 0
                    else f"{r['packet_loss_ratio']:.3f} [{r['low']:.3f}, {r['high']:.3f}]"
                )
            rows.append(cells)
    header = ["K", "Mbps", *(f"{lo:g}–{hi:g} m" for lo, hi in bins)]
    return markdown(header, rows)
