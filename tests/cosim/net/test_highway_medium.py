"""The medium on a wrap-around highway: distances the short way round, deliveries only when
consumed, and the Goubet et al. 2015 error model of the SINR receiver."""

from __future__ import annotations

import numpy as np
import pytest
import simpy

from agents.periodic import wrapped_offsets_m
from agents.worlds.highway_world import wrapped_offsets_m as world_offsets_m
from channel.errors import ChannelParameterError
from channel.goubet import eb_n0_db, frame_error_rate
from channel.path_loss import FriisPathLoss
from channel.protocols import LossCause
from channel.reception import SinrReception
from channel.registry import build
from cosim.net.frames import Frame
from cosim.net.links import LinkTable
from cosim.net.medium import Medium
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog

FREQ_HZ = 5.9e9


def test_the_world_and_the_medium_share_one_wrap_rule() -> None:
    assert world_offsets_m is wrapped_offsets_m
    dx = np.array([-2600.0, -2500.0, -10.0, 0.0, 10.0, 2499.0, 2500.0, 4990.0])
    assert wrapped_offsets_m(dx, 5000.0) == pytest.approx(
        [2400, -2500, -10, 0, 10, 2499, -2500, -10]
    )


def test_wrapped_distances_equal_the_nearest_image_loop() -> None:
    rng = np.random.default_rng(3)
    length = 1000.0
    pos = np.column_stack([rng.uniform(0, length, 40), rng.integers(0, 3, 40) * 4.0])
    table = LinkTable(lambda: pos, FriisPathLoss(), FREQ_HZ, 40, -500.0, 1.0, 0.0, length)
    table.refresh()
    for s in range(40):
        got = table.links(s, 20.0).all_distance_m
        for r in range(40):
            images = [np.hypot(pos[r, 0] + k * length - pos[s, 0], pos[r, 1] - pos[s, 1])
                      for k in (-1, 0, 1)]  # fmt: skip
            assert got[r] == pytest.approx(min(images), abs=1e-9)


def test_a_period_must_be_a_positive_length() -> None:
    pos = np.zeros((2, 2))
    with pytest.raises(ValueError, match="period_x_m"):
        LinkTable(lambda: pos, FriisPathLoss(), FREQ_HZ, 2, -110.0, 1.0, 0.0, -5.0)


def _pair(period_x_m: float | None, wants: bool = True, n_rows: int = 2) -> tuple:
    """Stations at x = 5 and x = 995 (10 m apart the short way round a 1000 m road)."""
    env = simpy.Environment()
    pos = np.array([[5.0, 0.0], [995.0, 0.0], [500.0, 0.0]][:n_rows])
    n = pos.shape[0]
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(7).spawn(3 * n)]
    log = FrameLog()
    got: list[tuple[int, int]] = []

    def deliver(frame: Frame, receiver: int, rx_time_s: float) -> None:
        got.append((frame.frame_id, receiver))

    medium = Medium(
        env, lambda: pos, build("path_loss", "friis", {}), build("fading", "none", {}),
        build("reception", "threshold", {}), FREQ_HZ, np.full(n, 20.0),
        streams[:n], streams[n : 2 * n], subscribers=(log,), on_deliver=deliver,
        wants_deliveries=lambda: wants, period_x_m=period_x_m,
    )  # fmt: skip
    stations = [Station(env, medium, i, "AC_BE", 6.0, rng=streams[2 * n + i]) for i in range(n)]
    return env, stations, log, got


def test_a_frame_crosses_the_wrap() -> None:
    # Friis at 5.9 GHz: 10 m → 20 − 67.9 = −47.9 dBm (decoded); 990 m → −87.8 dBm (< −85 CCA)
    for period, decoded in ((1000.0, True), (None, False)):
        env, stations, log, got = _pair(period)
        stations[0].send(100, None)
        env.run(until=0.01)
        rx = log.receptions()
        row = np.flatnonzero(rx["receiver"] == 1)
        if decoded:
            assert got == [(0, 1)]
            assert rx["distance_m"][row] == pytest.approx([10.0])
        else:
            assert got == []
            assert not row.size or rx["cause"][row][0] == LossCause.SEN


def test_no_delivery_events_when_nobody_consumes_them() -> None:
    outcomes = []
    for wants in (True, False):
        env, stations, log, got = _pair(1000.0, wants, n_rows=3)
        for k in range(20):
            for i, st in enumerate(stations):
                ev = env.timeout(0.1 * k + 0.003 * i)
                ev.callbacks.append(lambda _e, st=st: st.send(200, None))
        env.run(until=2.5)
        rx = log.receptions()
        outcomes.append((rx, got))
    (rx_on, got_on), (rx_off, got_off) = outcomes
    for key in ("frame_id", "receiver", "cause", "rx_time_s"):
        np.testing.assert_array_equal(rx_on[key], rx_off[key])  # the same run either way
    assert got_off == []
    assert len(got_on) == int(np.count_nonzero(np.isfinite(rx_on["rx_time_s"]))) > 0


@pytest.mark.parametrize("sinr_db,rate", [(10.0, 6.0), (12.6, 18.0), (14.0, 27.0), (8.0, 6.0)])
def test_goubet_decoding_rate_is_one_minus_the_published_fer(sinr_db: float, rate: float) -> None:
    model = SinrReception(error_model="goubet2015", noise_figure_db=9.0)
    n = 40_000
    rx = np.full(n, model.noise_dbm + sinr_db)
    out = model.decide(rx, np.zeros(n), rate, 220, np.random.default_rng(5))
    fer = float(frame_error_rate(eb_n0_db(np.array([sinr_db]), rate))[0])
    sd = np.sqrt(fer * (1 - fer) / n)
    assert 1.0 - out.decoded.mean() == pytest.approx(fer, abs=4 * sd + 1e-12)
    assert set(np.unique(out.cause[~out.decoded])) <= {LossCause.PRO}


def test_goubet_loss_to_an_interferer_is_col_when_noise_alone_would_decode() -> None:
    model = SinrReception(error_model="goubet2015", noise_figure_db=9.0)
    n = 5000
    noise_mw = 10 ** (model.noise_dbm / 10)
    rx = np.full(n, model.noise_dbm + 30.0)  # FER 2e-3 alone
    interference = np.full(n, noise_mw * 10**2.9)  # SINR ≈ 1 dB, Eb/N0 ≈ 3.2 dB: FER 1
    out = model.decide(rx, interference, 6.0, 220, np.random.default_rng(2))
    assert not out.decoded.any()
    assert np.mean(out.cause == LossCause.COL) == pytest.approx(0.998, abs=4 * np.sqrt(2e-3 / n))


def test_an_unknown_error_model_is_named() -> None:
    with pytest.raises(ChannelParameterError, match="error_model"):
        SinrReception(error_model="goubet")
