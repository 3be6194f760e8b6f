"""K-factor conventions (channel.k_convention): each against its closed-form outage.

For Rician power ζ with linear K_eff, 2(K_eff+1)ζ ~ χ'²(2, 2K_eff), so the outage at g is
P(ζ < g) = 1 − Q₁(√(2K_eff), √(2(K_eff+1)g)). A convention only changes K_eff; E[ζ] = 1 always.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from channel.errors import ChannelParameterError
from channel.fading import RicianFading, effective_k_factor

N = 200_000
Z = 4.5


@pytest.mark.parametrize(
    ("k", "convention", "k_eff"),
    [(3.0, "linear", 3.0), (3.0, "db", 10**0.3), (3.0, "amplitude", 9.0), (-3.0, "db", 10**-0.3)],
)
def test_outage_matches_marcum_q(k: float, convention: str, k_eff: float) -> None:
    assert effective_k_factor(k, convention) == pytest.approx(k_eff)
    zeta = RicianFading(k_factor=k, k_convention=convention).power_gain(
        np.random.default_rng(17), N
    )
    assert abs(zeta.mean() - 1.0) < Z * zeta.std() / math.sqrt(N)
    for g in (0.05, 0.1, 0.3, 0.6):
        p = float(stats.ncx2.cdf(2 * (k_eff + 1) * g, 2, 2 * k_eff))
        assert abs(np.mean(zeta < g) - p) < Z * math.sqrt(p * (1 - p) / N)


def test_conventions_disagree_where_they_should() -> None:
    """3 read as dB (K = 2.0) and as amplitude (K = 9) give outages far apart at −10 dB."""
    out = {
        c: float(stats.ncx2.cdf(2 * (k + 1) * 0.1, 2, 2 * k))
        for c, k in (("db", effective_k_factor(3, "db")), ("amplitude", 9.0))
    }
    assert out["db"] > 3 * out["amplitude"]


def test_bad_convention_and_negative_linear_k() -> None:
    with pytest.raises(ChannelParameterError, match="k_convention"):
        RicianFading(k_convention="ratio")
    with pytest.raises(ChannelParameterError, match="k_factor"):
        RicianFading(k_factor=-1.0, k_convention="amplitude")


PAPER_K = (3.0, 2.6, 1.8, 0.0)
PAPER_LOSS = {18: (0.0025, 0.0037, 0.0099, 0.0310), 27: (0.0037, 0.0074, 0.0160, 0.0410)}
"""The paper's packet-loss table (docs/results.md), per data rate, for K = 3, 2.6, 1.8, 0."""


def outage(k_eff: float, margin_db: float) -> float:
    g = 10 ** (-margin_db / 10)
    return float(stats.ncx2.cdf(2 * (k_eff + 1) * g, 2, 2 * k_eff)) if k_eff else 1 - math.exp(-g)


def worst_factor(convention: str, margins_db: dict[int, float]) -> float:
    """Largest factor between i.i.d. Rician outage and the paper's loss over its rows."""
    worst = 1.0
    for rate, margin in margins_db.items():
        for k, paper in zip(PAPER_K, PAPER_LOSS[rate], strict=True):
            ratio = outage(effective_k_factor(k, convention), margin) / paper
            worst = max(worst, ratio, 1 / ratio)
    return worst


@pytest.mark.parametrize(
    ("convention", "margin_18_db", "expected_worst"), [("linear", 19.12, 2.5), ("db", 20.18, 4.4),
                                                       ("amplitude", 12.51, 7.7)]
)  # fmt: skip
def test_no_convention_fits_the_paper_loss_table(
    convention: str, margin_18_db: float, expected_worst: float
) -> None:
    """One geometry: the 27 Mbps margin is 5 dB under the 18 Mbps one (−73 / −68 dBm).

    ``margin_18_db`` is the least-squares fit in log loss (docs/results.md); no margin does
    better than a factor 2 on every row, whatever the convention.
    """
    best = worst_factor(convention, {18: margin_18_db, 27: margin_18_db - 5.0})
    assert best == pytest.approx(expected_worst, abs=0.06)
    scan = [worst_factor(convention, {18: m, 27: m - 5.0}) for m in np.arange(5.0, 30.0, 0.05)]
    assert min(scan) > 2.0
