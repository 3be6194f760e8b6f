"""Invariants of the medium over a long random run, checked from the log with plain loops.

The medium keeps running sums and a few shortcuts; here every quantity is rebuilt from the
records frame by frame: interference, SINR, carrier sense before each transmission, half duplex.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np
import pytest
from random_run import ACS, random_run

from channel.protocols import LossCause
from channel.registry import build
from cosim.net.edca import access_category
from cosim.net.phy import SPEED_OF_LIGHT_MPS

SAME_INSTANT_S = 1e-9
LOCKED = {LossCause.NONE, LossCause.INTERFERENCE, LossCause.BIT_ERRORS}


@pytest.fixture(scope="module")
def run() -> tuple[Any, dict[str, np.ndarray], dict[str, np.ndarray]]:
    net = random_run(seed=42)
    return net, net.log.frames(), net.log.receptions()


def _index(frames: dict[str, np.ndarray], rx: dict[str, np.ndarray]) -> tuple[dict, dict, dict]:
    """Per frame: (start, end, sender); per (frame, receiver): row; per station: its frames."""
    sent = frames["cause"] == LossCause.NONE
    span = {
        int(f): (float(a), float(b), int(s))
        for f, a, b, s in zip(
            frames["frame_id"][sent],
            frames["tx_start_s"][sent],
            frames["tx_end_s"][sent],
            frames["sender"][sent],
            strict=True,
        )
    }
    pairs = zip(rx["frame_id"].tolist(), rx["receiver"].tolist(), strict=True)
    row = {(f, r): k for k, (f, r) in enumerate(pairs)}
    own: dict[int, list[int]] = defaultdict(list)
    for f, (_a, _b, s) in span.items():
        own[s].append(f)
    return span, row, own


def _power_at_mw(
    station: int, t: float, span: dict, row: dict, rx: dict[str, np.ndarray], exclude: int = -1
) -> float:
    """Summed power (mW) at ``station`` at instant ``t`` of frames on air then (loop version)."""
    total = 0.0
    for f, (a, b, _s) in span.items():
        if f != exclude and a <= t < b and (f, station) in row:
            total += 10.0 ** (rx["rx_power_dbm"][row[(f, station)]] / 10.0)
    return total


def test_the_run_is_busy_enough_to_mean_something(run: Any) -> None:
    _net, frames, rx = run
    causes = {LossCause(c) for c in np.unique(rx["cause"])}
    assert {LossCause.NONE, LossCause.INTERFERENCE, LossCause.BELOW_SENSITIVITY} <= causes
    assert {LossCause.HALF_DUPLEX, LossCause.NOT_SYNCHRONISED} <= causes
    assert np.sum(frames["cause"] == LossCause.NONE) > 1000


def test_no_frame_is_received_by_its_sender_and_times_are_consistent(run: Any) -> None:
    _net, frames, rx = run
    assert not np.any(rx["sender"] == rx["receiver"])
    decoded = rx["cause"] == LossCause.NONE
    assert np.all(np.isnan(rx["rx_time_s"][~decoded]))
    span, _row, _own = _index(frames, rx)
    end = np.array([span[int(f)][1] for f in rx["frame_id"][decoded]])
    expected = end + rx["distance_m"][decoded] / SPEED_OF_LIGHT_MPS
    np.testing.assert_array_equal(rx["rx_time_s"][decoded], expected)


def test_deliveries_happen_at_the_logged_arrival_time(run: Any) -> None:
    net, _frames, rx = run
    decoded = rx["cause"] == LossCause.NONE
    logged = sorted(
        zip(rx["frame_id"][decoded].tolist(), rx["receiver"][decoded].tolist(), strict=True)
    )
    assert sorted((f, r) for f, r, _t, _now in net.deliveries) == logged
    for _f, _r, t, now in net.deliveries:
        assert t == now


def test_interference_and_sinr_equal_a_loop_over_overlapping_frames(run: Any) -> None:
    _net, frames, rx = run
    span, row, _own = _index(frames, rx)
    noise_mw = 10.0 ** (build("reception", "sinr", {}).noise_dbm / 10.0)
    checked = 0
    for (f, r), k in row.items():
        a, b, _s = span[f]
        instants = [a] + [a2 for g, (a2, _b2, _s2) in span.items() if g != f and a < a2 < b]
        peak = max(_power_at_mw(r, t, span, row, rx, exclude=f) for t in instants)
        signal = 10.0 ** (rx["rx_power_dbm"][k] / 10.0)
        expected_db = 10.0 * np.log10(signal / (noise_mw + peak))
        assert rx["sinr_db"][k] == pytest.approx(expected_db, abs=1e-9)
        checked += peak > 0.0
    assert checked > 500  # plenty of overlapped receptions


def test_no_station_transmits_while_it_senses_the_medium_busy(run: Any) -> None:
    net, frames, rx = run
    span, row, own = _index(frames, rx)
    ed_mw = 10.0 ** (net.medium.ed_threshold_dbm / 10.0)
    checked = 0
    for f, (t, _end, s) in span.items():
        aifs = access_category(ACS[s % 4]).aifs_s
        lo, hi = t - aifs, t - SAME_INSTANT_S
        # Own previous transmission ended at least AIFS earlier.
        for g in own[s]:
            if g != f and span[g][0] < t:
                assert span[g][1] <= lo + 1e-12
        for g, (a, b, _sg) in span.items():
            if g == f or (g, s) not in row or not (a < hi and b > lo):
                continue
            # Never decoding (locked on) a frame during the AIFS before transmitting.
            assert LossCause(rx["cause"][row[(g, s)]]) not in LOCKED, (f, g)
        instants = [lo] + [a for g, (a, _b, _s) in span.items() if lo < a < hi]
        for tau in instants:
            assert _power_at_mw(s, tau, span, row, rx) < ed_mw, (f, tau)
        checked += 1
    assert checked == len(span)


def test_half_duplex_and_synchronisation_causes_match_what_happened(run: Any) -> None:
    _net, frames, rx = run
    span, row, own = _index(frames, rx)
    sync_dbm = build("reception", "sinr", {}).sync_threshold_dbm(6.0)
    for (f, r), k in row.items():
        a, b, _s = span[f]
        cause = LossCause(rx["cause"][k])
        transmitted = any(span[h][0] < b and span[h][1] > a for h in own[r])
        if cause is LossCause.BELOW_SENSITIVITY:
            assert rx["rx_power_dbm"][k] < sync_dbm
            continue
        assert rx["rx_power_dbm"][k] >= sync_dbm
        # Half duplex iff it transmitted during the frame, unless it had already failed to
        # synchronise at the frame's start (the first cause is kept).
        if cause is LossCause.HALF_DUPLEX:
            assert transmitted, (f, r)
        elif transmitted:
            assert cause is LossCause.NOT_SYNCHRONISED, (f, r)
        if cause is LossCause.NOT_SYNCHRONISED:
            # Already locked on another decodable frame that started earlier and was on air.
            assert any(
                g != f
                and (g, r) in row
                and span[g][0] <= a < span[g][1]
                and rx["rx_power_dbm"][row[(g, r)]] >= sync_dbm
                for g in span
            )


def test_counters_agree_with_the_frame_table(run: Any) -> None:
    net, frames, _rx = run
    for st in net.stations:
        mine = frames["sender"] == st.index
        assert st.counters.transmitted == int(np.sum(mine & (frames["cause"] == LossCause.NONE)))
        assert st.counters.dropped == int(np.sum(mine & (frames["cause"] == LossCause.QUEUE_FULL)))
        assert st.counters.queued == st.counters.transmitted + st.queue_length


def _assert_same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_same_seed_gives_identical_logs_and_the_shortcuts_change_nothing(run: Any) -> None:
    _net, frames, rx = run
    again = random_run(seed=42)
    _assert_same(frames, again.log.frames())
    _assert_same(rx, again.log.receptions())
    general = random_run(seed=42, fast_paths=False)
    _assert_same(frames, general.log.frames())
    _assert_same(rx, general.log.receptions())
    other = random_run(seed=43, duration_s=0.5)
    assert not np.array_equal(other.log.frames()["tx_start_s"][:50], frames["tx_start_s"][:50])
