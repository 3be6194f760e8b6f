"""Per-frame power and rate, the active-station mask, and version-1 reception plug-ins."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from net_builders import make_network

from channel.protocols import LossCause, Reception
from channel.reception import SyncThresholdAdapter, as_reception_model
from channel.registry import build
from cosim.net.medium import MediumConfigError, MediumStateError
from cosim.net.phy import airtime_s

FREQ_HZ = 5.9e9


def test_a_frame_carries_its_own_power_and_rate() -> None:
    pos = np.array([[0.0, 0.0], [50.0, 0.0], [400.0, 0.0]])
    net = make_network(pos, rate_mbps=6.0, tx_power_dbm=20.0)
    net.at(0.1, lambda: net.stations[0].send(74))
    net.at(0.2, lambda: net.stations[0].send(74, tx_power_dbm=0.0, rate_mbps=27.0))
    net.env.run(until=1.0)
    frames, rx = net.log.frames(), net.log.receptions()
    assert frames["tx_power_dbm"].tolist() == [20.0, 0.0]
    assert frames["rate_mbps"].tolist() == [6.0, 27.0]
    np.testing.assert_allclose(
        frames["tx_end_s"] - frames["tx_start_s"], [airtime_s(74, 6.0), airtime_s(74, 27.0)]
    )
    gain = build("path_loss", "friis", {}).gain_db(np.array([50.0, 400.0]), FREQ_HZ)
    for fid, power in ((0, 20.0), (1, 0.0)):
        mine = rx["frame_id"] == fid
        np.testing.assert_allclose(rx["rx_power_dbm"][mine], power + gain, atol=1e-9)
    # The 0 dBm, 27 Mbps frame arrives at −81.8 dBm at 50 m: detected, not decodable (PRO);
    # at 400 m (−99.9 dBm) it is not even detected (SEN).
    assert rx["cause"][(rx["frame_id"] == 1) & (rx["receiver"] == 2)][0] == LossCause.SEN
    assert rx["cause"][(rx["frame_id"] == 1) & (rx["receiver"] == 1)][0] == LossCause.PRO
    with pytest.raises(ValueError):
        net.stations[0].send(74, rate_mbps=11.0)


def test_inactive_stations_neither_send_receive_nor_interfere() -> None:
    pos = np.array([[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]])
    net = make_network(pos)
    net.medium.set_active(np.array([True, True, False]))
    net.send_at(0.1, 0)
    net.env.run(until=0.5)
    rx = net.log.receptions()
    assert rx["receiver"].tolist() == [1]
    with pytest.raises(MediumStateError, match="inactive"):
        net.stations[2].send(74)
    with pytest.raises(MediumConfigError, match="shape"):
        net.medium.set_active(np.array([True, False]))
    net.medium.set_active(np.ones(3, dtype=bool))
    net.send_at(0.6, 0)
    net.env.run(until=1.0)
    assert net.log.receptions()["receiver"].tolist() == [1, 1, 2]


@dataclass(frozen=True)
class OldStylePlugin:
    """A version-1 plug-in: locks only above sync_threshold_dbm, version-1 cause codes."""

    def sync_threshold_dbm(self, rate_mbps: float) -> float:
        return -70.0

    def decide(
        self,
        rx_power_dbm: np.ndarray,
        interference_mw: np.ndarray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        below = rx_power_dbm < -70.0
        cause = np.where(below, LossCause.BELOW_SENSITIVITY, 0).astype(np.int8)
        cause[~below & (interference_mw > 0)] = LossCause.INTERFERENCE
        return Reception(cause == 0, cause, np.full(rx_power_dbm.shape, np.inf))


def test_a_version_1_plugin_decodes_above_its_sync_threshold_but_never_sets_carrier_sense() -> None:
    model = as_reception_model(OldStylePlugin())
    assert isinstance(model, SyncThresholdAdapter)
    assert model.rate_sensitivity_dbm(6.0) == -70.0
    out = model.decide(
        np.array([-60.0, -60.0, -75.0, -90.0]),
        np.array([0.0, 1e-3, 0.0, 0.0]),
        6.0,
        74,
        np.random.default_rng(0),
    )
    assert out.cause.tolist() == [0, LossCause.COL, LossCause.PRO, LossCause.PRO]
    # In a medium: a frame at −75 dBm is below the plug-in's −70 dBm but above −85 dBm
    # detection: the receiver defers to it (CCA) and loses it as PRO.
    d = 10 ** ((20.0 + 75.0 + float(build("path_loss", "friis", {}).gain_db(
        np.array([1.0]), FREQ_HZ)[0])) / 20)  # fmt: skip
    net = make_network(
        np.array([[0.0, 0.0], [d, 0.0]]), reception=(f"{__name__}:OldStylePlugin", {})
    )
    a = net.send_at(0.1, 0, size_bytes=500)
    b = net.send_at(0.1 + 50e-6, 1)
    net.env.run(until=0.5)
    fa, fb = a[0], b[0]
    assert fa is not None and fb is not None and fb.tx_start_s >= fa.tx_end_s
    rx = net.log.receptions()
    assert rx["cause"][rx["frame_id"] == fa.frame_id][0] == LossCause.PRO


def test_build_adapts_a_version_1_plugin() -> None:
    model = build("reception", f"{__name__}:OldStylePlugin", {})
    assert isinstance(model, SyncThresholdAdapter)
