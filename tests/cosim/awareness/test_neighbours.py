"""Neighbour selection on constructed positions: creation, retirement, re-creation, N·k growth."""

from __future__ import annotations

import pytest

from cosim.awareness.neighbours import NeighbourRule, NeighbourTable

PERIOD_S = 0.1


def line(n: int, spacing_m: float = 10.0) -> list[tuple[float, float]]:
    return [(i * spacing_m, 0.0) for i in range(n)]


def round_of_frames(
    tables: list[NeighbourTable],
    positions: list[tuple[float, float]],
    now_s: float,
    heard: set[tuple[int, int]] | None = None,
) -> dict[int, list[int]]:
    """Every vehicle samples, then hears every other one (or the (receiver, sender) in heard)."""
    retired = {t.owner: t.own_sample(now_s, positions[t.owner]) for t in tables}
    for table in tables:
        for j, pos in enumerate(positions):
            if j == table.owner or (heard is not None and (table.owner, j) not in heard):
                continue
            if table.hear(j, now_s + 0.01, pos):
                table.track(j, now_s + 0.01)
    return retired


def test_rule_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="mode"):
        NeighbourRule("ring")
    with pytest.raises(ValueError, match="count"):
        NeighbourRule("nearest", count=0)
    with pytest.raises(ValueError, match="timeout"):
        NeighbourRule("radius", timeout_s=0.0)


def test_radius_creates_on_first_hearing_only_within_the_radius() -> None:
    table = NeighbourTable(0, 5, NeighbourRule("radius", radius_m=25.0))
    table.own_sample(0.0, (0.0, 0.0))
    assert table.hear(1, 0.01, (10.0, 0.0))  # the very first frame of vehicle 1
    assert table.track(1, 0.01) == 0
    assert not table.hear(1, 0.02, (10.0, 0.0))  # already tracked
    assert table.hear(2, 0.01, (25.0, 0.0))  # on the radius: selected (≤)
    assert not table.hear(3, 0.01, (25.001, 0.0))
    assert not table.hear(0, 0.01, (0.0, 0.0))  # never its own neighbour


def test_radius_uses_the_plane_distance() -> None:
    table = NeighbourTable(0, 3, NeighbourRule("radius", radius_m=5.0))
    table.own_sample(0.0, (1.0, 1.0))
    assert table.hear(1, 0.0, (4.0, 5.0))  # 3-4-5 triangle: exactly 5 m
    assert not table.hear(2, 0.0, (4.0, 5.01))


def test_retired_after_the_timeout_and_recreated_with_a_new_generation() -> None:
    table = NeighbourTable(0, 3, NeighbourRule("radius", radius_m=50.0, timeout_s=1.0))
    table.own_sample(0.0, (0.0, 0.0))
    assert table.hear(1, 0.05, (10.0, 0.0))
    table.track(1, 0.05)
    # vehicle 1 goes silent after 0.05 s: kept while 0.05 >= now - 1.0, retired just after
    for k in range(1, 11):
        assert table.own_sample(k * PERIOD_S, (0.0, 0.0)) == []
        assert 1 in table.tracked
    assert table.own_sample(1.1, (0.0, 0.0)) == [1]
    assert 1 not in table.tracked
    assert table.hear(1, 1.15, (10.0, 0.0))  # heard again: a new filter
    assert table.track(1, 1.15) == 1


def test_leaving_the_radius_retires_after_the_timeout_even_when_still_heard() -> None:
    table = NeighbourTable(0, 2, NeighbourRule("radius", radius_m=20.0, timeout_s=0.5))
    table.own_sample(0.0, (0.0, 0.0))
    assert table.hear(1, 0.01, (10.0, 0.0))
    table.track(1, 0.01)
    retired_at = None
    for k in range(1, 20):
        now_s = k * PERIOD_S
        out = table.own_sample(now_s, (0.0, 0.0))
        if out:
            retired_at = now_s
            break
        table.hear(1, now_s + 0.01, (30.0, 0.0))  # heard, but 30 m away from now on
    # last selected at 0.0 (own sample before it moved out): retired at the first sample > 0.5 s
    assert retired_at == pytest.approx(0.6)


