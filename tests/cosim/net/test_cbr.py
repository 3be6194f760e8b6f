"""Channel busy ratio (ETSI TS 102 687) equals the busy fraction rebuilt from the frame log.

Per station, busy = own transmission, or total received power of the frames on the air there
≥ −85 dBm; CBR = busy time per 100 ms window / 100 ms. The reference sweeps each station's
power steps from the log's (frame, receiver) rows and the frame table, with plain loops.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from random_run import random_run

from channel.protocols import LossCause

THRESHOLD_MW = 10 ** (-85.0 / 10)
WINDOW_S = 0.1


@pytest.fixture(scope="module")
def run() -> Any:
    return random_run(seed=7, duration_s=2.0, rate_hz=60.0)


def _busy_intervals(station: int, frames: dict, rx: dict) -> list[tuple[float, float]]:
    sent = frames["cause"] == LossCause.NONE
    steps: list[tuple[float, int, float]] = []  # (time, +1/-1 own tx, ± power)
    for f, s, a, b in zip(
        frames["frame_id"][sent], frames["sender"][sent],
        frames["tx_start_s"][sent], frames["tx_end_s"][sent], strict=True,
    ):  # fmt: skip
        if s == station:
            steps += [(float(a), 1, 0.0), (float(b), -1, 0.0)]
        rows = np.flatnonzero((rx["frame_id"] == f) & (rx["receiver"] == station))
        for k in rows.tolist():
            p = 10 ** (rx["rx_power_dbm"][k] / 10)
            steps += [(float(a), 0, p), (float(b), 0, -p)]
    steps.sort(key=lambda x: x[0])
    out: list[tuple[float, float]] = []
    own = 0
    power = 0.0
    start: float | None = None
    i = 0
    while i < len(steps):
        t = steps[i][0]
        while i < len(steps) and steps[i][0] == t:  # every change at this instant
            own += steps[i][1]
            power += steps[i][2]
            i += 1
        busy = own > 0 or power >= THRESHOLD_MW * (1 - 1e-12)
        if busy and start is None:
            start = t
        elif not busy and start is not None:
            out.append((start, t))
            start = None
    assert start is None
    return out


def test_cbr_equals_the_busy_fraction_rebuilt_from_the_frame_log(run: Any) -> None:
    frames, rx = run.log.frames(), run.log.receptions()
    end_s = run.env.now
    ratios = run.medium.cbr.ratios(end_s)
    n_windows = int(end_s / WINDOW_S + 1e-9)
    assert ratios.shape == (len(run.stations), n_windows)
    for station in range(len(run.stations)):
        expected = np.zeros(n_windows)
        for a, b in _busy_intervals(station, frames, rx):
            for w in range(n_windows):
                lo, hi = w * WINDOW_S, (w + 1) * WINDOW_S
                expected[w] += max(0.0, min(b, hi) - max(a, lo))
        np.testing.assert_allclose(ratios[station], expected / WINDOW_S, atol=1e-9)
    assert ratios.mean() > 0.05  # a loaded channel, not a trivial zero


def test_carrier_sense_busy_time_lies_between_own_airtime_and_cbr_busy_time(run: Any) -> None:
    frames = run.log.frames()
    sent = frames["cause"] == LossCause.NONE
    busy_s = run.medium.busy_time_s()
    cbr_busy_s = run.medium.cbr.ratios(run.env.now).sum(axis=1) * WINDOW_S
    for station in range(len(run.stations)):
        mine = sent & (frames["sender"] == station)
        own_s = float(np.sum(frames["tx_end_s"][mine] - frames["tx_start_s"][mine]))
        assert own_s - 1e-9 <= busy_s[station] <= cbr_busy_s[station] + 1e-9
    assert np.any(busy_s < cbr_busy_s - 1e-3)  # energy between −85 and −65 dBm, not locked on


@pytest.mark.parametrize(("start_s", "end_s"), [(0.01, 0.07), (0.05, 0.33), (0.0999, 0.1001)])
def test_one_station_transitions_add_what_the_array_ones_add(start_s: float, end_s: float) -> None:
    from cosim.net.cbr import BusyRatioTracker

    one, many = BusyRatioTracker(3), BusyRatioTracker(3)
    one.turn_busy_one(1, start_s)
    many.turn_busy(np.array([1]), start_s)
    one.turn_idle_one(1, end_s)
    many.turn_idle(np.array([1]), end_s)
    np.testing.assert_array_equal(one.ratios(0.4), many.ratios(0.4))
    assert one.ratios(0.4)[1].sum() * WINDOW_S == pytest.approx(end_s - start_s, abs=1e-15)
