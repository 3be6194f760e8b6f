"""Parked, trace-replay and track worlds: the protocol, exact positions, interpolation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from agents.vehicle import VehicleConfigError, VehicleStates
from agents.worlds import (
    ParkedWorld,
    ParkedWorldConfig,
    Trace,
    TraceWorld,
    TraceWorldConfig,
    TrackWorld,
    TrackWorldConfig,
    World,
    build_world,
    emergency_stop_config,
    record_trace,
)


def test_parked_pair_at_exact_distance() -> None:
    world = build_world(ParkedWorldConfig(distance_m=137.5))
    assert isinstance(world, ParkedWorld) and isinstance(world, World)
    assert world.names == ("leader", "follower")
    p = world.positions_m()
    assert p.shape == (2, 2)
    assert float(np.hypot(*(p[1] - p[0]))) == 137.5
    world.step(0.1)
    world.step(0.1)
    assert world.time_s == pytest.approx(0.2)
    np.testing.assert_array_equal(world.positions_m(), p)
    s = world.states()
    assert not s.abnormal.any() and np.all(s.speed_mps == 0.0)


def test_parked_line_and_road_layouts() -> None:
    line = ParkedWorld(ParkedWorldConfig(layout="line", n_vehicles=5, line_length_m=200.0))
    np.testing.assert_array_equal(line.positions_m()[:, 0], [0.0, 50.0, 100.0, 150.0, 200.0])
    road = ParkedWorld(ParkedWorldConfig(layout="road", n_vehicles=4, spacing_m=120.0))
    p = road.positions_m()
    np.testing.assert_array_equal(p[:, 0], [0.0, 120.0, 240.0, 360.0])
    np.testing.assert_array_equal(p[:, 1], 0.0)
    assert road.names == ("leader", "follower_1", "follower_2", "follower_3")
    assert road.state_of(2).x_m == 240.0
    with pytest.raises(VehicleConfigError):
        ParkedWorldConfig(layout="ring")
    with pytest.raises(VehicleConfigError):
        ParkedWorldConfig(layout="line", n_vehicles=1)


def test_track_world_states_consistent(tmp_path: Path) -> None:
    world = TrackWorld(TrackWorldConfig(n_vehicles=3))
    for _ in range(30):
        world.step(0.05)
    states = world.states()
    for i, cart in enumerate(world.carts):
        row = world.state_of(i)
        assert row == states.state_of(i)
        assert (row.x_m, row.y_m) == tuple(cart.position)
    np.testing.assert_array_equal(world.positions_m(), np.column_stack([states.x_m, states.y_m]))
    positions = world.positions_m()
    positions[:] = 0.0  # a fresh array: the world is not affected
    assert world.positions_m()[0, 0] != 0.0
    with pytest.raises(VehicleConfigError):
        world.step(0.0)


@pytest.fixture(scope="module")
def recorded() -> tuple[Trace, float]:
    world = TrackWorld(emergency_stop_config(pedestrian_time_s=3.0))
    trace = record_trace(world, dt_s=0.02, n_steps=1000, record_every=5)  # 10 Hz, 20 s
    return trace, world.track.length_m


def test_trace_world_reproduces_records(recorded: tuple[Trace, float]) -> None:
    trace, lap = recorded
    assert trace.times_s.size == 201
    replay = TraceWorld(trace, arc_period_m=lap)
    for k in range(1, 201):
        replay.step(0.1)
        s = replay.states()
        for key in VehicleStates.FIELDS:
            if key == "arc_m":
                continue
            np.testing.assert_allclose(
                getattr(s, key), getattr(trace, key)[k], atol=1e-9, err_msg=key
            )
        gap = np.mod(s.arc_m - trace.arc_m[k] + lap / 2, lap) - lap / 2
        np.testing.assert_allclose(gap, 0.0, atol=1e-9)


def test_trace_world_positions_equal_states_whatever_is_read_first(
    recorded: tuple[Trace, float],
) -> None:
    trace, lap = recorded
    positions_first = TraceWorld(trace, arc_period_m=lap)
    states_first = TraceWorld(trace, arc_period_m=lap)
    for k in range(60):
        for world in (positions_first, states_first):
            world.step(0.07)
        pos = positions_first.positions_m()  # only x, y interpolated
        s = states_first.states()
        assert pos.tobytes() == np.c_[s.x_m, s.y_m].tobytes()  # bit for bit
        assert states_first.positions_m().tobytes() == pos.tobytes()
        pos[:] = np.nan  # a fresh array: changing it leaves the world alone
        assert np.isfinite(positions_first.positions_m()).all()
        if k % 2:
            np.testing.assert_array_equal(positions_first.states().x_m, s.x_m)


def test_trace_world_warns_once_past_the_end(
    recorded: tuple[Trace, float], caplog: pytest.LogCaptureFixture
) -> None:
    trace, lap = recorded
    world = TraceWorld(trace, arc_period_m=lap)
    world.step(float(trace.times_s[-1]))  # exactly the last record: no warning
    world.positions_m()
    assert not caplog.records
    last = world.states()
    for _ in range(3):
        world.step(0.5)
        np.testing.assert_array_equal(world.positions_m(), np.c_[last.x_m, last.y_m])
        world.states()
    warnings = [r for r in caplog.records if "past its end" in r.getMessage()]
    assert len(warnings) == 1
    assert not world.states().abnormal.flags.writeable  # shared with the world: read-only


def test_trace_world_interpolates_linearly() -> None:
    times = np.array([0.0, 1.0, 2.0])
    n = 2
    base = {key: np.zeros((3, n)) for key in VehicleStates.FIELDS}
    base["x_m"] = np.array([[0.0, 10.0], [2.0, 10.0], [6.0, 14.0]])
    base["speed_mps"] = np.array([[1.0, 0.0], [3.0, 2.0], [3.0, 2.0]])
    base["heading_rad"] = np.array([[3.0, 0.0], [-3.0, 0.2], [-2.9, 0.4]])  # crosses ±π
    base["arc_m"] = np.array([[135.0, 1.0], [1.0, 2.0], [3.0, 3.0]])  # wraps at 136 m
    base["abnormal"] = np.array([[False, False], [True, False], [True, True]])
    trace = Trace(("a", "b"), times, **base)
    world = TraceWorld(trace, arc_period_m=136.0)
    world.step(0.25)
    s = world.states()
    np.testing.assert_allclose(s.x_m, [0.5, 10.0])
    np.testing.assert_allclose(s.speed_mps, [1.5, 0.5])
    # heading goes the short way through π: 3 → 2π − 3 in unwrapped terms
    expected_heading = 3.0 + 0.25 * (2 * math.pi - 6.0)
    np.testing.assert_allclose(s.heading_rad, [expected_heading, 0.05], atol=1e-12)
    np.testing.assert_allclose(s.arc_m, [135.5, 1.25], atol=1e-12)
    np.testing.assert_array_equal(s.abnormal, [False, False])  # held from t = 0
    world.step(0.75)
    np.testing.assert_array_equal(world.states().abnormal, [True, False])
    world.step(0.5)
    np.testing.assert_allclose(world.positions_m()[:, 0], [4.0, 12.0])
    assert all(-math.pi < h <= math.pi for h in world.states().heading_rad)
    world.step(5.0)  # past the end: the last state is held
    np.testing.assert_allclose(world.positions_m()[:, 0], [6.0, 14.0])


def test_trace_file_round_trip(recorded: tuple[Trace, float], tmp_path: Path) -> None:
    trace, lap = recorded
    path = tmp_path / "trace.npz"
    trace.save(path)
    world = build_world(TraceWorldConfig(path, arc_period_m=lap))
    assert isinstance(world, TraceWorld)
    assert world.names == trace.names
    for key in VehicleStates.FIELDS:
        np.testing.assert_array_equal(getattr(world.trace, key), getattr(trace, key))
    np.testing.assert_array_equal(world.trace.times_s, trace.times_s)


def test_bad_trace_shapes_rejected() -> None:
    fields = {key: np.zeros((3, 2)) for key in VehicleStates.FIELDS}
    fields["x_m"] = np.zeros((3, 1))
    with pytest.raises(VehicleConfigError, match="x_m"):
        Trace(("a", "b"), np.array([0.0, 1.0, 2.0]), **fields)
    with pytest.raises(VehicleConfigError, match="times_s"):
        Trace(
            ("a", "b"),
            np.array([0.0, 2.0, 1.0]),
            **{key: np.zeros((3, 2)) for key in VehicleStates.FIELDS},
        )


def test_loop_cannot_hold_an_overlong_platoon() -> None:
    with pytest.raises(VehicleConfigError, match="n_vehicles"):
        TrackWorld(TrackWorldConfig(n_vehicles=20))
