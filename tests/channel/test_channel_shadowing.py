"""Log-normal shadowing: zero mean, σ, Gudmundson correlation over displacement, reciprocity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.link_state import LinkState
from channel.shadowing import LogNormalShadowing
from channel.stages import LinkBatch

N_RX = 400
N_TX = 50
N = N_RX * N_TX
Z = 4.5
RX = np.arange(10_000, 10_000 + N_RX, dtype=np.int64)


def batch(
    tx: int,
    rx_keys: np.ndarray,
    tx_pos: np.ndarray,
    rx_pos: np.ndarray,
    tx_travelled_m: float = 0.0,
    rx_travelled_m: float = 0.0,
) -> LinkBatch:
    """Links with the ends at these positions, having travelled these distances so far."""
    n = rx_keys.shape[0]
    return LinkBatch(
        0.0, tx, rx_keys, np.hypot(*(rx_pos - tx_pos).T), 0.0, np.zeros(n), tx_pos, rx_pos,
        5.9e9, tx_travelled_m, np.full(n, rx_travelled_m),
    )  # fmt: skip


def two_updates(model: LogNormalShadowing, move_tx_m: float, move_rx_m: float) -> np.ndarray:
    """S at the first and second update of N independent pairs, (2, N)."""
    state = LinkState(model.state_fields, 9, 1, reciprocal=True)
    out = np.empty((2, N))
    rx_pos = np.column_stack((np.arange(N_RX) * 3.0, np.full(N_RX, 10.0)))
    for tx in range(N_TX):
        cols = slice(tx * N_RX, (tx + 1) * N_RX)
        p = np.array([0.0, 0.0])
        out[0, cols] = model.link_shadow_db(batch(tx, RX, p, rx_pos), state.rows(tx, RX))
        moved_rx = rx_pos + np.array([0.0, move_rx_m])
        moved_tx = p + np.array([move_tx_m, 0.0])
        out[1, cols] = model.link_shadow_db(
            batch(tx, RX, moved_tx, moved_rx, move_tx_m, move_rx_m), state.rows(tx, RX)
        )
    return out


def test_zero_mean_and_sigma() -> None:
    s = two_updates(LogNormalShadowing(sigma_db=3.0), 100.0, 0.0)[0]
    assert abs(s.mean()) < Z * 3.0 / math.sqrt(N)
    # Var of the sample variance of a normal: 2σ⁴/(n−1)
    assert abs(s.var(ddof=1) - 9.0) < Z * math.sqrt(2 * 81 / (N - 1))


@pytest.mark.parametrize(("tx_m", "rx_m"), [(5.0, 0.0), (0.0, 12.0), (10.0, 15.0), (30.0, 30.0)])
def test_correlation_is_gudmundson_over_both_displacements(tx_m: float, rx_m: float) -> None:
    d_corr = 20.0
    s = two_updates(LogNormalShadowing(decorrelation_distance_m=d_corr), tx_m, rx_m)
    r = float(np.corrcoef(s[0], s[1])[0, 1])
    rho = math.exp(-(tx_m + rx_m) / d_corr)
    # SE of a normal sample correlation: (1 − ρ²)/√n
    assert abs(r - rho) < Z * (1 - rho * rho) / math.sqrt(N) + 1e-9
    # the marginal stays N(0, σ²) after the conditional step
    assert abs(s[1].var(ddof=1) - 9.0) < Z * math.sqrt(2 * 81 / (N - 1))


def test_reciprocal_and_links_sharing_a_vehicle_independent() -> None:
    model = LogNormalShadowing()
    state = LinkState(model.state_fields, 4, 1, reciprocal=True)
    a_pos = np.array([0.0, 0.0])
    others = np.arange(1, 2001, dtype=np.int64)
    pos = np.column_stack((others * 1.0, np.zeros(others.size)))
    ab = model.link_shadow_db(batch(0, others, a_pos, pos), state.rows(0, others))
    # each other vehicle transmits back to vehicle 0 without anyone moving: the same values
    for i in (0, 7, 1999):
        back = model.link_shadow_db(
            batch(int(others[i]), np.array([0]), pos[i], a_pos[None, :]),
            state.rows(int(others[i]), np.array([0])),
        )
        assert back[0] == ab[i]
    # links 0→i and 0→i+1 share vehicle 0 and are independent
    r = float(np.corrcoef(ab[:-1:2], ab[1::2])[0, 1])
    assert abs(r) < Z / math.sqrt(ab.size // 2)


def test_parked_pair_keeps_its_value() -> None:
    model = LogNormalShadowing()
    state = LinkState(model.state_fields, 4, 1, reciprocal=True)
    links = batch(0, RX, np.zeros(2), np.column_stack((np.arange(N_RX) * 1.0, np.ones(N_RX))))
    first = model.link_shadow_db(links, state.rows(0, RX))
    np.testing.assert_array_equal(model.link_shadow_db(links, state.rows(0, RX)), first)
