"""Link table: every sender's links of a snapshot, computed at once, equal a per-pair loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.path_loss import FriisPathLoss, LogDistancePathLoss
from cosim.net.links import LinkTable, PositionsShapeError
from cosim.net.phy import SPEED_OF_LIGHT_MPS

FREQ_HZ = 5.9e9
CUTOFF_DBM = -80.0
MIN_DISTANCE_M = 1.0


def loop_links(
    pos: np.ndarray, tx_dbm: np.ndarray, sender: int, path_loss: FriisPathLoss
) -> dict[str, list[float] | list[int]]:
    """Straightforward per-pair version of one sender's links."""
    out: dict[str, list[float] | list[int]] = {
        "receivers": [], "distance_m": [], "delay_s": [], "mean_rx_dbm": [], "mean_rx_mw": []
    }  # fmt: skip
    for r in range(pos.shape[0]):
        if r == sender:
            continue
        d = math.hypot(pos[r, 0] - pos[sender, 0], pos[r, 1] - pos[sender, 1])
        gain = float(path_loss.gain_db(np.array([max(d, MIN_DISTANCE_M)]), FREQ_HZ)[0])
        p_dbm = tx_dbm[sender] + gain
        if p_dbm >= CUTOFF_DBM:
            out["receivers"].append(r)  # type: ignore[arg-type]
            out["distance_m"].append(d)
            out["delay_s"].append(d / SPEED_OF_LIGHT_MPS)
            out["mean_rx_dbm"].append(p_dbm)
            out["mean_rx_mw"].append(10 ** (p_dbm / 10))
    return out


def snapshots(n: int, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    first = rng.uniform(0.0, 400.0, (n, 2))
    first[4] = first[3] + 0.2  # co-located pair: clamped to MIN_DISTANCE_M before path loss
    return [first + k * rng.uniform(-3.0, 3.0, (n, 2)) for k in range(count)]


@pytest.mark.parametrize("path_loss", [FriisPathLoss(), LogDistancePathLoss(exponent=3.0)])
def test_links_equal_a_per_pair_loop(path_loss: FriisPathLoss) -> None:
    rng = np.random.default_rng(3)
    n = 13
    tx_dbm = rng.uniform(10.0, 23.0, n)
    current = {"pos": np.zeros((n, 2))}
    table = LinkTable(lambda: current["pos"], path_loss, FREQ_HZ, n, CUTOFF_DBM, MIN_DISTANCE_M)
    for pos in snapshots(n, rng, 3):
        current["pos"] = pos
        table.refresh()
        for sender in [5, 0, 12, 3, 4, 1, 2, 6, 7, 8, 9, 10, 11]:  # any order of first use
            got = table.links(sender, float(tx_dbm[sender]))
            want = loop_links(pos, tx_dbm, sender, path_loss)
            assert got.sender == sender
            assert got.receivers.tolist() == want["receivers"]
            for key in ("distance_m", "delay_s", "mean_rx_dbm", "mean_rx_mw"):
                np.testing.assert_allclose(getattr(got, key), want[key], rtol=1e-12, atol=0.0)
            others = [r for r in range(n) if r != sender]
            assert got.out_of_range().tolist() == sorted(set(others) - set(want["receivers"]))
            assert got.within.tolist() == [r in want["receivers"] for r in range(n)]
            np.testing.assert_allclose(
                got.all_distance_m[others], np.hypot(*(pos[others] - pos[sender]).T), rtol=1e-12
            )
            assert table.links(sender, float(tx_dbm[sender])) is got  # cached until a move
            # Per-frame power: another power for the same sender, from the cached gains.
            other = tx_dbm.copy()
            other[sender] -= 7.5
            low = table.links(sender, float(other[sender]))
            want_low = loop_links(pos, other, sender, path_loss)
            assert low.receivers.tolist() == want_low["receivers"]
            np.testing.assert_allclose(low.mean_rx_dbm, want_low["mean_rx_dbm"], rtol=1e-12)
            assert table.links(sender, float(tx_dbm[sender])) is got


def test_inactive_stations_are_never_candidates_nor_out_of_range() -> None:
    pos = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 30.0], [5000.0, 0.0]])
    table = LinkTable(lambda: pos, FriisPathLoss(), FREQ_HZ, 4, -80.0, 1.0)
    table.refresh()
    assert table.links(0, 20.0).receivers.tolist() == [1, 2]
    assert table.links(0, 20.0).out_of_range().tolist() == [3]
    table.set_active(np.array([True, False, True, False]))
    assert table.links(0, 20.0).receivers.tolist() == [2]
    assert table.links(0, 20.0).out_of_range().tolist() == []


def test_all_in_range_and_single_station() -> None:
    pos = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 30.0]])
    table = LinkTable(lambda: pos, FriisPathLoss(), FREQ_HZ, 3, -200.0, 1.0)
    table.refresh()
    assert table.links(1, 20.0).receivers.tolist() == [0, 2]
    assert table.links(1, 20.0).out_of_range().shape == (0,)
    alone = LinkTable(lambda: pos[:1], FriisPathLoss(), FREQ_HZ, 1, -200.0, 1.0)
    alone.refresh()
    assert alone.links(0, 20.0).receivers.shape == (0,)
    assert alone.links(0, 20.0).out_of_range().shape == (0,)


def test_moved_positions_recompute_and_unchanged_positions_reuse() -> None:
    pos = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 30.0]])
    table = LinkTable(lambda: pos, FriisPathLoss(), FREQ_HZ, 3, -200.0, MIN_DISTANCE_M)
    table.refresh()
    first = table.links(0, 20.0)
    table.refresh()
    assert table.links(0, 20.0) is first
    pos[1, 0] = 20.0  # moved in place: noticed through the snapshot's bytes
    table.refresh()
    moved = table.links(0, 20.0)
    assert moved is not first
    np.testing.assert_allclose(moved.distance_m, [20.0, 30.0])
    np.testing.assert_allclose(first.distance_m, [10.0, 30.0])  # old links left untouched


def test_wrong_position_shape_raises() -> None:
    table = LinkTable(lambda: np.zeros((3, 3)), FriisPathLoss(), FREQ_HZ, 2, -90.0, 1.0)
    with pytest.raises(PositionsShapeError, match=r"shape \(2, 2\)"):
        table.refresh()
