"""Write the aggregated sweep as CSV and Markdown, generic and laid out like the paper's tables.

Generic: ``aggregate.csv`` / ``aggregate.md``, one row per configuration, every metric as mean,
95 % interval (``_low``, ``_high``; ``_ci95`` is half its width) and n. Paper layout (when the
grid has a ``channel.k_factor`` axis):
``table_roc_<rate>mbps.csv`` (rows: references, then K descending; columns AUC, ACC) per data
rate, ``table_loss.csv`` (rows K descending; one column per data rate) and ``tables.md`` with all
of them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cosim.outputs.atomic import atomic_write_text
from cosim.outputs.tables import write_csv
from cosim.sweep.aggregate import METRICS, ConfigStats, Interval
from cosim.sweep.expand import format_value
from cosim.sweep.intervals import few_seeds_note

K_AXIS = "channel.k_factor"
RATE_AXIS = "radio.data_rate_mbps"


INTERVALS = (
    "Mean over seeds [95 % interval: Student t on the logit scale for loss ratio, AUC and ACC, "
    "clipped at 0 for delays; see cosim/sweep/intervals.py]; † marks a mean outside its "
    "interval (seeds so skewed that the logit-scale centre is far from the plain mean)"
)


def cell(interval: Interval, digits: int = 4, scale: float = 1.0) -> str:
    """Markdown text ``mean [low, high]`` (``n/a`` where undefined)."""
    if math.isnan(interval.mean):
        return "n/a"
    mean = f"{interval.mean * scale:.{digits}f}"
    if math.isnan(interval.low):
        return f"{mean} [n/a]"
    mark = "" if interval.low <= interval.mean <= interval.high else "†"
    return f"{mean}{mark} [{interval.low * scale:.{digits}f}, {interval.high * scale:.{digits}f}]"


def heading(title: str, stats: Sequence[ConfigStats], pair: str) -> str:
    """A table file's title, what its cells mean, and a warning for fewer than 5 seeds."""
    n = max((i.n for s in stats for i in s.metrics.values()), default=0)
    note = few_seeds_note(n)
    warning = f"\n\n**Warning: {note}.**" if note else ""
    return f"# {title}\n\n{INTERVALS}; {pair}.{warning}\n"


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines.extend("| " + " | ".join(row) + " |" for row in rows)
    return "\n".join(lines) + "\n"


def generic_columns(stats: Sequence[ConfigStats], axes: Sequence[str]) -> dict[str, Any]:
    """Column table of every configuration: label, reference, axis values, metric statistics."""
    columns: dict[str, Any] = {
        "configuration": np.asarray([s.config.label for s in stats], dtype=object),
        "reference": np.asarray([s.config.reference for s in stats], dtype=object),
    }
    for axis in axes:
        columns[axis] = np.asarray(
            [format_value(s.config.value(axis)) for s in stats], dtype=object
        )
    for metric in METRICS:
        columns[f"{metric}_mean"] = np.asarray([s.metrics[metric].mean for s in stats])
        columns[f"{metric}_ci95"] = np.asarray([s.metrics[metric].half_width for s in stats])
        columns[f"{metric}_low"] = np.asarray([s.metrics[metric].low for s in stats])
        columns[f"{metric}_high"] = np.asarray([s.metrics[metric].high for s in stats])
        columns[f"{metric}_n"] = np.asarray([s.metrics[metric].n for s in stats], dtype=np.int64)
    return columns


def generic_markdown(stats: Sequence[ConfigStats]) -> str:
    """Every configuration and metric, mean [95 % interval] (delays in ms)."""
    header = [
        "configuration",
        "loss ratio",
        "delay mean ms",
        "delay p99 ms",
        "AUC",
        "ACC",
        "detection delay s",
        "seeds",
    ]
    rows = []
    for s in stats:
        m = s.metrics
        rows.append(
            [
                s.config.label,
                cell(m["packet_loss_ratio"]),
                cell(m["delay_mean_s"], 3, 1e3),
                cell(m["delay_p99_s"], 3, 1e3),
                cell(m["auc"]),
                cell(m["acc"]),
                cell(m["detection_delay_s"], 2),
                str(max(i.n for i in m.values())),
            ]
        )
    return markdown(header, rows)


