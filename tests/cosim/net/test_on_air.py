"""The on-air state (array code with shortcuts for an empty medium) equals a plain loop model.

Random sequences of frame starts and ends over a few stations, with random powers, are fed to
:class:`cosim.net.on_air.OnAirState` and to :class:`LoopAir` below, a per-station,
per-frame transcription of the rules in ``docs/mac-phy.md``; after every step the powers,
locks, carrier sense, busy/idle transitions, and at each end the frame's causes and peak
interference, must agree. Sequences alternate between an often-empty medium (the shortcuts)
and a crowded one (the general path).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from channel.protocols import LOSS_PRECEDENCE, LossCause
from cosim.net.on_air import OnAirState, combine_causes

CCA_DBM = -85.0
ED_DBM = -65.0


@dataclass
class LoopFrame:
    sender: int
    rx_dbm: dict[int, float]
    status: dict[int, int] = field(default_factory=dict)
    peak_mw: dict[int, float] = field(default_factory=dict)


class LoopAir:
    """The medium's rules, one station and one frame at a time."""

    def __init__(self, n: int, capture_db: float | None) -> None:
        self.n = n
        self.capture_db = capture_db
        self.frames: dict[int, LoopFrame] = {}
        self.transmitting = [False] * n
        self.locked: list[int | None] = [None] * n

    def power_mw(self, r: int, exclude: int | None = None) -> float:
        return sum(
            10 ** (f.rx_dbm[r] / 10)
            for fid, f in self.frames.items()
            if fid != exclude and r in f.rx_dbm
        )

    def busy(self, r: int) -> bool:
        return (
            self.transmitting[r]
            or self.locked[r] is not None
            or self.power_mw(r) >= 10 ** (ED_DBM / 10)
        )

    def _update_peaks(self) -> None:
        for fid, f in self.frames.items():
            for r in f.rx_dbm:
                f.peak_mw[r] = max(f.peak_mw.get(r, 0.0), self.power_mw(r, exclude=fid))

    def begin(self, fid: int, s: int, rx_dbm: dict[int, float]) -> set[int]:
        before = [self.busy(i) for i in range(self.n)]
        self.locked[s] = None
        for g in self.frames.values():
            if s in g.rx_dbm:
                g.status[s] = int(LossCause.HALF_DUPLEX)
        self.transmitting[s] = True
        f = LoopFrame(s, dict(rx_dbm))
        for r, p in rx_dbm.items():
            f.status[r] = 0
            if self.transmitting[r]:
                f.status[r] = int(LossCause.HALF_DUPLEX)
            elif p >= CCA_DBM:
                old = self.locked[r]
                if old is None:
                    self.locked[r] = fid
                elif self.capture_db is not None and p >= (
                    self.frames[old].rx_dbm[r] + self.capture_db
                ):
                    if self.frames[old].status[r] == 0:
                        self.frames[old].status[r] = int(LossCause.COL)
                    self.locked[r] = fid
                else:
                    f.status[r] = int(LossCause.RXB)
        self.frames[fid] = f
        self._update_peaks()
        return {i for i in range(self.n) if i != s and self.busy(i) and not before[i]}

    def finish(self, fid: int) -> tuple[LoopFrame, set[int]]:
        before = [self.busy(i) for i in range(self.n)]
        f = self.frames.pop(fid)
        self.transmitting[f.sender] = False
        for r in range(self.n):
            if self.locked[r] == fid:
                self.locked[r] = None
        return f, {i for i in range(self.n) if before[i] and not self.busy(i)}


def _random_rx(rng: np.random.Generator, n: int, s: int) -> dict[int, float]:
    out = {}
    for r in range(n):
        if r != s and rng.random() < 0.8:  # some stations outside the cut-off
            out[r] = float(rng.uniform(-100.0, -50.0))
    return out


