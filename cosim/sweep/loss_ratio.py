"""Intervals on packet-loss ratios pooled over runs, and on the ratio of two of them."""

from __future__ import annotations

import math

from scipy import stats


def loss_interval(lost: int, sent: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper–Pearson) binomial interval on the loss ratio ``lost / sent``.

    The frames of a configuration are pooled over its seeds; the interval stays in [0, 1]
    (a Poisson interval on the count would not at 20 % loss).
    """
    alpha = 1.0 - confidence
    low = 0.0 if lost == 0 else float(stats.beta.ppf(alpha / 2, lost, sent - lost + 1))
    high = 1.0 if lost == sent else float(stats.beta.ppf(1 - alpha / 2, lost + 1, sent - lost))
    return low, high


def ratio_interval(
    lost_a: int, sent_a: int, lost_b: int, sent_b: int, confidence: float = 0.95
) -> tuple[float, float, float]:
    """Ratio of two loss ratios and its 95 % interval (Katz log method); NaN without losses."""
    if lost_a == 0 or lost_b == 0:
        return math.nan, math.nan, math.nan
    ratio = (lost_a / sent_a) / (lost_b / sent_b)
    se = math.sqrt(1 / lost_a - 1 / sent_a + 1 / lost_b - 1 / sent_b)
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    return ratio, ratio * math.exp(-z * se), ratio * math.exp(z * se)
