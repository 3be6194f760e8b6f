"""Carrier sense: rate-independent preamble detection, and the collision window W.

IEEE 802.11-2016 §17.3.10.6: a valid OFDM preamble at ≥ −85 dBm (10 MHz) makes CCA busy
whatever the frame's data rate; a station cannot see a transmission that began less than
W = aCCATime + aRxTxTurnaroundTime + d/c (8 µs + 2 µs + d/c by default) before it decides.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from net_builders import make_network

from channel.protocols import LossCause
from channel.registry import build
from cosim.net.phy import SPEED_OF_LIGHT_MPS

FREQ_HZ = 5.9e9
WINDOW_BASE_S = 8e-6 + 2e-6


def _distance_for_dbm(rx_dbm: float, tx_dbm: float = 20.0) -> float:
    friis = build("path_loss", "friis", {})
    at_1m = float(friis.gain_db(np.array([1.0]), FREQ_HZ)[0])
    return 10 ** ((tx_dbm + at_1m - rx_dbm) / 20.0)


@pytest.mark.parametrize("rate_mbps", [3.0, 9.0, 18.0, 27.0])
@pytest.mark.parametrize("reception", ["threshold", "sinr"])
def test_a_station_defers_to_a_preamble_at_minus_75_dbm_at_every_rate(
    rate_mbps: float, reception: str
) -> None:
    # A's 500-byte frame arrives at B at −75 dBm: above −85 dBm detection, below −65 dBm ED, and
    # below the 27 Mbps sensitivity (−68 dBm). B's frame, handed over 50 µs into A's frame
    # (well past W), must wait for A's end and a backoff, at every data rate.
    d = _distance_for_dbm(-75.0)
    net = make_network(
        np.array([[0.0, 0.0], [d, 0.0]]), rate_mbps=rate_mbps, reception=(reception, {})
    )
    a = net.send_at(0.5, 0, size_bytes=500)
    b = net.send_at(0.5 + 50e-6, 1)
    net.env.run(until=1.0)
    fa, fb = a[0], b[0]
    assert fa is not None and fb is not None
    rx = net.log.receptions()
    at_b = np.flatnonzero(rx["frame_id"] == fa.frame_id)[0]
    assert rx["rx_power_dbm"][at_b] == pytest.approx(-75.0, abs=1e-9)
    assert net.medium.power_present_dbm(1) == -math.inf  # the medium is empty again
    assert fb.backoff_slots >= 0  # it sensed A and drew a backoff
    assert fb.tx_start_s >= fa.tx_end_s
    assert rx["cause"][at_b] in (LossCause.NONE, LossCause.PRO)  # locked on A: never RXB/HD


@pytest.mark.parametrize("distance_m", [30.0, 150.0, 300.0])
@pytest.mark.parametrize("rate_mbps", [6.0, 27.0])
def test_frames_handed_over_less_than_w_apart_collide_and_more_than_w_apart_do_not(
    distance_m: float, rate_mbps: float
) -> None:
    # Two stations that sense each other, and a third that receives both, on an idle medium.
    # The second frame is handed to its MAC Δt after the first went on the air (immediate
    # access for both): Δt = W − 0.5 µs collides, Δt = W + 0.5 µs defers.
    window_s = WINDOW_BASE_S + distance_m / SPEED_OF_LIGHT_MPS
    pos = np.array([[0.0, 0.0], [distance_m, 0.0], [distance_m / 2, 20.0]])
    for delta_s, collide in ((window_s - 0.5e-6, True), (window_s + 0.5e-6, False)):
        net = make_network(pos, rate_mbps=rate_mbps, tx_power_dbm=30.0)
        first = net.send_at(0.5, 0)
        second = net.send_at(0.5 + delta_s, 1)
        net.env.run(until=1.0)
        f1, f2 = first[0], second[0]
        assert f1 is not None and f2 is not None and f1.backoff_slots == -1
        rx = net.log.receptions()

        def cause(frame_id: int, receiver: int, rx: dict[str, np.ndarray] = rx) -> LossCause:
            k = np.flatnonzero((rx["frame_id"] == frame_id) & (rx["receiver"] == receiver))
            return LossCause(int(rx["cause"][k[0]]))

        if collide:
            assert f2.backoff_slots == -1 and f2.tx_start_s == pytest.approx(0.5 + delta_s)
            assert cause(f1.frame_id, 1) is LossCause.HALF_DUPLEX
            assert cause(f2.frame_id, 0) is LossCause.HALF_DUPLEX
            assert cause(f1.frame_id, 2) is LossCause.COL  # equal powers at the third
            assert cause(f2.frame_id, 2) is LossCause.RXB
        else:
            assert f2.backoff_slots >= 0 and f2.tx_start_s > f1.tx_end_s
            for fid, receivers in ((f1.frame_id, (1, 2)), (f2.frame_id, (0, 2))):
                assert all(cause(fid, r) is LossCause.NONE for r in receivers)


def test_the_window_follows_the_configured_cca_and_turnaround_times() -> None:
    # With cca_time 20 µs and no turnaround, W = 20 µs + d/c: 15 µs apart now collides.
    pos = np.array([[0.0, 0.0], [30.0, 0.0]])
    for cca_time_s, collide in ((20e-6, True), (4e-6, False)):
        net = make_network(pos, cca_time_s=cca_time_s, rx_tx_turnaround_s=0.0)
        first = net.send_at(0.5, 0)
        second = net.send_at(0.5 + 15e-6, 1)
        net.env.run(until=1.0)
        f1, f2 = first[0], second[0]
        assert f1 is not None and f2 is not None
        assert (f2.backoff_slots == -1) is collide


def test_energy_detection_alone_makes_the_medium_busy_for_a_missed_preamble() -> None:
    # B transmits while A's frame starts (so B misses A's preamble), then B's frame ends while
    # A's is still on air at −60 dBm (≥ ED): a frame B hands over then must defer. At −70 dBm
    # (detected but below ED) a missed preamble leaves B's medium idle.
    for rx_dbm, defers in ((-60.0, True), (-70.0, False)):
        d = _distance_for_dbm(rx_dbm)
        net = make_network(np.array([[0.0, 0.0], [d, 0.0]]))
        b_first = net.send_at(0.5, 1, size_bytes=40)  # 6 Mbps: 104 µs
        a = net.send_at(0.5 + 5e-6, 0, size_bytes=1000)  # inside W: A does not see B
        b_next = net.send_at(0.5 + 0.0008, 1)
        net.env.run(until=1.0)
        f0, fa, fb = b_first[0], a[0], b_next[0]
        assert f0 is not None and fa is not None and fb is not None
        assert fa.backoff_slots == -1 and f0.tx_end_s < 0.5 + 0.0008 < fa.tx_end_s
        assert (fb.tx_start_s >= fa.tx_end_s) is defers
