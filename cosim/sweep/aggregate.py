"""Aggregate a sweep: per-run metrics from ``summary.json``, mean and 95 % CI over seeds.

The intervals are those of :mod:`cosim.sweep.intervals` (Student's t on the logit scale for
proportions, clipped at 0 for delays). With ``n = 1`` no spread is estimable: the bounds are
NaN (an empty cell in the CSV, "n/a" in Markdown), never the mean. Missing metrics (awareness
off, a pair with one class only, a vehicle that never crossed the threshold) are left out of
``n``; fewer than five seeds log a warning.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.errors import CosimError
from cosim.sweep.expand import Configuration, PlannedRun, SweepPlan
from cosim.sweep.intervals import CONFIDENCE, Interval, few_seeds_note, mean_ci, metric_ci
from cosim.sweep.task import SUMMARY

__all__ = [
    "CONFIDENCE",
    "METRICS",
    "ConfigStats",
    "Interval",
    "MissingRunError",
    "aggregate",
    "mean_ci",
    "read_summary",
    "run_metrics",
]
logger = logging.getLogger(__name__)
METRICS = (
    "packet_loss_ratio",
    "delay_mean_s",
    "delay_p99_s",
    "auc",
    "acc",
    "detection_delay_s",
)


class MissingRunError(CosimError):
    """A run the plan lists has no ``summary.json`` (the sweep is incomplete)."""


def as_float(value: Any) -> float:
    """A summary value as float (None → NaN)."""
    return math.nan if value is None else float(value)


def run_metrics(summary: Mapping[str, Any], observer: str, observed: str) -> dict[str, float]:
    """The aggregated metrics of one run: the ``observed → observer`` link and detection pair.

    Parameters
    ----------
    summary : mapping
        A run's ``summary.json`` content.
    observer, observed : str
        Vehicle names: the observer's model of the observed vehicle, fed by the frames the
        observed vehicle sends to the observer.
    """
    out = dict.fromkeys(METRICS, math.nan)
    for link in summary.get("links", []):
        if link.get("sender") == observed and link.get("receiver") == observer:
            out["packet_loss_ratio"] = as_float(link.get("packet_loss_ratio"))
            delay = link.get("delay_s") or {}
            out["delay_mean_s"] = as_float(delay.get("mean"))
            out["delay_p99_s"] = as_float(delay.get("p99"))
    for pair in summary.get("detection", []):
        if pair.get("observer") == observer and pair.get("observed") == observed:
            for key in ("auc", "acc", "detection_delay_s"):
                out[key] = as_float(pair.get(key))
    return out


@dataclass(frozen=True)
class ConfigStats:
    """A configuration and the interval of every metric over its seeds."""

    config: Configuration
    metrics: Mapping[str, Interval]


def read_summary(run_dir: Path) -> dict[str, Any]:
    """A run's ``summary.json``; :class:`MissingRunError` if the run is not finished."""
    path = run_dir / SUMMARY
    try:
        data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MissingRunError(f"{path}: missing, the run has not finished") from None
    return data


def aggregate(plan: SweepPlan, runs_dir: Path) -> list[ConfigStats]:
    """Mean and CI over seeds of every metric, per configuration, in plan order."""
    by_config: dict[str, list[PlannedRun]] = {}
    for run in plan.runs:
        by_config.setdefault(run.config.label, []).append(run)
    spec = plan.spec
    out = []
    for config in plan.configurations:
        rows = [
            run_metrics(read_summary(runs_dir / run.dir_name), spec.observer, spec.observed)
            for run in by_config.get(config.label, [])
        ]
        metrics = {m: metric_ci(m, [row[m] for row in rows]) for m in METRICS}
        out.append(ConfigStats(config, metrics))
    note = few_seeds_note(len(spec.seeds))
    if note:
        logger.warning("%s: %s; use [sweep] seeds ≥ 5 for tables to quote", spec.name, note)
    return out
