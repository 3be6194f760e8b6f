"""ONE ExternalMovement: the shipped fixture read as ONE would place its nodes, and export."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.worlds.log_world import LogWorld
from agents.worlds.one_movement import format_one_movement, read_one_movement
from agents.worlds.vehicle_log import LogFormatError

FIXTURE = Path(__file__).resolve().parents[3] / "scenarios" / "logs" / "one_three_nodes.txt"


def at(world: LogWorld, time_s: float, dt_s: float = 0.1) -> np.ndarray:
    while world.time_s < time_s - 1e-9:
        world.step(dt_s)
    return world.positions_m()


def test_fixture_positions_by_hand() -> None:
    logs = read_one_movement(FIXTURE)
    # ids are text, in the order of their first lines; the header's minTime 100, minX 1000,
    # minY 2000 are subtracted; both comment lines (one right after the header) are skipped
    assert [log.name for log in logs] == ["n1", "n2", "3"]
    n1 = logs[0]
    np.testing.assert_array_equal(n1.times_s, [0, 5, 10, 12.5, 15, 20, 30, 40, 50, 60])
    np.testing.assert_array_equal(n1.channels["x_m"][:4], [50, 100, 150, 175])
    np.testing.assert_array_equal(n1.channels["y_m"], 3.5)
    world = LogWorld(logs)
    p = at(world, 7.3)
    # n1: between (5 s, 100 m) and (10 s, 150 m): 100 + 10·2.3 = 123 m
    # n2: 20 + 12·7.3 = 107.6 m at y 7; node "3": rows every 10 s, 8·7.3 = 58.4 m
    np.testing.assert_allclose(p, [[123.0, 3.5], [107.6, 7.0], [58.4, 3.5]], atol=1e-9)
    p = at(world, 25.0)
    # node "3" moves to y 4.0 at 30 s: half way at 25 s
    np.testing.assert_allclose(p[2], [200.0, 3.75], atol=1e-9)
    assert world.active().all()


def test_absolute_values_without_normalisation() -> None:
    logs = read_one_movement(FIXTURE, normalize=False)
    assert logs[0].times_s[0] == 100.0
    assert logs[0].channels["x_m"][0] == 1050.0
    assert logs[2].channels["y_m"][-1] == 2004.0


def test_non_uniform_intervals_and_vehicles_that_come_and_go(tmp_path: Path) -> None:
    path = tmp_path / "m.txt"
    path.write_text("0 10 0 100 0 100\n0 a 0 0\n  # indented comment\n2 b 5 5\n3 a 3 0\n4 b 9 5\n")
    world = LogWorld(read_one_movement(path))
    assert list(world.active()) == [True, False]
    at(world, 2.0)
    assert list(world.active()) == [True, True]
    at(world, 3.5)
    assert list(world.active()) == [False, True]
    np.testing.assert_allclose(world.positions_m()[1], [8.0, 5.0], atol=1e-9)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0 10 0 100 0\n0 a 1 1\n", "row 1, column header: expected at least 6 numbers"),
        ("0 10 0 100 0 100\n0 a 1\n", "row 2, column y: missing"),
        ("0 10 0 100 0 100\n0 a x 1\n", "row 2, column x: expected a finite number, got 'x'"),
        ("0 10 0 100 0 100\n1 a 1 1\n0 a 1 1\n", "row 3, column time: time goes back"),
        ("0 10 0 100 0 100\n1 a 1 1\n1 a 2 1\n", "row 3, column time: duplicate"),
    ],
)
def test_bad_lines(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(LogFormatError) as info:
        read_one_movement(path)
    (problem,) = info.value.problems
    assert problem[1].startswith(f"{path}: ") and expected in problem[1]


def test_export_then_import_equals_the_original_after_the_header_offset(tmp_path: Path) -> None:
    rng = np.random.default_rng(11)
    t = np.repeat(np.arange(0.0, 3.0, 0.02), 2)
    ids = ["a", "b"] * (t.size // 2)
    x = rng.uniform(-500, 500, t.size) / 3.0
    y = rng.uniform(-500, 500, t.size) / 7.0
    path = tmp_path / "out.txt"
    path.write_text(format_one_movement(t, ids, x, y))
    logs = {log.name: log for log in read_one_movement(path)}
    header = [float(v) for v in path.read_text().splitlines()[0].split()]
    assert header == [t.min(), t.max(), x.min(), x.max(), y.min(), y.max()]
    for k, name in enumerate(["a", "b"]):
        np.testing.assert_allclose(logs[name].channels["x_m"] + x.min(), x[k::2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(logs[name].channels["y_m"] + y.min(), y[k::2], rtol=0, atol=1e-9)
    exact = {log.name: log for log in read_one_movement(path, normalize=False)}
    np.testing.assert_array_equal(exact["a"].channels["x_m"], x[0::2])
    np.testing.assert_array_equal(exact["b"].times_s, t[1::2])
