"""Log replay: linear interpolation at the motion step, presence exactly over the rows' span."""

from __future__ import annotations

import numpy as np
import pytest

from agents.worlds.log_world import LogWorld
from agents.worlds.vehicle_log import VehicleLog


def log(name: str, times: list[float], x: list[float], **extra: list[float]) -> VehicleLog:
    t = np.array(times, dtype=float)
    labels = np.array(extra.pop("abnormal", [0] * len(times)), dtype=bool)
    channels = {"x_m": np.array(x, float), "y_m": np.zeros(t.size)}
    channels.update({k: np.array(v, float) for k, v in extra.items()})
    return VehicleLog(name, t, channels, labels)


def test_positions_are_linear_in_time_between_rows_and_exact_at_rows() -> None:
    world = LogWorld([log("a", [0.0, 0.3, 1.0], [0.0, 3.0, 10.0])])
    got = []
    for _ in range(10):
        world.step(0.1)
        got.append(world.positions_m()[0, 0])
    # 0.1 and 0.2 are 1/3 and 2/3 of the way to 3.0; from 0.3 on 10 m/s
    expected = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert got[2] == 3.0 and got[-1] == 10.0  # clock within 1 ns of a row: the row itself


def test_vehicle_is_active_exactly_between_its_first_and_last_rows() -> None:
    world = LogWorld(
        [log("always", [0.0, 5.0], [0.0, 5.0]), log("late", [1.0, 1.5, 2.0], [0.0, 1.0, 2.0])]
    )
    seen = [(round(world.time_s, 9), world.active()[1])]
    for _ in range(30):
        world.step(0.1)
        seen.append((round(world.time_s, 9), world.active()[1]))
    for t, active in seen:
        assert active == (1.0 <= t <= 2.0), t
    assert world.active()[0]
    np.testing.assert_array_equal(world.first_s, [0.0, 1.0])
    np.testing.assert_array_equal(world.last_s, [5.0, 2.0])
    assert world.positions_m()[1, 0] == 2.0  # holds its last row after leaving


def test_heading_interpolates_across_the_wrap_and_labels_are_held() -> None:
    world = LogWorld(
        [
            log(
                "a",
                [0.0, 1.0, 2.0],
                [0.0, 1.0, 2.0],
                heading_rad=[3.0, -3.0, -3.0],
                abnormal=[0, 1, 0],
                power_w=[10.0, 20.0, 30.0],
            )
        ]
    )
    world.step(0.25)
    # 3.0 → −3.0 the short way round through π (0.283 rad), not back through 0 (6 rad)
    assert world.state_of(0).heading_rad == pytest.approx(3.0 + 0.25 * (2 * np.pi - 6.0), abs=1e-12)
    world.step(0.5)
    assert world.state_of(0).heading_rad == pytest.approx(
        3.0 + 0.75 * (2 * np.pi - 6.0) - 2 * np.pi, abs=1e-12
    )
    state = world.state_of(0)
    assert not state.abnormal
    assert world.recorded_power_w(0) == pytest.approx(17.5)
    world.step(0.25)
    assert world.state_of(0).abnormal  # held from the row at 1.0
    world.step(0.5)
    assert world.state_of(0).abnormal
    assert world.recorded_power_w(0) == pytest.approx(25.0)


def test_vectorised_replay_equals_a_per_vehicle_loop() -> None:
    rng = np.random.default_rng(5)
    logs = []
    for k in range(6):
        t = np.sort(rng.uniform(0.0, 10.0, 30))
        logs.append(
            VehicleLog(
                f"v{k}",
                t,
                {"x_m": rng.normal(size=30), "y_m": rng.normal(size=30)},
                np.zeros(30, bool),
            )
        )
    world = LogWorld(logs)
    for _ in range(400):
        world.step(0.025)
        now = world.time_s
        for k, lg in enumerate(logs):
            x = np.interp(now, lg.times_s, lg.channels["x_m"])
            assert world.positions_m()[k, 0] == pytest.approx(x, abs=1e-12)
            assert world.active()[k] == (lg.times_s[0] - 1e-9 <= now <= lg.times_s[-1] + 1e-9)
