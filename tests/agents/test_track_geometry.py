"""Track geometry: lap length, extent, arc-length parametrisation against highway-env's lanes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.track import LoopTrack, StraightRoad, wrap_angle_rad, wrap_angles_rad
from agents.vehicle import VehicleConfigError


@pytest.fixture(scope="module")
def loop() -> LoopTrack:
    return LoopTrack()


def test_lap_length_matches_closed_form_and_lanes(loop: LoopTrack) -> None:
    r = 3.5
    expected = 2 * (38 - 2 * r) + 2 * (33 - 2 * r) + 2 * math.pi * r  # 135.991 m
    assert loop.length_m == pytest.approx(expected, abs=1e-9)
    assert loop.length_m == pytest.approx(136.0, abs=0.01)
    lanes = [loop.road.network.get_lane(i) for i in loop.lane_indices]
    assert sum(lane.length for lane in lanes) == pytest.approx(expected, abs=1e-9)
    # 800 samples per lap at 10 Hz and 1.7 m/s (±0.1 %)
    assert loop.length_m / 1.7 * 10 == pytest.approx(800, rel=1e-3)


def test_extent_is_38_by_33(loop: LoopTrack) -> None:
    x, y, _, _ = loop.poses_at(np.linspace(0.0, loop.length_m, 20001))
    assert (x.min(), x.max()) == (pytest.approx(0.0, abs=1e-9), pytest.approx(38.0, abs=1e-9))
    assert (y.min(), y.max()) == (pytest.approx(0.0, abs=1e-9), pytest.approx(33.0, abs=1e-9))


def test_corner_radius_inverse_of_lap_length() -> None:
    r = LoopTrack.corner_radius_for(38.0, 33.0, 136.0)
    assert r == pytest.approx(3.495, abs=1e-3)
    assert LoopTrack.lap_length_for(38.0, 33.0, r) == pytest.approx(136.0, abs=1e-12)
    custom = LoopTrack(50.0, 20.0, 5.0)
    assert custom.length_m == pytest.approx(LoopTrack.lap_length_for(50.0, 20.0, 5.0), abs=1e-9)


def test_pose_matches_highway_lanes(loop: LoopTrack) -> None:
    rng = np.random.default_rng(1)
    for segment, index in enumerate(loop.lane_indices):
        lane = loop.road.network.get_lane(index)
        for along in rng.uniform(0.0, lane.length, 20):
            pose = loop.pose_at(loop.segment_start_m(segment) + along)
            np.testing.assert_allclose([pose.x_m, pose.y_m], lane.position(along, 0.0), atol=1e-9)
            assert wrap_angle_rad(pose.heading_rad - lane.heading_at(along)) == pytest.approx(
                0.0, abs=1e-12
            )
            # projections agree with highway-env's own local coordinates, lateral included
            for lateral in (-0.8, 0.0, 0.6):
                point = lane.position(along, lateral)
                ours = loop.project_on_segment(segment, *point)
                np.testing.assert_allclose(ours, lane.local_coordinates(point), atol=1e-9)


def test_round_trip_arc_to_xy_to_arc(loop: LoopTrack) -> None:
    rng = np.random.default_rng(2)
    for s in rng.uniform(0.0, loop.length_m, 300):
        lateral = float(rng.uniform(-1.0, 1.0))
        pose = loop.pose_at(s)
        x = pose.x_m - lateral * math.sin(pose.heading_rad)
        y = pose.y_m + lateral * math.cos(pose.heading_rad)
        s_global, lat_global = loop.project(x, y)
        hint = (loop.segment_of(s) + int(rng.integers(-1, 2))) % loop.n_segments
        s_tracked, lat_tracked, _ = loop.track_point(x, y, hint)
        for got in (s_global, s_tracked):
            assert loop.gap_m(s, got) == pytest.approx(0.0, abs=1e-9) or loop.gap_m(
                got, s
            ) == pytest.approx(0.0, abs=1e-9)
        assert lat_global == pytest.approx(lateral, abs=1e-9)
        assert lat_tracked == pytest.approx(lateral, abs=1e-9)


def test_heading_and_position_continuous(loop: LoopTrack) -> None:
    ds = 1e-3
    s = np.arange(-1.0, loop.length_m + 1.0, ds)
    x, y, heading, curvature = loop.poses_at(s)
    step = np.hypot(np.diff(x), np.diff(y))
    assert step.max() <= ds * (1 + 1e-6)
    turn = np.abs(wrap_angles_rad(np.diff(heading)))
    assert turn.max() <= curvature.max() * ds + 1e-9
    assert np.all(heading > -math.pi) and np.all(heading <= math.pi)
    # total turning over a lap is one full turn, counter-clockwise
    lap = (s >= 0) & (s < loop.length_m)
    assert np.sum(wrap_angles_rad(np.diff(heading[lap]))) == pytest.approx(2 * math.pi, abs=1e-3)
    assert set(np.unique(np.round(curvature, 9))) == {0.0, round(1 / 3.5, 9)}


def test_vectorised_poses_equal_scalar_loop(loop: LoopTrack) -> None:
    s = np.random.default_rng(3).uniform(-200.0, 400.0, 500)
    vector = np.column_stack(loop.poses_at(s))
    scalar = np.array([tuple(loop.pose_at(float(v))) for v in s])
    np.testing.assert_allclose(vector, scalar, atol=1e-12)


def test_gap_across_wrap_point(loop: LoopTrack) -> None:
    lap = loop.length_m
    assert loop.gap_m(lap - 1.0, 2.0) == pytest.approx(3.0, abs=1e-12)
    assert loop.gap_m(2.0, lap - 1.0) == pytest.approx(lap - 3.0, abs=1e-12)
    assert loop.gap_m(10.0, 10.0) == 0.0
    assert loop.normalise_arc(-1.0) == pytest.approx(lap - 1.0)
    assert loop.normalise_arc(lap + 0.5) == pytest.approx(0.5)


def test_road_is_closed_and_connected(loop: LoopTrack) -> None:
    assert loop.road.neighbour_vehicles_connected_lanes
    first, last = loop.lane_indices[0], loop.lane_indices[-1]
    assert last[1] == first[0]
    for a, b in zip(loop.lane_indices, loop.lane_indices[1:], strict=False):
        assert a[1] == b[0]
        end = loop.road.network.get_lane(a).position(loop.road.network.get_lane(a).length, 0)
        np.testing.assert_allclose(end, loop.road.network.get_lane(b).position(0, 0), atol=1e-9)


def test_straight_road_is_open_and_long() -> None:
    road = StraightRoad(500.0)
    assert not road.closed and road.length_m == 500.0
    assert road.gap_m(10.0, 130.0) == 120.0 and road.gap_m(130.0, 10.0) == -120.0
    pose = road.pose_at(650.0)  # extrapolates past the nominal end
    assert (pose.x_m, pose.y_m, pose.heading_rad) == (650.0, 0.0, 0.0)
    assert road.track_point(650.0, 0.3, 0)[:2] == (650.0, pytest.approx(0.3))


def test_wrap_angle_half_open_interval() -> None:
    assert wrap_angle_rad(math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(2 * math.pi + 0.1) == pytest.approx(0.1)
    values = np.linspace(-20, 20, 1001)
    wrapped = wrap_angles_rad(values)
    np.testing.assert_allclose(wrapped, [wrap_angle_rad(float(v)) for v in values], atol=1e-12)
    assert np.all(wrapped > -math.pi) and np.all(wrapped <= math.pi)


@pytest.mark.parametrize(
    "kwargs", [{"corner_radius_m": 17.0}, {"width_m": -1.0}, {"corner_radius_m": float("nan")}]
)
def test_invalid_geometry_raises(kwargs: dict[str, float]) -> None:
    with pytest.raises(VehicleConfigError):
        LoopTrack(**kwargs)