def test_nearest_tracks_exactly_the_k_nearest_once_settled() -> None:
    n, k = 9, 2
    positions = line(n)
    tables = [
        NeighbourTable(i, n, NeighbourRule("nearest", count=k, timeout_s=0.3)) for i in range(n)
    ]
    for step in range(10):
        round_of_frames(tables, positions, step * PERIOD_S)
    for table in tables:
        i = table.owner
        by_distance = sorted((abs(i - j), j) for j in range(n) if j != i)
        assert table.tracked == {j for _, j in by_distance[:k]}


def test_nearest_replaces_a_neighbour_that_moved_away() -> None:
    table = NeighbourTable(0, 4, NeighbourRule("nearest", count=2, timeout_s=0.25))
    near = [(0.0, 0.0), (10.0, 0.0), (20.0, 0.0), (30.0, 0.0)]
    tables = [table]
    for step in range(5):
        round_of_frames(tables, near, step * PERIOD_S)
    assert table.tracked == {1, 2}
    moved = [(0.0, 0.0), (100.0, 0.0), (20.0, 0.0), (30.0, 0.0)]  # 1 drives off
    for step in range(5, 12):
        round_of_frames(tables, moved, step * PERIOD_S)
    assert table.tracked == {2, 3}
    assert table.generation.tolist() == [0, 1, 1, 1]


@pytest.mark.parametrize("k", [1, 4])
def test_filter_count_grows_as_n_times_k(k: int) -> None:
    counts = {}
    for n in (10, 20, 40):
        positions = line(n)
        tables = [
            NeighbourTable(i, n, NeighbourRule("nearest", count=k, timeout_s=0.3)) for i in range(n)
        ]
        for step in range(10):
            round_of_frames(tables, positions, step * PERIOD_S)
        counts[n] = sum(len(t.tracked) for t in tables)
    assert counts == {10: 10 * k, 20: 20 * k, 40: 40 * k}  # all-pairs: n (n - 1)


def test_radius_count_on_a_line() -> None:
    n = 30
    positions = line(n, spacing_m=10.0)
    tables = [NeighbourTable(i, n, NeighbourRule("radius", radius_m=25.0)) for i in range(n)]
    for step in range(3):
        round_of_frames(tables, positions, step * PERIOD_S)
    # within 25 m: 2 on each side, fewer at the two ends (1, 2 neighbours on one side)
    assert sum(len(t.tracked) for t in tables) == 4 * n - 2 * (2 + 1)


def test_only_heard_neighbours_get_filters() -> None:
    n = 5
    heard = {(0, 1), (1, 0), (2, 3)}
    tables = [NeighbourTable(i, n, NeighbourRule("radius", radius_m=1000.0)) for i in range(n)]
    for step in range(3):
        round_of_frames(tables, line(n), step * PERIOD_S, heard)
    assert [t.tracked for t in tables] == [{1}, {0}, {3}, set(), set()]


def test_bad_neighbour_keys_are_all_reported_with_their_dotted_names() -> None:
    from pathlib import Path

    from cosim.config.scenario import load_scenario
    from cosim.errors import ScenarioError

    path = Path(__file__).resolve().parents[3] / "scenarios" / "highway_platoon.toml"
    bad = [
        "awareness.neighbours=ring",
        "awareness.neighbour_count=0",
        "awareness.neighbour_radius_m=0",
        "awareness.neighbour_timeout_s=-1",
    ]
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path, bad)
    text = str(caught.value)
    for key in ("neighbours", "neighbour_count", "neighbour_radius_m", "neighbour_timeout_s"):
        assert f"awareness.{key}:" in text


def test_live_lost_sample_policies_with_a_neighbour_bank_are_refused() -> None:
    from pathlib import Path

    from cosim.config.scenario import load_scenario
    from cosim.errors import ScenarioError

    path = Path(__file__).resolve().parents[3] / "scenarios" / "highway_platoon.toml"
    with pytest.raises(ScenarioError, match=r"awareness\.lost_samples_live: applies to the all"):
        load_scenario(path, ["awareness.lost_samples_live=true"])
