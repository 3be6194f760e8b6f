"""Aggregate a sweep: per-run metrics from ``summary.json``, mean and 95 % CI over seeds.

The confidence interval of a mean over ``n`` seeds is Student's t:
``mean ± t_{0.975, n-1} · s / √n`` with ``s`` the sample standard deviation (``ddof = 1``).
With ``n = 1`` no spread is estimable: the half-width is NaN (an empty cell in the CSV, "n/a"
in Markdown), never zero. Missing metrics (awareness off, a pair with one class only, a vehicle
that never crossed the threshold) are left out of ``n``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from cosim.errors import CosimError
from cosim.sweep.expand import Configuration, PlannedRun, SweepPlan
from cosim.sweep.task import SUMMARY

CONFIDENCE = 0.95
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


@dataclass(frozen=True)
class Interval:
    """Mean over seeds and the half-width of its confidence interval.

    Attributes
    ----------
    mean : float
        NaN when no seed has the metric.
    half_width : float
        ``t_{(1+c)/2, n-1} s/√n``; NaN for ``n < 2``.
    n : int
        Seeds that have the metric.
    """

    mean: float
    half_width: float
    n: int

    @property
    def low(self) -> float:
        """Lower end of the interval."""
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        """Upper end of the interval."""
        return self.mean + self.half_width


def mean_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval:
    """Mean and Student-t confidence half-width of the finite ``values``.

    Parameters
    ----------
    values : sequence of float, shape (n,)
        One value per seed; NaN entries are ignored.
    confidence : float
        Two-sided confidence level in (0, 1).
    """
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    n = int(data.size)
    if n == 0:
        return Interval(math.nan, math.nan, 0)
    mean = float(data.mean())
    if n == 1:
        return Interval(mean, math.nan, 1)
    t = float(stats.t.ppf(0.5 + confidence / 2.0, df=n - 1))
    return Interval(mean, t * float(data.std(ddof=1)) / math.sqrt(n), n)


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
        metrics = {m: mean_ci([row[m] for row in rows]) for m in METRICS}
        out.append(ConfigStats(config, metrics))
    return out
