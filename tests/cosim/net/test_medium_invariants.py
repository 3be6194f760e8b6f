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
LOCKED = {LossCause.NONE, LossCause.COL, LossCause.PRO}
"""Causes at a receiver that was locked on the frame for all of it."""
CCA_DBM = -85.0
WINDOW_BASE_S = 8e-6 + 2e-6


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
    assert {LossCause.NONE, LossCause.COL, LossCause.SEN} <= causes
    assert {LossCause.HALF_DUPLEX, LossCause.RXB} <= causes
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
    # Over the AIFS before each transmission the station was neither locked on a frame nor
    # above energy detection, except for frames that began less than W = 10 µs + d/c before
    # it transmitted (it could not have sensed them yet: those collide).
    net, frames, rx = run
    span, row, own = _index(frames, rx)
    ed_mw = 10.0 ** (net.medium.ed_threshold_dbm / 10.0)
    checked = unseen = 0
    for f, (t, _end, s) in span.items():
        aifs = access_category(ACS[s % 4]).aifs_s
        lo, hi = t - aifs, t - SAME_INSTANT_S
        for g in own[s]:  # its own previous transmission ended at least AIFS earlier
            if g != f and span[g][0] < t:
                assert span[g][1] <= lo + 1e-12
        seen = set()
        for g, (a, b, _sg) in span.items():
            if g == f or (g, s) not in row or not (a < hi and b > lo):
                continue
            w = WINDOW_BASE_S + rx["distance_m"][row[(g, s)]] / SPEED_OF_LIGHT_MPS
            if t - a < w:
                unseen += 1
                continue
            seen.add(g)
            assert LossCause(rx["cause"][row[(g, s)]]) not in LOCKED, (f, g)
        instants = [lo] + [span[g][0] for g in seen if lo < span[g][0] < hi]
        for tau in instants:
            power = sum(
                10.0 ** (rx["rx_power_dbm"][row[(g, s)]] / 10.0)
                for g in seen
                if span[g][0] <= tau < span[g][1]
            )
            assert power < ed_mw, (f, tau)
        checked += 1
    assert checked == len(span)
    assert unseen > 0  # the run has transmissions inside someone's collision window


def test_causes_match_what_happened_at_each_receiver(run: Any) -> None:
    # SEN iff below preamble detection; else HALF_DUPLEX iff the receiver transmitted during
    # the frame; else RXB only if it was locked on an earlier frame still on the air; COL only
    # with another frame overlapping there.
    _net, frames, rx = run
    span, row, own = _index(frames, rx)
    for (f, r), k in row.items():
        a, b, _s = span[f]
        cause = LossCause(rx["cause"][k])
        transmitted = any(span[h][0] < b and span[h][1] > a for h in own[r])
        if rx["rx_power_dbm"][k] < CCA_DBM:
            assert cause is LossCause.SEN, (f, r)
            continue
        assert cause is not LossCause.SEN
        assert (cause is LossCause.HALF_DUPLEX) == transmitted, (f, r)
        if cause is LossCause.RXB:
            assert any(
                g != f
                and (g, r) in row
                and span[g][0] <= a < span[g][1]
                and rx["rx_power_dbm"][row[(g, r)]] >= CCA_DBM
                and LossCause(rx["cause"][row[(g, r)]]) in LOCKED
                for g in span
            ), (f, r)
        if cause is LossCause.COL:
            assert any(
                g != f and (g, r) in row and span[g][0] < b and span[g][1] > a for g in span
            ), (f, r)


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


def test_same_seed_gives_identical_logs(run: Any) -> None:
    _net, frames, rx = run
    again = random_run(seed=42)
    _assert_same(frames, again.log.frames())
    _assert_same(rx, again.log.receptions())
    other = random_run(seed=43, duration_s=0.5)
    assert not np.array_equal(other.log.frames()["tx_start_s"][:50], frames["tx_start_s"][:50])
