"""Correlated mobile-to-mobile fading against its closed forms (Akki–Haber, Clarke, Rician).

Links are 100 transmitters × 200 receivers (20 000 independent links), each updated at t = 0 and
at t = τ; statistics over links are independent, so tolerances are Z standard errors of the
estimator (Z = 4.5: a false alarm below 10⁻⁵ per assertion).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.special import j0

from channel.correlated_fading import (
    CorrelatedRayleighFading,
    CorrelatedRicianFading,
    m2m_autocorrelation,
)
from channel.link_state import LinkState
from channel.path_loss import SPEED_OF_LIGHT_MPS
from channel.stages import LinkBatch

F_HZ = 5.9e9
N_TX, N_RX = 100, 200
N = N_TX * N_RX
Z = 4.5
V_TX, V_RX = 30.0, 20.0
F1, F2 = V_TX * F_HZ / SPEED_OF_LIGHT_MPS, V_RX * F_HZ / SPEED_OF_LIGHT_MPS
F_MAX = max(F1, F2)
RX_KEYS = np.arange(1000, 1000 + N_RX, dtype=np.int64)


def batch(tx_key: int, time_s: float, distance_m: float = 80.0) -> LinkBatch:
    return LinkBatch(
        time_s=time_s,
        tx_key=tx_key,
        rx_keys=RX_KEYS,
        distance_m=np.full(N_RX, distance_m),
        tx_speed_mps=V_TX,
        rx_speed_mps=np.full(N_RX, V_RX),
        tx_position_m=np.zeros(2),
        rx_position_m=np.zeros((N_RX, 2)),
        freq_hz=F_HZ,
        tx_travelled_m=0.0,
        rx_travelled_m=np.zeros(N_RX),
    )


def run(model: object, times_s: list[float], seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """ζ (len(times), N) and the diffuse gains g (len(times), N) at each update."""
    state = LinkState(model.state_fields, seed, 0)  # type: ignore[attr-defined]
    zeta = np.empty((len(times_s), N))
    g = np.empty((len(times_s), N), dtype=complex)
    for tx in range(N_TX):
        cols = slice(tx * N_RX, (tx + 1) * N_RX)
        for k, t in enumerate(times_s):
            links = batch(tx, t)
            zeta[k, cols] = model.link_power_gain(links, state.rows(tx, RX_KEYS))  # type: ignore[attr-defined]
            values = state.rows(tx, RX_KEYS).values  # peek: the stored diffuse gain
            g[k, cols] = values[0] + 1j * values[1]
    return zeta, g


def corr_and_se(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Sample correlation over all links and its standard error from the spread over the
    transmitters' batches of links (independent batches of 200)."""
    r = float(np.corrcoef(x, y)[0, 1])
    per_tx = [
        np.corrcoef(a, b)[0, 1]
        for a, b in zip(x.reshape(N_TX, -1), y.reshape(N_TX, -1), strict=True)
    ]
    return r, float(np.std(per_tx, ddof=1)) / math.sqrt(N_TX)


def complex_corr_se(rho: float, n: int) -> float:
    """Standard error of Re(mean(g₁ g₀*)) for unit CN(0,1) pairs with correlation ρ."""
    return math.sqrt((1.0 + rho * rho) / (2.0 * n))


@pytest.mark.parametrize("lag", [0.1, 0.5, 1.0, 2.0])
def test_complex_autocorrelation_is_akki_haber(lag: float) -> None:
    tau = lag / F_MAX
    _, g = run(CorrelatedRayleighFading(), [0.0, tau])
    r = complex(np.mean(g[1] * np.conj(g[0])))
    expected = float(j0(2 * np.pi * F1 * tau) * j0(2 * np.pi * F2 * tau))
    se = complex_corr_se(expected, N)
    assert abs(r.real - expected) < Z * se
    assert abs(r.imag) < Z * math.sqrt(1 / (2 * N))
    assert m2m_autocorrelation(tau, F1, F2) == pytest.approx(expected)


@pytest.mark.parametrize("lag", [0.1, 0.5, 1.0, 2.0])
def test_doppler_override_is_clarke(lag: float) -> None:
    fd = 50.0
    tau = lag / fd
    _, g = run(CorrelatedRayleighFading(doppler_hz=fd), [0.0, tau])
    r = float(np.mean(g[1] * np.conj(g[0])).real)
    expected = float(j0(2 * np.pi * fd * tau))
    assert abs(r - expected) < Z * complex_corr_se(expected, N)


