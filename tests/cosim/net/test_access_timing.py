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


AIRTIME_74B_US = {3.0: 248, 4.5: 184, 6.0: 144, 9.0: 112, 12.0: 96, 18.0: 80, 24.0: 72, 27.0: 64}
"""The standard's airtimes of a 74-byte PSDU at 10 MHz (../shared/reference), not our formula."""

WINDOW_BASE_S = 8e-6 + 2e-6
"""Default CCA time + RX/TX turnaround."""


@pytest.mark.parametrize("ac", ["AC_BK", "AC_BE", "AC_VI", "AC_VO"])
@pytest.mark.parametrize("rate_mbps", [3.0, 18.0, 27.0])
def test_uncontended_frame_on_a_long_idle_medium_is_sent_at_once(ac: str, rate_mbps: float) -> None:
    # Immediate access (IEEE 802.11-2016 §10.3.4.2 with AIFS for DIFS): the medium has been
    # idle for ≥ AIFS when the frame arrives, so it goes at once: delay = airtime + d/c.
    distance_m = 60.0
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
    expected_s = AIRTIME_74B_US[rate_mbps] * 1e-6 + flight_s
    assert abs((rx["rx_time_s"][0] - frame.created_s) - expected_s) <= EXACT_S
    # Delivered at that instant, through a SimPy event at that time.
    assert len(net.deliveries) == 1
    fid, receiver, rx_time_s, called_at_s = net.deliveries[0]
    assert (fid, receiver) == (frame.frame_id, 1)
    assert rx_time_s == called_at_s == rx["rx_time_s"][0]


@pytest.mark.parametrize("ac", ["AC_BK", "AC_BE", "AC_VI", "AC_VO"])
@pytest.mark.parametrize("rate_mbps", [6.0, 27.0])
@pytest.mark.parametrize("idle_us", [1.0, 20.0, 57.0])
def test_frame_arriving_soon_after_a_busy_period_completes_aifs_then_goes(
    ac: str, rate_mbps: float, idle_us: float
) -> None:
    # Station 1 sends first (its frame makes 0's medium busy); 0's frame arrives idle_us after
    # that frame ends, before the medium has been idle for AIFS: it is sent when the idle time
    # reaches AIFS (no backoff), i.e. delay = AIFS − idle + airtime + d/c.
    distance_m = 100.0
    pos = np.array([[0.0, 0.0], [distance_m, 0.0]])
    net = make_network(pos, access_category=ac, rate_mbps=rate_mbps)
    first = net.send_at(0.5, 1)
    end_s = 0.5 + AIRTIME_74B_US[rate_mbps] * 1e-6
    box = net.send_at(end_s + idle_us * 1e-6, 0)
    net.env.run(until=1.0)
    f1, frame = first[0], box[0]
    assert f1 is not None and frame is not None
    assert abs(f1.tx_end_s - end_s) <= EXACT_S
    assert frame.backoff_slots == -1
    aifs = access_category(ac).aifs_s
    expected_s = aifs - idle_us * 1e-6 + AIRTIME_74B_US[rate_mbps] * 1e-6
    expected_s += distance_m / SPEED_OF_LIGHT_MPS
    rx = net.log.receptions()
    row = np.flatnonzero((rx["frame_id"] == frame.frame_id) & (rx["receiver"] == 1))[0]
    assert abs((rx["rx_time_s"][row] - frame.created_s) - expected_s) <= EXACT_S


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
    pos = np.array([[0.0, 0.0], [50.0, 0.0], [0.0, 50.0]])
    net = make_network(pos, access_category=["AC_BE", "AC_BE", "AC_VO"], seed=3)
    # Station 1's frame ends at t1. Station 0 (AIFS 110 µs) arrives 20 µs later and must wait
    # until t1 + 110 µs; station 2 (AIFS 58 µs) arrives 30 µs after t1 and goes at t1 + 58 µs,
    # during station 0's AIFS: 0 draws a backoff (the DCF rule, §10.3.4.3).
    net.send_at(1.0, 1)
    t1 = 1.0 + airtime_s(74, 6.0)
    box0 = net.send_at(t1 + 20e-6, 0)
    box2 = net.send_at(t1 + 30e-6, 2)
    net.env.run(until=2.0)
    f0, f2 = box0[0], box2[0]
    assert f0 is not None and f2 is not None
    assert f2.backoff_slots == -1
    assert abs(f2.tx_start_s - (t1 + 58e-6)) <= EXACT_S
    assert f0.backoff_slots == int(station_rng(3, 3, 0).integers(0, 16))
    assert abs(f0.tx_start_s - (f2.tx_end_s + 110e-6 + f0.backoff_slots * SLOT_S)) <= EXACT_S


