"""The composed Channel: received power and decisions against a per-receiver Python loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.fading import NoFading, RicianFading
from channel.link import Channel
from channel.nist import snr_for_per_db
from channel.path_loss import FriisPathLoss, TwoRayGroundPathLoss
from channel.rates import RATES
from channel.reception import ThresholdReception

F_HZ = 5.9e9
C_MPS = 299_792_458.0


def loop_friis_rician_threshold(
    tx_dbm: float,
    distances_m: list[float],
    normals: np.ndarray,
    k: float,
    i_mw: list[float],
    rate_mbps: float,
) -> list[tuple[float, bool, int]]:
    """Per receiver with the math module: Friis, Rician from the given normals, threshold rule."""
    lam = C_MPS / F_HZ
    capture_db = snr_for_per_db(rate_mbps, 74)
    out = []
    for j, d in enumerate(distances_m):
        path_gain = lam**2 / ((4 * math.pi) ** 2 * d**2)
        x, y = normals[0, j], normals[1, j]
        re = math.sqrt(k / (k + 1)) + math.sqrt(1 / (k + 1)) * x / math.sqrt(2)
        im = math.sqrt(1 / (k + 1)) * y / math.sqrt(2)
        rx = tx_dbm + 10 * math.log10(path_gain) + 10 * math.log10(re * re + im * im)
        if rx < RATES[rate_mbps].sensitivity_dbm:
            out.append((rx, False, 3))  # PRO: below the rate sensitivity
        elif i_mw[j] > 0 and rx - 10 * math.log10(i_mw[j]) < capture_db:
            out.append((rx, False, 2))
        else:
            out.append((rx, True, 0))
    return out


@pytest.mark.parametrize("n", [1, 10, 1000])
def test_channel_equals_per_receiver_loop(n: int) -> None:
    setup = np.random.default_rng(n)
    distances = setup.uniform(5.0, 3000.0, n)
    i_mw = np.where(setup.random(n) < 0.3, 10 ** (setup.uniform(-100, -60, n) / 10), 0.0)
    channel = Channel(FriisPathLoss(), RicianFading(k_factor=2.6), ThresholdReception())
    rng = np.random.default_rng(123)
    rx = channel.rx_power_dbm(23.0, distances, F_HZ, rng)
    outcome = channel.decide(rx, i_mw, 9.0, 74, rng)
    normals = np.random.default_rng(123).standard_normal((2, n))
    want = loop_friis_rician_threshold(23.0, distances.tolist(), normals, 2.6, i_mw.tolist(), 9.0)
    np.testing.assert_allclose(rx, [w[0] for w in want], rtol=0, atol=1e-9)
    assert outcome.decoded.tolist() == [w[1] for w in want]
    assert outcome.cause.tolist() == [w[2] for w in want]


def test_rx_power_without_fading_is_tx_plus_path_gain_and_leaves_rng() -> None:
    channel = Channel(TwoRayGroundPathLoss(), NoFading(), ThresholdReception())
    d = np.array([10.0, 800.0])
    tx = np.array([20.0, 10.0])
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    got = channel.rx_power_dbm(tx, d, F_HZ, rng)
    np.testing.assert_allclose(got, tx + TwoRayGroundPathLoss().gain_db(d, F_HZ), atol=1e-12)
    assert rng.bit_generator.state == state


def test_same_seed_same_outcomes_and_spawned_links_differ() -> None:
    channel = Channel.from_names("log_distance", "nakagami", "sinr", fading_params={"m": 1.5})
    d = np.linspace(10.0, 2000.0, 400)

    def run(seed: np.random.SeedSequence | int) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(seed)
        rx = channel.rx_power_dbm(20.0, d, F_HZ, rng)
        return rx, channel.decide(rx, np.zeros(d.size), 6.0, 74, rng).cause

    a, b = run(42), run(42)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    first, second = np.random.SeedSequence(42).spawn(2)
    fading_a = run(first)[0] - channel.path_loss.gain_db(d, F_HZ)
    fading_b = run(second)[0] - channel.path_loss.gain_db(d, F_HZ)
    assert abs(np.corrcoef(fading_a, fading_b)[0, 1]) < 4.5 / math.sqrt(d.size)