@pytest.mark.parametrize("capture_db", [None, 6.0])
@pytest.mark.parametrize("seed", range(6))
def test_on_air_state_equals_the_loop_model(seed: int, capture_db: float | None) -> None:
    rng = np.random.default_rng(seed)
    n = 7
    air = OnAirState(n, CCA_DBM, ED_DBM, capture_db)
    ref = LoopAir(n, capture_db)
    crowd = 2 if seed % 2 == 0 else 5  # often an empty medium, or several frames at once
    fid = 0
    t = 0.0
    empty_begins = general_begins = 0
    for _step in range(400):
        t += float(rng.exponential(1e-4))
        idle = [i for i in range(n) if not ref.transmitting[i]]
        if ref.frames and (len(ref.frames) >= crowd or not idle or rng.random() < 0.4):
            done = int(rng.choice(sorted(ref.frames)))
            got_frame, got_idle, sender_idle = air.finish(done, t)
            want_frame, want_idle = ref.finish(done)
            assert set(got_idle.tolist()) == want_idle - {want_frame.sender}
            assert sender_idle == (not ref.busy(want_frame.sender))
            for k, r in enumerate(got_frame.receivers.tolist()):
                assert got_frame.status[k] == want_frame.status[r], (done, r)
                assert got_frame.peak_interference_mw[k] == pytest.approx(
                    want_frame.peak_mw[r], rel=1e-9, abs=1e-18
                )
        else:
            s = int(rng.choice(idle))
            rx = _random_rx(rng, n, s)
            receivers = np.array(sorted(rx), dtype=np.intp)
            rx_dbm = np.array([rx[r] for r in receivers.tolist()])
            window = np.full(receivers.shape[0], 1e-5)
            if air.frames:
                general_begins += 1
            else:
                empty_begins += 1
            turned = air.begin(fid, s, receivers, rx_dbm, 10 ** (rx_dbm / 10), window, t)
            want = ref.begin(fid, s, rx)
            assert set(turned.tolist()) == want
            assert np.all(air.busy_edge_s[turned] == t)
            fid += 1
        for i in range(n):
            assert air.transmitting[i] == ref.transmitting[i]
            assert air.busy[i] == ref.busy(i), (i, t)
            assert (air.locked[i] if air.locked[i] >= 0 else None) == ref.locked[i]
            assert air.power_mw[i] == pytest.approx(ref.power_mw(i), rel=1e-9, abs=1e-15)
    assert empty_begins > (50 if crowd == 2 else 5) and general_begins > (20 if crowd == 2 else 100)


def test_busy_time_integrates_the_busy_periods() -> None:
    air = OnAirState(3, CCA_DBM, ED_DBM)
    one = np.array([1, 2], dtype=np.intp)
    air.begin(0, 0, one, np.array([-60.0, -90.0]), 10 ** (np.array([-60.0, -90.0]) / 10),
              np.zeros(2), 1.0)  # fmt: skip
    assert air.frames[0].alone
    air.finish(0, 1.5)
    np.testing.assert_allclose(air.busy_time_until(2.0), [0.5, 0.5, 0.0])
    assert air.idle_since_s[0] == air.idle_since_s[1] == 1.5 and air.idle_since_s[2] == -math.inf


def test_combine_causes_follows_the_precedence_loop() -> None:
    rng = np.random.default_rng(5)
    n = 5000
    model = rng.choice([0, int(LossCause.PRO), int(LossCause.COL)], n).astype(np.int8)
    status = rng.choice(
        [0, int(LossCause.HALF_DUPLEX), int(LossCause.RXB), int(LossCause.COL)], n
    ).astype(np.int8)
    detected = rng.random(n) < 0.8
    got = combine_causes(model, status, True, detected)
    for k in range(n):
        applicable = {int(model[k]), int(status[k])} - {0}
        if not detected[k]:
            applicable.add(int(LossCause.SEN))
        want = next((int(c) for c in LOSS_PRECEDENCE if int(c) in applicable), 0)
        assert got[k] == want
    untouched = combine_causes(model, np.zeros(n, dtype=np.int8), False, detected)
    np.testing.assert_array_equal(untouched, np.where(detected, model, int(LossCause.SEN)))