def test_frozen_backoff_resumes_with_the_remaining_count() -> None:
    # A (0) draws b >= 5 behind B's (1) frame; after B ends at t1, A waits AIFS and counts slots.
    # C (2) arrives 2.5 slots after A started counting and goes at once (idle ≥ AIFS). A sees
    # C's preamble W = 10 µs + d/c later, at 3.28 slots: 3 slots counted, it resumes with b − 3
    # after C's frame and a new AIFS (no decrement at the AIFS boundary itself).
    aifs = access_category("AC_BE").aifs_s
    seed = _first_draw_at_least(3, 0, 5, 15)
    pos = np.array([[0.0, 0.0], [30.0, 0.0], [0.0, 30.0]])
    net = make_network(pos, seed=seed)
    b_box = net.send_at(1.0, 1, size_bytes=500)
    a_box = net.send_at(1.0 + 20e-6, 0)
    t1 = 1.0 + airtime_s(500, 6.0)  # end of B's frame (B had immediate access)
    c_box = net.send_at(t1 + aifs + 2.5 * SLOT_S, 2)
    net.env.run(until=2.0)
    fa, fb, fc = a_box[0], b_box[0], c_box[0]
    assert fa is not None and fb is not None and fc is not None
    assert abs(fb.tx_end_s - t1) <= EXACT_S
    assert abs(fc.tx_start_s - (t1 + aifs + 2.5 * SLOT_S)) <= EXACT_S
    b = fa.backoff_slots
    assert b >= 5
    perceived_slots = (2.5 * SLOT_S + WINDOW_BASE_S + 30.0 / SPEED_OF_LIGHT_MPS) / SLOT_S
    assert int(perceived_slots) == 3
    expected = fc.tx_end_s + aifs + (b - 3) * SLOT_S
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


@pytest.mark.parametrize("seed", range(4))
def test_post_transmission_backoff_runs_with_an_empty_queue(seed: int) -> None:
    # After its own frame a station draws b and counts it down although nothing waits
    # (§10.3.4.3, §10.22.2.4): a frame arriving during that post-backoff waits for its end,
    # a frame arriving after it goes at once.
    pos = np.array([[0.0, 0.0], [30.0, 0.0]])
    net = make_network(pos, seed=seed)
    first = net.send_at(1.0, 0)
    end_s = 1.0 + airtime_s(74, 6.0)
    during = net.send_at(end_s + 5e-6, 0)
    aifs = access_category("AC_BE").aifs_s
    # Later than the second frame's end plus its own post-backoff, whatever the draws.
    after_s = end_s + 2 * (aifs + 15 * SLOT_S) + airtime_s(74, 6.0) + 1e-6
    late = net.send_at(after_s, 0)
    net.env.run(until=2.0)
    f1, f2, f3 = first[0], during[0], late[0]
    assert f1 is not None and f2 is not None and f1.backoff_slots == -1
    b = int(station_rng(seed, 2, 0).integers(0, 16))
    assert f2.backoff_slots == b
    assert abs(f2.tx_start_s - (end_s + aifs + b * SLOT_S)) <= EXACT_S
    assert f3 is not None and f3.backoff_slots == -1 and f3.tx_start_s == after_s


def test_full_queue_drops_and_counts_the_frame() -> None:
    pos = np.array([[0.0, 0.0], [30.0, 0.0]])
    net = make_network(pos, queue_limit=2)
    boxes = [net.send_at(1.0, 0) for _ in range(5)]
    net.env.run(until=2.0)
    sent = [b[0] for b in boxes]
    # The first goes on the air at once (idle medium), two wait, two are refused.
    assert [f is None for f in sent] == [False, False, False, True, True]
    c = net.stations[0].counters
    assert (c.queued, c.dropped, c.transmitted) == (3, 2, 3)
    frames = net.log.frames()
    assert int(np.sum(frames["cause"] == LossCause.QUEUE_FULL)) == 2
    assert np.all(np.isnan(frames["tx_start_s"][frames["cause"] == LossCause.QUEUE_FULL]))
    assert sorted(net.log.receptions()["frame_id"].tolist()) == [0, 1, 2]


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
            net.send_at(0.01 * k + 1e-4, (k + 1) % 3)  # during the first: it defers
        net.env.run(until=1.0)
    assert silent.deliveries == logged.deliveries
    assert len(logged.deliveries) == 80
