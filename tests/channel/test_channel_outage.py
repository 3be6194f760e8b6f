"""Threshold reception over Friis + fading: Monte-Carlo loss ratio against closed forms.

For a mean received power P̄ = S(rate) + margin, the threshold model loses a frame iff
ζ < g = 10^(−margin/10), so the loss ratio is the fading CDF at g:

- Rician K: ``1 − Q1(√(2K), √(2(K+1)g)) = ncx2.cdf(2(K+1)g, 2, 2K)``;
- Nakagami m: ``gammainc(m, m g)``.

Each case is a full pipeline run: the Friis distance giving that margin at that rate, one
``Channel.rx_power_dbm`` call for N links, one ``ThresholdReception.decide`` call. The check is
|p̂ − p| < 4.5 σ with σ = √(p(1 − p)/N): a correct model fails one case with probability
6.8e-6, all 160 cases together with < 1.1e-3 (and the seeds are fixed). N = 200 000, and
1 000 000 at the 20 dB margin so that even the Rician K = 3 tail (p = 2.07e-3) gives ≈ 2 000
losses (tolerance ±10 %).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import special, stats

from channel.fading import NakagamiFading, RayleighFading, RicianFading
from channel.link import Channel
from channel.path_loss import FriisPathLoss, free_space_gain_at_1m_db
from channel.protocols import FadingModel, LossCause
from channel.rates import rate
from channel.reception import ThresholdReception

F_HZ = 5.9e9
TX_DBM = 20.0
K_FACTORS = [0.0, 1.8, 2.6, 3.0]
NAKAGAMI_M = [1.0, 1.704, 2.090, 2.286]  # (K+1)²/(2K+1) for the K above
RATES_MBPS = [3.0, 9.0, 18.0, 27.0]
MARGINS_DB = [-5.0, 0.0, 5.0, 10.0, 20.0]
Z = 4.5


def rician_outage(k: float, margin_db: float) -> float:
    g = 10 ** (-margin_db / 10)
    return float(stats.ncx2.cdf(2 * (k + 1) * g, 2, 2 * k))


def nakagami_outage(m: float, margin_db: float) -> float:
    return float(special.gammainc(m, m * 10 ** (-margin_db / 10)))


def distance_for_margin_m(rate_mbps: float, margin_db: float) -> float:
    """Friis (α = 2) distance at which the mean received power is sensitivity + margin."""
    mean_rx_dbm = rate(rate_mbps).sensitivity_dbm + margin_db
    return 10 ** ((TX_DBM + free_space_gain_at_1m_db(F_HZ) - mean_rx_dbm) / 20)


def monte_carlo_loss(
    fading: FadingModel, rate_mbps: float, distance_m: float, n: int, seed: int
) -> float:
    rng = np.random.default_rng(seed)
    channel = Channel(FriisPathLoss(), fading, ThresholdReception())
    rx_dbm = channel.rx_power_dbm(TX_DBM, np.full(n, distance_m), F_HZ, rng)
    outcome = channel.decide(rx_dbm, np.zeros(n), rate_mbps, 74, rng)
    lost = ~outcome.decoded
    assert np.all(outcome.cause[lost] == LossCause.PRO)
    return float(lost.mean())


def draws_for(margin_db: float) -> int:
    return 1_000_000 if margin_db >= 20.0 else 200_000


def assert_binomial_match(observed: float, expected: float, n: int) -> None:
    sigma = math.sqrt(expected * (1 - expected) / n)
    assert abs(observed - expected) < Z * sigma, (observed, expected, sigma)


# Reference table (80211p-and-channel.md): margin → (Rician, Nakagami) per K row.
REFERENCE_TABLE = {
    0.0: {0: (0.632, 0.632), 5: (0.271, 0.271), 10: (0.0952, 0.0952), 20: (9.95e-3, 9.95e-3)},
    1.8: {0: (0.589, 0.602), 5: (0.182, 0.162), 10: (0.0509, 0.0284), 20: (4.68e-3, 6.18e-4)},
    2.6: {0: (0.577, 0.592), 5: (0.146, 0.125), 10: (0.0339, 0.0151), 20: (2.75e-3, 1.40e-4)},
    3.0: {0: (0.573, 0.588), 5: (0.131, 0.110), 10: (0.0276, 0.0111), 20: (2.07e-3, 6.6e-5)},
}


@pytest.mark.parametrize(("k", "m"), list(zip(K_FACTORS, NAKAGAMI_M, strict=True)))
def test_closed_forms_reproduce_the_reference_table(k: float, m: float) -> None:
    for margin, (rice, nak) in REFERENCE_TABLE[k].items():
        assert rician_outage(k, margin) == pytest.approx(rice, rel=6e-3)
        assert nakagami_outage(m, margin) == pytest.approx(nak, rel=6e-3)
        g = 10 ** (-margin / 10)
        alias = stats.rice.cdf(math.sqrt(g), b=math.sqrt(2 * k), scale=1 / math.sqrt(2 * (k + 1)))
        assert alias == pytest.approx(rician_outage(k, margin), rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("rate_mbps", RATES_MBPS)
@pytest.mark.parametrize("k", K_FACTORS)
def test_rician_threshold_loss_ratio_matches_marcum_q(k: float, rate_mbps: float) -> None:
    for i, margin in enumerate(MARGINS_DB):
        n = draws_for(margin)
        d = distance_for_margin_m(rate_mbps, margin)
        seed = 1000 + 10 * RATES_MBPS.index(rate_mbps) + i
        observed = monte_carlo_loss(RicianFading(k_factor=k), rate_mbps, d, n, seed=seed)
        assert_binomial_match(observed, rician_outage(k, margin), n)


@pytest.mark.parametrize("rate_mbps", RATES_MBPS)
@pytest.mark.parametrize("m", NAKAGAMI_M)
def test_nakagami_threshold_loss_ratio_matches_gammainc(m: float, rate_mbps: float) -> None:
    for i, margin in enumerate(MARGINS_DB):
        n = draws_for(margin)
        d = distance_for_margin_m(rate_mbps, margin)
        seed = 2000 + 10 * RATES_MBPS.index(rate_mbps) + i
        observed = monte_carlo_loss(NakagamiFading(m=m), rate_mbps, d, n, seed=seed)
        assert_binomial_match(observed, nakagami_outage(m, margin), n)


def test_nakagami_approximation_would_fail_the_rician_tail() -> None:
    n = 1_000_000
    d = distance_for_margin_m(3.0, 20.0)
    observed = monte_carlo_loss(RicianFading(k_factor=3.0), 3.0, d, n, seed=7)
    approx = nakagami_outage(2.286, 20.0)
    assert observed > 10 * approx
    assert_binomial_match(observed, rician_outage(3.0, 20.0), n)


@pytest.mark.parametrize("margin_db", [5.0, 10.0, 20.0])
def test_loss_ratio_strictly_decreases_with_k(margin_db: float) -> None:
    n = draws_for(margin_db)
    d = distance_for_margin_m(9.0, margin_db)
    losses = [monte_carlo_loss(RicianFading(k_factor=k), 9.0, d, n, seed=31) for k in K_FACTORS]
    assert all(a > b for a, b in itertools.pairwise(losses)), losses


def test_loss_ratio_increases_with_rate_at_fixed_distance() -> None:
    # 20 dB above the 3 Mbps sensitivity: margins 20 / 15 / 8 / 3 dB at 3 / 9 / 18 / 27 Mbps.
    d = distance_for_margin_m(3.0, 20.0)
    n = 200_000
    losses = [monte_carlo_loss(RicianFading(k_factor=3.0), r, d, n, seed=41) for r in RATES_MBPS]
    assert all(a < b for a, b in itertools.pairwise(losses)), losses
    for r, observed in zip(RATES_MBPS, losses, strict=True):
        margin = 20.0 - (rate(r).sensitivity_dbm - rate(3.0).sensitivity_dbm)
        assert_binomial_match(observed, rician_outage(3.0, margin), n)


@pytest.mark.parametrize("margin_db", MARGINS_DB)
def test_rayleigh_rician_k0_and_nakagami_m1_share_one_closed_form(margin_db: float) -> None:
    g = 10 ** (-margin_db / 10)
    expected = -math.expm1(-g)
    assert rician_outage(0.0, margin_db) == pytest.approx(expected, rel=1e-12)
    assert nakagami_outage(1.0, margin_db) == pytest.approx(expected, rel=1e-12)
    n = draws_for(margin_db)
    d = distance_for_margin_m(18.0, margin_db)
    models: list[FadingModel] = [RayleighFading(), RicianFading(k_factor=0.0), NakagamiFading()]
    for seed, fading in enumerate(models):
        assert_binomial_match(monte_carlo_loss(fading, 18.0, d, n, seed=seed), expected, n)