@pytest.mark.parametrize("lag", [0.1, 0.5, 1.0])
def test_rayleigh_power_autocorrelation_is_r_squared(lag: float) -> None:
    tau = lag / F_MAX
    zeta, _ = run(CorrelatedRayleighFading(), [0.0, tau])
    r, se = corr_and_se(zeta[0], zeta[1])
    expected = float(m2m_autocorrelation(tau, F1, F2) ** 2)
    assert se < 0.012
    assert abs(r - expected) < Z * se


@pytest.mark.parametrize(("k", "lag"), [(3.0, 0.3), (3.0, 1.0), (10.0, 0.5)])
def test_rician_power_autocorrelation_closed_form(k: float, lag: float) -> None:
    tau = lag / F_MAX
    zeta, _ = run(CorrelatedRicianFading(k_factor=k), [0.0, tau])
    rho = float(m2m_autocorrelation(tau, F1, F2))
    expected = (2 * k * rho + rho * rho) / (2 * k + 1)  # LOS phase fixed (distance unchanged)
    r, se = corr_and_se(zeta[0], zeta[1])
    assert se < 0.012
    assert abs(r - expected) < Z * se


@pytest.mark.parametrize("k", [0.0, 3.0, 10.0])
def test_marginal_cdf_after_conditional_steps(k: float) -> None:
    """After three conditional draws ζ is still exactly non-central χ² (Marcum Q) / Exp(1)."""
    taus = np.cumsum([0.0, 0.3 / F_MAX, 0.05 / F_MAX, 1.7 / F_MAX]).tolist()
    model = CorrelatedRicianFading(k_factor=k) if k else CorrelatedRayleighFading()
    zeta, _ = run(model, taus)
    last = zeta[-1]
    for g in (0.05, 0.2, 0.5, 1.0, 2.0):
        if k:
            # 2(K+1)ζ ~ χ'²(2, 2K): P(ζ < g) = 1 − Q1(√(2K), √(2(K+1)g))
            p = float(stats.ncx2.cdf(2 * (k + 1) * g, 2, 2 * k))
        else:
            p = float(stats.gamma.cdf(g, 1.0))
        observed = float(np.mean(last < g))
        assert abs(observed - p) < Z * math.sqrt(p * (1 - p) / N)
    assert abs(last.mean() - 1.0) < Z * last.std() / math.sqrt(N)


def test_iid_limit_at_large_lag() -> None:
    tau = 200.0 / F_MAX
    zeta, g = run(CorrelatedRicianFading(k_factor=3.0), [0.0, tau])
    rho = float(m2m_autocorrelation(tau, F1, F2))
    assert abs(rho) < 0.01
    assert abs(np.mean(g[1] * np.conj(g[0])).real) < Z * complex_corr_se(0, N) + abs(rho)
    r, se = corr_and_se(zeta[0], zeta[1])
    assert abs(r) < Z * se + abs(rho)


def test_first_order_markov_over_two_steps() -> None:
    """Over two steps the process gives R(τ₁)R(τ₂), not R(τ₁+τ₂) (documented approximation)."""
    t1, t2 = 0.4 / F_MAX, 0.7 / F_MAX
    _, g = run(CorrelatedRayleighFading(), [0.0, t1, t1 + t2])
    r = float(np.mean(g[2] * np.conj(g[0])).real)
    markov = float(m2m_autocorrelation(t1, F1, F2) * m2m_autocorrelation(t2, F1, F2))
    assert abs(r - markov) < Z * complex_corr_se(markov, N)


def test_frozen_channel_when_nobody_moves() -> None:
    model = CorrelatedRayleighFading()
    state = LinkState(model.state_fields, 1, 0)
    links = LinkBatch(
        0.0, 1, RX_KEYS, np.full(N_RX, 50.0), 0.0, np.zeros(N_RX),
        np.zeros(2), np.zeros((N_RX, 2)), F_HZ, 0.0, np.zeros(N_RX),
    )  # fmt: skip
    first = model.link_power_gain(links, state.rows(1, RX_KEYS))
    later = links._replace(time_s=5.0)
    np.testing.assert_array_equal(model.link_power_gain(later, state.rows(1, RX_KEYS)), first)


def test_k_conventions_change_k_not_mean_power() -> None:
    lin = CorrelatedRicianFading(k_factor=4.0)
    assert CorrelatedRicianFading(k_factor=10 * math.log10(4.0), k_convention="db")._los == (
        pytest.approx(lin._los)
    )
    assert CorrelatedRicianFading(k_factor=2.0, k_convention="amplitude")._los == pytest.approx(
        lin._los
    )
