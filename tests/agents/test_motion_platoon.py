"""Normal driving: the leader's laps at campus speed and the IDM follower's gap."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.controllers import IdmParams, idm_equilibrium_gap_m
from agents.track import wrap_angles_rad
from agents.vehicle import VehicleSpec
from agents.worlds import TrackWorld, TrackWorldConfig

DT_S = 0.02
SPEC = VehicleSpec()
STEADY_CORNER_STEERING_RAD = math.atan(2 * math.tan(math.asin(SPEC.length_m / (2 * 3.5))))


@pytest.fixture(scope="module")
def perimeter() -> dict[str, np.ndarray]:
    """Four laps of the default 2-vehicle platoon (perimeter monitoring), every step."""
    world = TrackWorld(TrackWorldConfig())
    rows = []
    for _ in range(int(4 * 80.0 / DT_S)):
        world.step(DT_S)
        s = world.states()
        rows.append(
            (
                world.time_s,
                *s.arc_m,
                *s.heading_rad,
                *s.steering_rad,
                *s.speed_mps,
                *(c.lateral_m for c in world.carts),
                *world.bumper_gaps_m(),
                *s.abnormal,
            )
        )
    r = np.array(rows)
    return {
        "t": r[:, 0],
        "arc": r[:, 1:3],
        "heading": r[:, 3:5],
        "steering": r[:, 5:7],
        "speed": r[:, 7:9],
        "lateral": r[:, 9:11],
        "gap": r[:, 11],
        "abnormal": r[:, 12:14],
        "lap_m": np.array(world.track.length_m),
    }


def test_about_800_samples_per_lap(perimeter: dict[str, np.ndarray]) -> None:
    t, arc = perimeter["t"], perimeter["arc"][:, 0]
    crossings = t[1:][np.diff(arc) < -100.0]  # the arc position wraps at the start line
    assert crossings.size == 4
    laps_s = np.diff(crossings)
    # lap time × 10 Hz = samples per lap; 799.9 expected, ±0.5 % allowed
    np.testing.assert_allclose(laps_s * 10.0, 800.0, rtol=5e-3)


def test_leader_stays_on_lane(perimeter: dict[str, np.ndarray]) -> None:
    lateral = np.abs(perimeter["lateral"])
    assert lateral.max() < 0.1  # m, both vehicles, corners included (measured 0.074)
    heading = perimeter["heading"]
    assert np.all(heading > -math.pi) and np.all(heading <= math.pi)


def test_steering_bounded_without_corner_entry_spike(perimeter: dict[str, np.ndarray]) -> None:
    steering = perimeter["steering"]
    # no overshoot above the steady corner steering (0.653 rad) by more than 3 %, never negative
    # by more than 0.01 rad on a counter-clockwise loop
    assert steering.max() <= 1.03 * STEADY_CORNER_STEERING_RAD
    assert steering.min() >= -0.01
    rate = np.abs(np.diff(steering, axis=0)) / DT_S
    assert rate.max() <= SPEC.max_steering_rate_radps + 1e-9
    # late in a corner the steering is close to the steady one (measured 0.629–0.652 rad; the
    # 5.5 m corner ends before the slew-limited entry transient has fully settled)
    arc = perimeter["arc"][:, 0]
    late_corner = (arc > 31.0 + 4.0) & (arc < 31.0 + 5.0)
    np.testing.assert_allclose(steering[late_corner, 0], STEADY_CORNER_STEERING_RAD, atol=0.03)


def test_heading_tracks_track_heading_minus_slip(perimeter: dict[str, np.ndarray]) -> None:
    from agents.track import LoopTrack

    track = LoopTrack()
    arc, heading, steering = (
        perimeter["arc"][:, 0],
        perimeter["heading"][:, 0],
        perimeter["steering"][:, 0],
    )
    _, _, track_heading, _ = track.poses_at(arc)
    slip = np.arctan(0.5 * np.tan(steering))
    course_error = wrap_angles_rad(heading + slip - track_heading)
    # largest at a corner entry, where the curvature steps and the steering is slew-limited
    assert np.abs(course_error).max() < 0.15  # rad (measured 0.103)
    straight = np.abs(track.poses_at(arc)[3]) == 0.0
    assert np.median(np.abs(course_error[straight])) < 1e-3


def test_follower_keeps_idm_gap_on_loop(perimeter: dict[str, np.ndarray]) -> None:
    expected = idm_equilibrium_gap_m(1.7, IdmParams())  # 5.86 m
    gap = perimeter["gap"]
    assert gap.min() > 0.0
    np.testing.assert_allclose(gap, expected, atol=0.5)  # corners perturb the arc gap
    np.testing.assert_allclose(perimeter["speed"][:, 1], 1.7, atol=0.06)
    assert not perimeter["abnormal"].any()


def test_follower_converges_to_equilibrium_gap_on_straight() -> None:
    config = TrackWorldConfig(geometry="straight", initial_gap_m=12.0)
    world = TrackWorld(config)
    for _ in range(int(90.0 / 0.05)):
        world.step(0.05)
    expected = idm_equilibrium_gap_m(1.7, config.idm)
    assert world.bumper_gaps_m()[0] == pytest.approx(expected, rel=0.01)
    assert world.carts[1].speed == pytest.approx(1.7, abs=0.01)


def test_ten_vehicle_platoon_keeps_order() -> None:
    world = TrackWorld(TrackWorldConfig(n_vehicles=10))
    assert world.names[0] == "leader" and world.names[-1] == "follower_9"
    min_gap = np.inf
    for _ in range(int(40.0 / 0.05)):
        world.step(0.05)
        min_gap = min(min_gap, world.bumper_gaps_m().min())
    assert min_gap > 4.5
    assert world.positions_m().shape == (10, 2)


def test_highway_cascade_with_early_lane_switch_spikes_at_corner_entry() -> None:
    """The pitfall our lane keeper removes, measured on highway-env's own ControlledVehicle."""
    from highway_env.vehicle.controller import ControlledVehicle

    from agents.track import LoopTrack

    track = LoopTrack()
    first = track.lane_indices[0]

    class Cart(ControlledVehicle):
        LENGTH, WIDTH, MAX_STEERING_ANGLE = SPEC.length_m, SPEC.width_m, SPEC.max_steering_rad

    cart = Cart(track.road, [3.5, 0.0], 0.0, 1.7, target_lane_index=first, target_speed=1.7)
    steering, arcs = [], []
    for _ in range(int(22.0 / DT_S)):  # through the first corner (starts at arc 31 m)
        cart.act()
        cart.step(DT_S)
        steering.append(cart.action["steering"])
        arcs.append(track.project(*cart.position)[0])
    steering_arr, arc_arr = np.array(steering), np.array(arcs)
    # it saturates at the steering limit ~2.5 m (VEHICLE_LENGTH/2) before the corner
    first_max = int(np.argmax(steering_arr >= SPEC.max_steering_rad - 1e-9))
    assert steering_arr.max() == pytest.approx(SPEC.max_steering_rad)
    assert 27.5 < arc_arr[first_max] < 30.0
    assert np.abs(np.diff(steering_arr)).max() / DT_S > 10.0  # rad/s
