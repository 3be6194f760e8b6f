"""Exact access timing of one station: immediate access, backoff after a busy period, freezing."""

from __future__ import annotations

import numpy as np
import pytest
from net_builders import make_network, station_rng

from channel.errors import ChannelParameterError
from channel.protocols import LossCause
from cosim.net.edca import access_category
from cosim.net.phy import SLOT_S, SPEED_OF_LIGHT_MPS, airtime_s
from cosim.net.station import MacState, Station

EXACT_S = 1e-12


def _first_draw_at_least(n: int, index: int, low: int, cw: int) -> int:
    """A seed whose first backoff draw of station ``index`` (of ``n``) is ≥ ``low``."""
    for seed in range(1000):
        if int(station_rng(seed, n, index).integers(0, cw + 1)) >= low:
            return seed
    raise RuntimeError("no seed found")


@pytest.mark.parametrize("ac", ["AC_BK", "AC_BE", "AC_VI", "AC_VO"])
@pytest.mark.parametrize("rate_mbps", [3.0, 18.0])
def test_uncontended_frame_on_an_idle_medium_takes_aifs_plus_airtime_plus_flight(
    ac: str, rate_mbps: float
) -> None:
    distance_m = 150.0
    pos = np.array([[0.0, 0.0], [distance_m, 0.0]])
    net = make_network(pos, access_category=ac, rate_mbps=rate_mbps)
    box = net.send_at(0.5, 0)
    net.env.run(until=1.0)
    frame = box[0]
    assert frame is not None and frame.backoff_slots == -1  # immediate access, nothing drawn
    rx = net.log.receptions()
    assert rx["receiver"].tolist() == [1]
    assert rx["cause"].tolist() == [LossCause.NONE]
    flight_s = distance_m / SPEED_OF_LIGHT_MPS
    expected_s = access_category(ac).aifs_s + airtime_s(74, rate_mbps) + flight_s
    assert abs((rx["rx_time_s"][0] - frame.created_s) - expected_s) <= EXACT_S
    # Delivered at that instant, through a SimPy event at that time.
    assert len(net.deliveries) == 1
    fid, receiver, rx_time_s, called_at_s = net.deliveries[0]
    assert (fid, receiver) == (frame.frame_id, 1)
    assert rx_time_s == called_at_s == rx["rx_time_s"][0]


@pytest.mark.parametrize("seed", range(6))
def test_frame_arriving_on_a_busy_medium_waits_aifs_and_its_drawn_backoff(seed: int) -> None:
    # Station 2 sends a long frame; station 0's frame arrives during it.
    pos = np.array([[0.0, 0.0], [80.0, 0.0], [40.0, 30.0]])
    net = make_network(pos, seed=seed)
    busy = net.send_at(1.0, 2, size_bytes=1000)
    box = net.send_at(1.0003, 0)
    net.env.run(until=2.0)
    blocker, frame = busy[0], box[0]
    assert blocker is not None and frame is not None
    assert 0 <= frame.backoff_slots <= 15
    assert frame.backoff_slots == int(station_rng(seed, 3, 0).integers(0, 16))
    aifs = access_category("AC_BE").aifs_s
    expected_start_s = blocker.tx_end_s + aifs + frame.backoff_slots * SLOT_S
    assert abs(frame.tx_start_s - expected_start_s) <= EXACT_S
    rx = net.log.receptions()
    row = np.flatnonzero((rx["frame_id"] == frame.frame_id) & (rx["receiver"] == 1))[0]
    expected_delay_s = (
        (blocker.tx_end_s - frame.created_s)
        + aifs
        + frame.backoff_slots * SLOT_S
        + airtime_s(74, 6.0)
        + 80.0 / SPEED_OF_LIGHT_MPS
    )
    assert abs((rx["rx_time_s"][row] - frame.created_s) - expected_delay_s) <= EXACT_S


def test_medium_turning_busy_during_aifs_makes_the_station_draw_a_backoff() -> None:
    pos = np.array([[0.0, 0.0], [50.0, 0.0]])
    net = make_network(pos, access_category=["AC_BE", "AC_VO"], seed=3)
    # Station 0 (AIFS 110 µs) starts sensing at t0; station 1 (AIFS 58 µs) arrives 10 µs later
    # and wins: it transmits at t0 + 68 µs, during station 0's AIFS.
    box0 = net.send_at(1.0, 0)
    box1 = net.send_at(1.0 + 10e-6, 1)
    net.env.run(until=2.0)
    f0, f1 = box0[0], box1[0]
    assert f0 is not None and f1 is not None
    assert f1.backoff_slots == -1
    assert abs(f1.tx_start_s - (1.0 + 10e-6 + 58e-6)) <= EXACT_S
    assert f0.backoff_slots == int(station_rng(3, 2, 0).integers(0, 16))
    assert abs(f0.tx_start_s - (f1.tx_end_s + 110e-6 + f0.backoff_slots * SLOT_S)) <= EXACT_S


