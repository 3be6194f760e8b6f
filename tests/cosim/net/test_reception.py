"""System-level reception: loss ratio of parked stations against the Rician closed form,
hidden-terminal collisions, the power cut-off, and delivery to a SimPy consumer."""

from __future__ import annotations

import math

import numpy as np
import pytest
import simpy
from net_builders import link_rng, make_network
from scipy import stats

from channel.protocols import LossCause
from channel.registry import build
from cosim.net.frames import Frame
from cosim.net.medium import Medium
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog

FREQ_HZ = 5.9e9
STEEP: dict[str, object] = {"exponent": 4.0, "reference_distance_m": 100.0}
"""Free space up to 100 m, then 40 dB per decade: hidden terminals at a few hundred metres."""


def _ring(n: int, radius_m: float) -> np.ndarray:
    angle = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.r_[[[0.0, 0.0]], np.c_[radius_m * np.cos(angle), radius_m * np.sin(angle)]]


@pytest.mark.parametrize("k_factor", [0.0, 1.8, 2.6, 3.0])
def test_parked_loss_ratio_equals_the_rician_outage_closed_form(k_factor: float) -> None:
    # One sender in the middle of 8 receivers at 150 m; mean power 5 dB above the sensitivity.
    radius_m, margin_db, rate_mbps, n_frames = 150.0, 5.0, 6.0, 2500
    friis = build("path_loss", "friis", {})
    sensitivity_dbm = build("reception", "threshold", {}).rate_sensitivity_dbm(rate_mbps)
    mean_dbm = sensitivity_dbm + margin_db
    tx_dbm = mean_dbm - float(friis.gain_db(np.array([radius_m]), FREQ_HZ)[0])
    net = make_network(
        _ring(8, radius_m),
        seed=int(10 * k_factor) + 1,
        fading=("rician", {"k_factor": k_factor}),
        rate_mbps=rate_mbps,
        tx_power_dbm=tx_dbm,
    )
    for k in range(n_frames):
        net.send_at(0.01 + 0.002 * k, 0)
    net.env.run()
    rx = net.log.receptions()
    assert rx["receiver"].size == 8 * n_frames
    lost = rx["cause"] != LossCause.NONE
    assert set(np.unique(rx["cause"][lost]).tolist()) == {LossCause.SEN, LossCause.PRO}
    n = lost.size
    # Lost: below the 6 Mbps sensitivity (5 dB margin); of which SEN: below the −85 dBm
    # preamble detection (5 + 3 dB margin), the rest detected but not decodable (PRO).
    for margin, observed in ((margin_db, lost), (margin_db + 3.0, rx["cause"] == LossCause.SEN)):
        g = 10.0 ** (-margin / 10.0)
        p_out = float(stats.ncx2.cdf(2.0 * (k_factor + 1.0) * g, df=2, nc=2.0 * k_factor))
        tolerance = 4.0 * math.sqrt(p_out * (1.0 - p_out) / n)
        assert abs(observed.mean() - p_out) <= tolerance, (margin, observed.mean(), p_out)

    # The logged powers are the mean plus the sender's fading stream, row k, column r (loop).
    fading = build("fading", "rician", {"k_factor": k_factor})
    rows = 8192 // 9
    rng = link_rng(int(10 * k_factor) + 1, 9, 0)
    zeta = np.concatenate(
        [fading.power_gain(rng, rows * 9).reshape(rows, 9) for _ in range(n_frames // rows + 1)]
    )
    for i in range(0, rx["receiver"].size, 97):
        f, r = int(rx["frame_id"][i]), int(rx["receiver"][i])
        d = float(np.hypot(*net.positions_m[r]))
        expected = (
            tx_dbm + float(friis.gain_db(np.array([d]), FREQ_HZ)[0]) + 10 * math.log10(zeta[f, r])
        )
        assert rx["rx_power_dbm"][i] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("reception", ["threshold", "sinr"])
def test_hidden_stations_collide_at_the_receiver_between_them(reception: str) -> None:
    # A --300 m-- R --300 m-- B, free space to 100 m then exponent 4: R receives each at
    # -76.9 dBm (20 dB SNR); A and B get -89 dBm from each other, 4 dB under the −85 dBm
    # preamble detection and far under energy detection, so neither defers to the other.
    pos = np.array([[0.0, 0.0], [300.0, 0.0], [600.0, 0.0]])
    net = make_network(
        pos,
        path_loss=("log_distance", STEEP),
        reception=(reception, {}),
        rate_mbps=6.0,
        tx_power_dbm=30.0,
    )
    alone_a = net.send_at(0.1, 0)
    alone_b = net.send_at(0.2, 2)
    a = net.send_at(0.3, 0)
    b = net.send_at(0.3 + 20e-6, 2)
    net.env.run(until=1.0)
    rx = net.log.receptions()

    def cause(box: list[Frame | None], receiver: int) -> LossCause:
        frame = box[0]
        assert frame is not None
        k = np.flatnonzero((rx["frame_id"] == frame.frame_id) & (rx["receiver"] == receiver))
        return LossCause(int(rx["cause"][k[0]]))

    assert cause(alone_a, 1) is LossCause.NONE
    assert cause(alone_b, 1) is LossCause.NONE
    assert cause(alone_a, 2) is LossCause.SEN  # B never detects A
    fa, fb = a[0], b[0]
    assert fa is not None and fb is not None
    assert fa.backoff_slots == fb.backoff_slots == -1  # neither sensed the other
    assert fb.tx_start_s < fa.tx_end_s  # they overlap
    assert cause(a, 1) is LossCause.COL
    assert cause(b, 1) is LossCause.RXB


def test_a_much_stronger_frame_survives_a_weak_overlapping_one_under_the_threshold_model() -> None:
    # B is 25 dB weaker than A at R (farther, exponent 4), still hidden from A.
    pos = np.array([[0.0, 0.0], [200.0, 0.0], [200.0 + 200.0 * 10 ** (25 / 40), 0.0]])
    net = make_network(pos, path_loss=("log_distance", STEEP), rate_mbps=6.0, tx_power_dbm=30.0)
    a = net.send_at(0.3, 0)
    net.send_at(0.3 + 20e-6, 2)
    net.env.run(until=1.0)
    rx = net.log.receptions()
    fa = a[0]
    assert fa is not None
    k = np.flatnonzero((rx["frame_id"] == fa.frame_id) & (rx["receiver"] == 1))[0]
    assert rx["sinr_db"][k] == pytest.approx(25.0, abs=1e-6)  # signal to interference
    assert rx["cause"][k] == LossCause.NONE


@pytest.mark.parametrize("capture_db", [None, 5.0, 15.0])
def test_frame_capture_switches_to_a_much_stronger_later_frame_only_when_enabled(
    capture_db: float | None,
) -> None:
    # B is 10 dB stronger than A at R and hidden from A (−87.4 dBm); B starts while R decodes A.
    pos = np.array([[0.0, 0.0], [350.0, 0.0], [350.0 + 350.0 * 10 ** (-10 / 40), 0.0]])
    net = make_network(
        pos,
        path_loss=("log_distance", STEEP),
        rate_mbps=6.0,
        tx_power_dbm=30.0,
        frame_capture_db=capture_db,
    )
    a = net.send_at(0.3, 0)
    b = net.send_at(0.3 + 20e-6, 2)
    net.env.run(until=1.0)
    rx = net.log.receptions()
    fa, fb = a[0], b[0]
    assert fa is not None and fb is not None and fb.tx_start_s < fa.tx_end_s
    at_r = rx["receiver"] == 1
    cause_a = rx["cause"][at_r & (rx["frame_id"] == fa.frame_id)][0]
    cause_b = rx["cause"][at_r & (rx["frame_id"] == fb.frame_id)][0]
    assert cause_a == LossCause.COL
    if capture_db is not None and capture_db <= 10.0:
        assert (
            cause_b == LossCause.NONE
        )  # re-locked on B: SIR +10 dB beats the 6 Mbps capture threshold
    else:
        assert cause_b == LossCause.RXB


def test_stations_beyond_the_cutoff_are_neither_receivers_nor_interferers() -> None:
    pos = np.array([[0.0, 0.0], [100.0, 0.0], [5000.0, 0.0]])
    friis = build("path_loss", "friis", {})
    far_dbm = 20.0 + float(friis.gain_db(np.array([5000.0]), FREQ_HZ)[0])
    assert far_dbm > -110.0  # inside the default cut-off ...
    for log_out in (False, True):
        net = make_network(pos, cutoff_dbm=far_dbm + 1.0, wants_out_of_range=log_out)
        net.send_at(0.1, 0)
        net.env.run(until=1.0)
        rx = net.log.receptions()
        if log_out:
            assert rx["receiver"].tolist() == [1, 2]
            assert rx["cause"][1] == LossCause.SEN
            assert rx["rx_power_dbm"][1] == pytest.approx(far_dbm, abs=1e-9)
            assert rx["distance_m"][1] == 5000.0
        else:
            assert rx["receiver"].tolist() == [1]
    net = make_network(pos)  # ... and a receiver with the default cut-off
    net.send_at(0.1, 0)
    net.env.run(until=1.0)
    assert net.log.receptions()["receiver"].tolist() == [1, 2]


def test_positions_are_read_once_per_frame_and_checked() -> None:
    env = simpy.Environment()
    calls = []
    pos = np.array([[0.0, 0.0], [50.0, 0.0]])

    def positions_m() -> np.ndarray:
        calls.append(env.now)
        return pos

    streams = [np.random.default_rng(i) for i in range(6)]
    received: list[tuple[int, float, float]] = []

    def consumer(store: simpy.Store) -> simpy.events.ProcessGenerator:
        while True:
            _frame, receiver, t = yield store.get()
            received.append((receiver, t, env.now))

    store = simpy.Store(env)
    env.process(consumer(store))
    medium = Medium(
        env,
        positions_m,
        build("path_loss", "friis", {}),
        build("fading", "none", {}),
        build("reception", "threshold", {}),
        FREQ_HZ,
        np.array([20.0, 20.0]),
        streams[:2],
        streams[2:4],
        subscribers=(FrameLog(),),
        on_deliver=lambda f, r, t: store.put((f, r, t)),
    )
    stations = [Station(env, medium, i, rng=streams[4 + i]) for i in range(2)]

    def beacons() -> simpy.events.ProcessGenerator:
        for _ in range(5):
            stations[0].send(74, payload="sample")
            yield env.timeout(0.1)

    env.process(beacons())
    env.run(until=1.0)
    assert len(calls) == 5
    assert len(received) == 5
    assert all(r == 1 and t == now for r, t, now in received)

    pos = np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        stations[1].send(74)  # immediate access: on the air (and positions read) at once
