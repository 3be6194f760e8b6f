"""The paper's printed tables and the K-factor facts the reproduction report compares with."""

from __future__ import annotations

import math

from channel.fading import effective_k_factor

PAPER_AUC = {
    18: {"no loss": 0.9039, 3.0: 0.86665, 2.6: 0.8444, 1.8: 0.7788, 0.0: 0.7059},
    27: {"no loss": 0.9039, 3.0: 0.8653, 2.6: 0.8409, 1.8: 0.7743, 0.0: 0.6994},
}
PAPER_ACC = {
    18: {"no loss": 0.9826, 3.0: 0.9814, 2.6: 0.9814, 1.8: 0.9764, 0.0: 0.9764},
    27: {"no loss": 0.9826, 3.0: 0.9801, 2.6: 0.9777, 1.8: 0.9764, 0.0: 0.9764},
}
PAPER_PLR = {
    18: {3.0: 0.0025, 2.6: 0.0037, 1.8: 0.0099, 0.0: 0.0310},
    27: {3.0: 0.0037, 2.6: 0.0074, 1.8: 0.0160, 0.0: 0.0410},
}
"""The paper's Tables (ROC features at 18 and 27 Mbps; packet-loss ratio), as printed."""

K_VALUES = (3.0, 2.6, 1.8, 0.0)
RATES = (18, 27)
CONVENTIONS = ("linear", "db", "amplitude")
MECHANISMS = ("hold", "drop", "zero", "zero_observation")


def effective_k(k: float, convention: str) -> float:
    """K_eff of ``k`` read in ``convention`` (:func:`channel.fading.effective_k_factor`)."""
    return float(effective_k_factor(k, convention))


def deep_fade_ratio_bound(convention: str) -> float:
    """Largest K = 0 / K = 3 loss ratio i.i.d. Rician fading gives a threshold receiver."""
    k0, k3 = effective_k(0.0, convention), effective_k(3.0, convention)
    return (k0 + 1.0) * math.exp(-k0) / ((k3 + 1.0) * math.exp(-k3))