def test_frozen_backoff_resumes_with_the_remaining_count() -> None:
    # A (0) draws b >= 5 behind B's (1) frame; after B ends at t1, A waits AIFS and counts slots.
    # C (2) interrupts the countdown; A must resume after C's frame with b - (slots counted).
    aifs = access_category("AC_BE").aifs_s
    seed = _first_draw_at_least(3, 0, 5, 15)
    pos = np.array([[0.0, 0.0], [30.0, 0.0], [0.0, 30.0]])
    net = make_network(pos, seed=seed)
    b_box = net.send_at(1.0, 1, size_bytes=500)
    a_box = net.send_at(1.0 + 20e-6, 0)
    t1 = 1.0 + aifs + airtime_s(500, 6.0)  # end of B's frame (B had immediate access)
    # C arrives 2.5 slots after t1: it transmits at t1 + 2.5 slot + AIFS, when A (counting since
    # t1 + AIFS) has seen 2 whole idle slots.
    c_box = net.send_at(t1 + 2.5 * SLOT_S, 2)
    net.env.run(until=2.0)
    fa, fb, fc = a_box[0], b_box[0], c_box[0]
    assert fa is not None and fb is not None and fc is not None
    assert abs(fb.tx_end_s - t1) <= EXACT_S
    assert abs(fc.tx_start_s - (t1 + 2.5 * SLOT_S + aifs)) <= EXACT_S
    b = fa.backoff_slots
    assert b >= 5
    expected = fc.tx_end_s + aifs + (b - 2) * SLOT_S
    assert abs(fa.tx_start_s - expected) <= EXACT_S
    assert net.stations[0].state is MacState.IDLE


def test_post_transmission_backoff_when_more_frames_wait() -> None:
    pos = np.array([[0.0, 0.0], [30.0, 0.0]])
    net = make_network(pos, seed=11)
    first = net.send_at(1.0, 0)
    second = net.send_at(1.0 + 1e-6, 0)
    net.env.run(until=2.0)
    f1, f2 = first[0], second[0]
    assert f1 is not None and f2 is not None
    assert f1.backoff_slots == -1
    rng = station_rng(11, 2, 0)
    assert f2.backoff_slots == int(rng.integers(0, 16))
    aifs = access_category("AC_BE").aifs_s
    assert abs(f2.tx_start_s - (f1.tx_end_s + aifs + f2.backoff_slots * SLOT_S)) <= EXACT_S


def test_full_queue_drops_and_counts_the_frame() -> None:
    pos = np.array([[0.0, 0.0], [30.0, 0.0]])
    net = make_network(pos, queue_limit=2)
    boxes = [net.send_at(1.0, 0) for _ in range(5)]
    net.env.run(until=2.0)
    sent = [b[0] for b in boxes]
    assert [f is None for f in sent] == [False, False, True, True, True]
    c = net.stations[0].counters
    assert (c.queued, c.dropped, c.transmitted) == (2, 3, 2)
    frames = net.log.frames()
    assert int(np.sum(frames["cause"] == LossCause.QUEUE_FULL)) == 3
    assert np.all(np.isnan(frames["tx_start_s"][frames["cause"] == LossCause.QUEUE_FULL]))
    assert sorted(net.log.receptions()["frame_id"].tolist()) == [0, 1]


def test_bad_arguments_are_refused_with_what_was_expected() -> None:
    net = make_network(np.array([[0.0, 0.0], [30.0, 0.0]]))
    with pytest.raises(ValueError, match="size_bytes"):
        net.stations[0].send(0)
    with pytest.raises(ValueError, match="size_bytes"):
        net.stations[0].send(74.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="already attached"):
        Station(net.env, net.medium, 1, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"0\.\.1"):
        Station(net.env, net.medium, 2, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="queue_limit"):
        Station(net.env, net.medium, 0, rng=np.random.default_rng(0), queue_limit=0)
    with pytest.raises(ChannelParameterError):
        Station(net.env, net.medium, 0, rate_mbps=11.0, rng=np.random.default_rng(0))


def test_without_a_log_the_medium_still_delivers_at_the_same_times() -> None:
    pos = np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 0.0]])
    logged = make_network(pos, seed=5)
    silent = make_network(pos, seed=5)
    silent.medium.log = None
    for net in (logged, silent):
        for k in range(20):
            net.send_at(0.01 * k, k % 3)
            net.send_at(0.01 * k + 1e-5, (k + 1) % 3)
        net.env.run(until=1.0)
    assert silent.deliveries == logged.deliveries
    assert len(logged.deliveries) == 80
