"""Channel rows for candidates only give the same decisions as rows over all N stations.

The medium evaluates path loss, shadowing, fading and reception only for the stations within a
sender's power reach (:meth:`cosim.net.links.LinkTable.reach_m`, a neighbour query on sorted x)
and reuses the frozen shadowing of parked pairs. The reference is the medium's all-N path (taken
when a subscriber wants out-of-range rows: every station's gains, as before) with a shadowing
model that is never reused. The draws are counter-based (shadowing) or drawn for every station
either way (v1 fading), so on a seeded scenario the decisions must be bitwise equal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest
import simpy

from channel.path_loss import FriisPathLoss, LogDistancePathLoss
from channel.reception import SinrReception, ThresholdReception
from channel.registry import build
from channel.shadowing import LogNormalShadowing
from channel.winner import WinnerB1LosPathLoss
from cosim.net.link_stages import LinkStages
from cosim.net.links import LinkTable
from cosim.net.medium import Medium
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog

FREQ_HZ = 5.89e9


@dataclass(frozen=True)
class EveryFrameShadowing(LogNormalShadowing):
    """The same model, but never reused by the medium (evaluated at every frame)."""

    frozen_when_still: ClassVar[bool] = False


def _run(
    *,
    full_rows: bool,
    reception: Any,
    shadowing: Any,
    fading: str = "none",
    moving: bool = False,
    n: int = 48,
    length_m: float = 2400.0,
    sim_s: float = 1.0,
) -> dict[str, np.ndarray]:
    env = simpy.Environment()
    x = np.arange(n) * (length_m / n)
    speeds = np.where(np.arange(n) % 2 == 0, 30.0, 22.0) if moving else np.zeros(n)
    state = {"pos": np.column_stack([x, np.zeros(n)])}
    seeds = np.random.SeedSequence(11).spawn(4 * n)
    gens = [np.random.default_rng(s) for s in seeds]
    names = [f"v{i}" for i in range(n)]
    stages = LinkStages(
        build("fading", fading, {}), shadowing, gens[:n], names, lambda: env.now, FREQ_HZ, 99
    )
    stages.on_motion(state["pos"], speeds)
    log = FrameLog(wants_out_of_range=full_rows)
    medium = Medium(
        env, lambda: state["pos"], WinnerB1LosPathLoss(), stages, reception, FREQ_HZ,
        np.full(n, 23.0), gens[:n], gens[n : 2 * n], cutoff_dbm=-100.0, subscribers=(log,),
        period_x_m=length_m,
    )  # fmt: skip
    stations = [Station(env, medium, i, "AC_BE", 18.0, rng=gens[2 * n + i]) for i in range(n)]

    def beacon(i: int) -> Any:
        rng = gens[3 * n + i]
        yield env.timeout(float(rng.uniform(0.0, 0.1)))
        while True:
            stations[i].send(220, None)
            yield env.timeout(0.1 + float(rng.uniform(0.0, 0.001)))

    def motion() -> Any:
        while True:
            yield env.timeout(0.1)
            pos = state["pos"].copy()
            pos[:, 0] = np.mod(pos[:, 0] + speeds * 0.1, length_m)
            state["pos"] = pos
            stages.on_motion(pos, speeds)

    for i in range(n):
        env.process(beacon(i))
    if moving:
        env.process(motion())
    env.run(until=sim_s)
    return log.receptions()


def _by_key(rx: dict[str, np.ndarray]) -> dict[tuple[int, int], tuple[Any, ...]]:
    cols = ("cause", "rx_time_s", "distance_m", "rx_power_dbm", "sinr_db")
    return {
        (int(f), int(r)): tuple(rx[c][k] for c in cols)
        for k, (f, r) in enumerate(zip(rx["frame_id"], rx["receiver"], strict=True))
    }


def _assert_same_decisions(cand: dict[str, np.ndarray], full: dict[str, np.ndarray]) -> None:
    got, want = _by_key(cand), _by_key(full)
    assert len(got) > 1000
    assert set(got) <= set(want)
    for key, row in got.items():
        np.testing.assert_array_equal(np.array(row), np.array(want[key]), err_msg=str(key))
    extra = [want[k] for k in set(want) - set(got)]
    assert extra, "the cut-off must exclude some stations for this test to mean anything"
    # what only the all-N rows have: out-of-range rows, never decoded
    assert all(np.isnan(row[1]) for row in extra)


@pytest.mark.parametrize("reception", [ThresholdReception(), SinrReception(noise_figure_db=9.0)])
def test_parked_with_shadowing_bitwise(reception: Any) -> None:
    cand = _run(full_rows=False, reception=reception, shadowing=LogNormalShadowing(sigma_db=3.0))
    full = _run(full_rows=True, reception=reception, shadowing=EveryFrameShadowing(sigma_db=3.0))
    _assert_same_decisions(cand, full)


def test_moving_with_rayleigh_fading_bitwise() -> None:
    kwargs: dict[str, Any] = {
        "reception": SinrReception(noise_figure_db=9.0),
        "fading": "rayleigh",
        "moving": True,
    }
    cand = _run(full_rows=False, shadowing=build("shadowing", "none", {}), **kwargs)
    full = _run(full_rows=True, shadowing=build("shadowing", "none", {}), **kwargs)
    _assert_same_decisions(cand, full)


def test_neighbour_query_finds_exactly_the_stations_above_the_cut_off() -> None:
    rng = np.random.default_rng(4)
    n = 300
    for period, model in (
        (3000.0, WinnerB1LosPathLoss()),
        (None, FriisPathLoss()),
        (None, LogDistancePathLoss(exponent=3.5)),
        (1000.0, LogDistancePathLoss(exponent=2.0)),  # reach beyond half the ring: all
    ):
        pos = np.column_stack([rng.uniform(0.0, 3000.0, n), rng.uniform(-10.0, 10.0, n)])
        pos[7] = pos[6]  # co-located
        active = rng.random(n) > 0.1
        table = LinkTable(pos.copy, model, FREQ_HZ, n, -95.0, 1.0, 0.0, period)
        table.set_active(active)
        table.refresh()
        for power in (23.0, 10.0, -5.0):
            for s in range(0, n, 7):
                got = table.links(s, power)
                dist, gain = table._gains_of(s, None)  # every station: the reference
                want = np.flatnonzero((gain + power >= -95.0) & active & (np.arange(n) != s))
                np.testing.assert_array_equal(got.receivers, want)
                np.testing.assert_array_equal(got.mean_rx_dbm, gain[want] + power)
                np.testing.assert_array_equal(got.distance_m, dist[want])


@pytest.mark.parametrize(
    "model", [WinnerB1LosPathLoss(), FriisPathLoss(), LogDistancePathLoss(exponent=3.0)]
)
def test_the_reach_bounds_the_power_above_the_cut_off(model: Any) -> None:
    table = LinkTable(lambda: np.zeros((2, 2)), model, FREQ_HZ, 2, -110.0, 1.0)
    for power in (33.0, 23.0, 0.0):
        reach = table.reach_m(power)
        beyond = reach * np.geomspace(1.0, 1e3, 20_001)
        assert np.all(model.gain_db(beyond, FREQ_HZ) + power < -110.0)
        # and it is tight: within 0.2 % of the reach the power is still at the cut-off
        assert model.gain_db(np.array([reach / 1.0035]), FREQ_HZ)[0] + power >= -110.0


def test_a_frozen_row_is_reused_only_while_nobody_moves() -> None:
    n = 6
    pos = np.column_stack([np.arange(n) * 20.0, np.zeros(n)])
    names = [f"v{i}" for i in range(n)]
    gens = [np.random.default_rng(i) for i in range(n)]

    def stages(model: Any) -> LinkStages:
        st = LinkStages(build("fading", "none", {}), model, gens, names, lambda: 0.0, FREQ_HZ, 5)
        st.on_motion(pos, np.zeros(n))
        return st

    cached, every = stages(LogNormalShadowing()), stages(EveryFrameShadowing())
    receivers = np.array([1, 2, 4])
    first = cached.next_row(0, receivers)
    np.testing.assert_array_equal(first[1], every.next_row(0, receivers)[1])
    cached.on_motion(pos, np.zeros(n))  # a motion tick where nobody moved
    assert cached.next_row(0, receivers)[1] is first[1]
    np.testing.assert_array_equal(every.next_row(0, receivers)[1], first[1])
    moved = pos + np.array([100.0, 0.0])  # everyone 100 m on: 4 decorrelation distances
    cached.on_motion(moved, np.full(n, 10.0))
    after = cached.next_row(0, receivers)[1]
    assert after is not first[1]
    assert np.all(after != first[1])