def as_number(value: Any) -> float:
    """An axis value as a float (for sorting and matching); NaN if not numeric."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def rates_of(stats: Sequence[ConfigStats]) -> list[Any]:
    """Data rates of the grid in grid order, or ``[None]`` when the rate is not an axis."""
    grid = [s for s in stats if not s.config.reference]
    if not grid or RATE_AXIS not in dict(grid[0].config.axis_values):
        return [None]
    seen: list[Any] = []
    for s in grid:
        if s.config.value(RATE_AXIS) not in seen:
            seen.append(s.config.value(RATE_AXIS))
    return seen


def at_rate(s: ConfigStats, rate: Any) -> bool:
    """True when ``s`` is at data rate ``rate`` (always, when the rate is not an axis)."""
    if rate is None:
        return True
    return as_number(s.config.value(RATE_AXIS)) == as_number(rate)


def roc_rows(stats: Sequence[ConfigStats], rate: Any) -> list[tuple[str, ConfigStats]]:
    """Rows of a ROC-features table: references, then grid points by K descending."""
    refs = [
        (s.config.reference.replace("_", " "), s)
        for s in stats
        if s.config.reference and at_rate(s, rate)
    ]
    grid = [s for s in stats if not s.config.reference and at_rate(s, rate)]
    grid.sort(key=lambda s: -as_number(s.config.value(K_AXIS)))
    return refs + [(f"K = {format_value(s.config.value(K_AXIS))}", s) for s in grid]


def loss_rows(
    stats: Sequence[ConfigStats], rates: Sequence[Any]
) -> list[tuple[str, list[Interval]]]:
    """Rows K (descending) of the loss table, one interval per rate."""
    grid = [s for s in stats if not s.config.reference]
    ks = sorted({as_number(s.config.value(K_AXIS)) for s in grid}, reverse=True)
    rows = []
    for k in ks:
        found = []
        for rate in rates:
            match = [s for s in grid if as_number(s.config.value(K_AXIS)) == k and at_rate(s, rate)]
            found.append(
                match[0].metrics["packet_loss_ratio"] if match else Interval(math.nan, math.nan, 0)
            )
        rows.append((f"{k:g}", found))
    return rows


def rate_name(rate: Any) -> str:
    """``18 Mbps`` (or ``base rate`` when the rate is not an axis)."""
    return "base rate" if rate is None else f"{as_number(rate):g} Mbps"


def write_paper_tables(stats: Sequence[ConfigStats], out_dir: Path, pair: str) -> list[Path]:
    """The paper-layout CSVs; returns them and writes ``tables.md``."""
    written: list[Path] = []
    rates = rates_of(stats)
    parts = [heading("Sweep tables", stats, pair)]
    for rate in rates:
        rows = roc_rows(stats, rate)
        name = "table_roc.csv" if rate is None else f"table_roc_{as_number(rate):g}mbps.csv"
        columns = {
            "row": np.asarray([r for r, _ in rows], dtype=object),
            "auc_mean": np.asarray([s.metrics["auc"].mean for _, s in rows]),
            "auc_ci95": np.asarray([s.metrics["auc"].half_width for _, s in rows]),
            "auc_low": np.asarray([s.metrics["auc"].low for _, s in rows]),
            "auc_high": np.asarray([s.metrics["auc"].high for _, s in rows]),
            "acc_mean": np.asarray([s.metrics["acc"].mean for _, s in rows]),
            "acc_ci95": np.asarray([s.metrics["acc"].half_width for _, s in rows]),
            "acc_low": np.asarray([s.metrics["acc"].low for _, s in rows]),
            "acc_high": np.asarray([s.metrics["acc"].high for _, s in rows]),
            "n": np.asarray([s.metrics["auc"].n for _, s in rows], dtype=np.int64),
        }
        write_csv(out_dir / name, columns)
        written.append(out_dir / name)
        parts.append(f"\n## ROC features: data rate = {rate_name(rate)}\n\n")
        parts.append(
            markdown(
                ["K-factor", "AUC", "ACC"],
                [[r, cell(s.metrics["auc"]), cell(s.metrics["acc"])] for r, s in rows],
            )
        )
    loss = loss_rows(stats, rates)
    columns = {"k_factor": np.asarray([r for r, _ in loss], dtype=object)}
    for j, rate in enumerate(rates):
        tag = "" if rate is None else f"_{as_number(rate):g}mbps"
        columns[f"loss{tag}_mean"] = np.asarray([v[j].mean for _, v in loss])
        columns[f"loss{tag}_ci95"] = np.asarray([v[j].half_width for _, v in loss])
        columns[f"loss{tag}_low"] = np.asarray([v[j].low for _, v in loss])
        columns[f"loss{tag}_high"] = np.asarray([v[j].high for _, v in loss])
    write_csv(out_dir / "table_loss.csv", columns)
    written.append(out_dir / "table_loss.csv")
    parts.append("\n## Packet loss ratio\n\n")
    parts.append(
        markdown(
            ["K-factor", *(f"loss ratio ({rate_name(r)})" for r in rates)],
            [[r, *(cell(i) for i in v)] for r, v in loss],
        )
    )
    atomic_write_text(out_dir / "tables.md", "".join(parts))
    written.append(out_dir / "tables.md")
    return written


def write_tables(
    stats: Sequence[ConfigStats], axes: Sequence[str], out_dir: Path, pair: str
) -> list[Path]:
    """Write every table of a sweep into ``out_dir``; returns the files written."""
    write_csv(out_dir / "aggregate.csv", generic_columns(stats, axes))
    head = heading("Sweep aggregate", stats, pair) + "\n"
    atomic_write_text(out_dir / "aggregate.md", head + generic_markdown(stats))
    written = [out_dir / "aggregate.csv", out_dir / "aggregate.md"]
    if K_AXIS in axes:
        written.extend(write_paper_tables(stats, out_dir, pair))
    return written
