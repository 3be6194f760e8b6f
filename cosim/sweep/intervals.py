"""Confidence intervals over seeds that respect each metric's range: the one home for them.

Every sweep table and figure shows the mean over seeds and a 95 % interval from here:

- a **proportion** (packet-loss ratio, AUC, ACC; in [0, 1]): Student's t on the logit scale,
  ``expit(mean(logit x) ± t_{0.975, n-1} · s_logit / √n)``, with ``x`` clipped to
  [:data:`LOGIT_EPS`, 1 − :data:`LOGIT_EPS`] first. The interval stays inside (0, 1) for any
  number of seeds (a plain t-interval over 2 seeds gave AUC −0.07…1.56). When every seed has the
  same value the interval is that value.
- a **non-negative** quantity (delays): Student's t, ``mean ± t · s / √n``, its lower end
  clipped at 0.

The point estimate is the arithmetic mean of the seeds in both cases (the logit interval is
centred on the logit mean, so with very spread seeds it may lie to one side of it). With
``n = 1`` no spread is estimable: the bounds are NaN, never the mean itself. Fewer than
:data:`FEW_SEEDS` seeds make wide intervals that lean on normality of a handful of values:
:func:`few_seeds_note` gives the warning the tables and figures show.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import special, stats

CONFIDENCE = 0.95
LOGIT_EPS = 1e-6
"""Proportions are clipped to [ε, 1 − ε] before the logit (0 and 1 have none)."""
FEW_SEEDS = 5
"""Below this many seeds the tables and figures warn that the intervals are rough."""
PROPORTIONS = frozenset({"packet_loss_ratio", "auc", "acc"})
"""Metrics in [0, 1]: logit-scale intervals; every other metric is non-negative."""


@dataclass(frozen=True)
class Interval:
    """Mean over seeds and the half-width of a symmetric confidence interval, or its bounds.

    Attributes
    ----------
    mean : float
        Arithmetic mean of the seeds that have the metric; NaN when none has.
    half_width : float
        ``t_{(1+c)/2, n-1} s/√n`` of a symmetric interval; for a bounded one (``bounds``
        given) half its width, ``(high - low) / 2``. NaN for ``n < 2``.
    n : int
        Seeds that have the metric.
    bounds : tuple of float, optional
        ``(low, high)`` when the interval is not ``mean ± half_width``.
    """

    mean: float
    half_width: float
    n: int
    bounds: tuple[float, float] | None = None

    @property
    def low(self) -> float:
        """Lower end of the interval (NaN for ``n < 2``)."""
        return self.mean - self.half_width if self.bounds is None else self.bounds[0]

    @property
    def high(self) -> float:
        """Upper end of the interval (NaN for ``n < 2``)."""
        return self.mean + self.half_width if self.bounds is None else self.bounds[1]


def finite(values: Sequence[float]) -> NDArray[np.float64]:
    """The finite entries of ``values`` (NaN marks a seed without the metric)."""
    data = np.asarray(values, dtype=float)
    return data[np.isfinite(data)]


def t_quantile(n: int, confidence: float) -> float:
    """Two-sided Student-t quantile ``t_{(1+c)/2, n-1}``."""
    return float(stats.t.ppf(0.5 + confidence / 2.0, df=n - 1))


def mean_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval:
    """Mean and Student-t confidence half-width of the finite ``values`` (unbounded scale).

    Parameters
    ----------
    values : sequence of float, shape (n,)
        One value per seed; NaN entries are ignored.
    confidence : float
        Two-sided confidence level in (0, 1).
    """
    data = finite(values)
    n = int(data.size)
    if n == 0:
        return Interval(math.nan, math.nan, 0)
    mean = float(data.mean())
    if n == 1:
        return Interval(mean, math.nan, 1)
    return Interval(mean, t_quantile(n, confidence) * float(data.std(ddof=1)) / math.sqrt(n), n)


def nonnegative_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval:
    """:func:`mean_ci` with the lower end clipped at 0 (delays, counts)."""
    plain = mean_ci(values, confidence)
    if plain.n < 2 or plain.low >= 0.0:
        return plain
    low, high = 0.0, plain.high
    return Interval(plain.mean, (high - low) / 2.0, plain.n, (low, high))


def logit_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval:
    """Mean and the back-transformed Student-t interval of ``logit(values)`` (proportions).

    Parameters
    ----------
    values : sequence of float, shape (n,)
        One proportion in [0, 1] per seed; NaN entries are ignored.
    confidence : float
        Two-sided confidence level in (0, 1).
    """
    data = finite(values)
    n = int(data.size)
    if n == 0:
        return Interval(math.nan, math.nan, 0)
    mean = float(data.mean())
    if n == 1:
        return Interval(mean, math.nan, 1)
    if np.all(data == data[0]):
        return Interval(mean, 0.0, n, (mean, mean))
    z = special.logit(np.clip(data, LOGIT_EPS, 1.0 - LOGIT_EPS))
    half = t_quantile(n, confidence) * float(z.std(ddof=1)) / math.sqrt(n)
    low, high = (float(special.expit(z.mean() + sign * half)) for sign in (-1.0, 1.0))
    return Interval(mean, (high - low) / 2.0, n, (low, high))


def metric_ci(metric: str, values: Sequence[float], confidence: float = CONFIDENCE) -> Interval:
    """The interval of ``metric`` over seeds: logit scale for proportions, else clipped at 0."""
    if metric in PROPORTIONS:
        return logit_ci(values, confidence)
    return nonnegative_ci(values, confidence)


def few_seeds_note(n: int) -> str:
    """A warning for intervals over ``n`` < :data:`FEW_SEEDS` seeds, else ``""``."""
    if n >= FEW_SEEDS:
        return ""
    if n < 2:
        return f"{n} seed: no interval"
    return f"only {n} seeds (< {FEW_SEEDS}): intervals are wide and rough"
