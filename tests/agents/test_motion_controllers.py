"""Controllers and kinematics against highway-env's own equations and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle
from highway_env.vehicle.kinematics import Vehicle

from agents.controllers import (
    IdmParams,
    LaneKeepingGains,
    SpeedProfile,
    idm_acceleration_mps2,
    idm_equilibrium_gap_m,
    lane_keeping_steering_rad,
    rate_limited,
    speed_keeping_accel_mps2,
)
from agents.motion import CartKinematics
from agents.track import LoopTrack, StraightRoad
from agents.vehicle import VehicleConfigError, VehicleSpec

SPEC = VehicleSpec()


def test_highway_cascade_reproduced_without_course_control() -> None:
    track = LoopTrack()
    gains = LaneKeepingGains(course_control=False)
    rng = np.random.default_rng(4)
    checked = 0
    for index in track.lane_indices:
        lane = track.road.network.get_lane(index)
        for _ in range(25):
            along = float(rng.uniform(0.3, lane.length - 1.0))
            lateral = float(rng.uniform(-0.5, 0.5))
            speed = float(rng.uniform(1.0, 4.0))
            heading = lane.heading_at(along) + float(rng.uniform(-0.3, 0.3))
            hw = ControlledVehicle(
                track.road, lane.position(along, lateral), heading, speed, target_lane_index=index
            )
            hw.LENGTH, hw.MAX_STEERING_ANGLE = SPEC.length_m, SPEC.max_steering_rad
            expected = hw.steering_control(index)
            long, lat = lane.local_coordinates(hw.position)
            ours = lane_keeping_steering_rad(
                lat,
                heading,
                lane.heading_at(long + speed * 0.1),
                speed,
                SPEC.length_m,
                SPEC.max_steering_rad,
                gains,
            )
            assert ours == pytest.approx(expected, abs=1e-12)
            checked += 1
    assert checked == 200


def test_course_control_steady_corner_steering() -> None:
    # On the centreline of a corner, aligned with the course, the command is the steady steering
    # of a circle of radius R in highway-env's bicycle model: atan(2·tan(asin(L/(2R)))).
    r, length = 3.5, SPEC.length_m
    slip = math.asin(length / (2 * r))
    expected = math.atan(2 * math.tan(slip))
    ours = lane_keeping_steering_rad(
        0.0,
        1.0 - slip,
        1.0,
        1.7,
        length,
        SPEC.max_steering_rad,
        LaneKeepingGains(pursuit_time_s=0.0),
        1.0 / r,
    )
    assert ours == pytest.approx(expected, abs=1e-10)
    assert expected == pytest.approx(0.6529, abs=1e-4)
    # finite and bounded at standstill (the cascade divides by the speed)
    at_rest = lane_keeping_steering_rad(0.3, 0.2, 0.0, 0.0, length, 0.8, LaneKeepingGains())
    assert math.isfinite(at_rest) and abs(at_rest) <= 0.8


def test_idm_matches_highway_equations() -> None:
    # highway-env measures the centre distance d and uses a jam distance s0 + LENGTH.
    road = StraightRoad(1000.0, speed_limit_mps=30.0)
    params = IdmParams(
        desired_speed_mps=5.0,
        min_gap_m=3.0,
        time_headway_s=1.0,
        max_accel_mps2=1.0,
        comfort_decel_mps2=1.5,
    )
    rng = np.random.default_rng(5)
    for _ in range(100):
        v, v_lead = rng.uniform(0.5, 4.5, 2)
        d = float(rng.uniform(6.0, 40.0))
        ego = IDMVehicle(road.road, [100.0, 0.0], 0.0, float(v), target_speed=5.0)
        ego.COMFORT_ACC_MAX, ego.COMFORT_ACC_MIN = 1.0, -1.5
        ego.DISTANCE_WANTED, ego.TIME_WANTED, ego.DELTA = 3.0 + 2.5, 1.0, 4.0
        front = Vehicle(road.road, [100.0 + d, 0.0], 0.0, float(v_lead))
        dynamic = v * 1.0 + v * (v - v_lead) / (2 * math.sqrt(1.5))
        if dynamic < 0:  # ours clips the dynamic part at 0 (Treiber), highway-env does not
            continue
        expected = ego.acceleration(ego, front)
        shifted = IdmParams(5.0, 3.0 + 2.5, 1.0, 1.0, 1.5)
        assert idm_acceleration_mps2(float(v), float(v_lead), d, shifted) == pytest.approx(
            expected, abs=1e-12
        )
    assert idm_acceleration_mps2(1.0, 1.0, 10.0, params) == pytest.approx(
        1.0 * (1 - (1 / 5) ** 4 - ((3 + 1) / 10) ** 2), abs=1e-12
    )


def test_idm_equilibrium_gap_is_stationary() -> None:
    params = IdmParams()
    gap = idm_equilibrium_gap_m(1.7, params)
    assert gap == pytest.approx((3.0 + 1.7) / math.sqrt(1 - (1.7 / 2.2) ** 4), abs=1e-12)
    assert idm_acceleration_mps2(1.7, 1.7, gap, params) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(VehicleConfigError):
        idm_equilibrium_gap_m(2.5, params)


def test_speed_profile_and_small_controllers() -> None:
    profile = SpeedProfile(((0.0, 1.0), (10.0, 3.0), (20.0, 3.0)))
    assert profile.speed_at(-5.0) == 1.0 and profile.speed_at(5.0) == pytest.approx(2.0)
    assert profile.speed_at(99.0) == 3.0
    assert profile.slope_at(5.0) == pytest.approx(0.2) and profile.slope_at(15.0) == 0.0
    assert profile.slope_at(25.0) == 0.0
    with pytest.raises(VehicleConfigError):
        SpeedProfile(((0.0, 1.0), (0.0, 2.0)))
    assert rate_limited(0.0, 1.0, 2.0, 0.1) == pytest.approx(0.2)
    assert rate_limited(0.5, 0.45, 2.0, 0.1) == pytest.approx(0.45)
    assert speed_keeping_accel_mps2(1.4, 1.7, 1 / 0.6, 1.0, 1.5) == pytest.approx(0.3 / 0.6)
    assert speed_keeping_accel_mps2(1.0, 1.7, 1 / 0.6, 1.0, 1.5) == 1.0
    assert speed_keeping_accel_mps2(1.7, 0.0, 1 / 0.6, 1.0, 1.5) == -1.5


def test_cart_step_is_highway_bicycle_model() -> None:
    track = LoopTrack()
    cart = CartKinematics(track, SPEC, 20.0, 1.7, lateral_m=0.1)
    bare = Vehicle(track.road, cart.position.copy(), cart.heading, cart.speed)
    bare.LENGTH = SPEC.length_m
    cart.steering_rad = 0.3  # no rate limiting in this step
    for _ in range(3):
        bare.act({"steering": 0.3, "acceleration": 0.4})
        bare.step(0.02)
        cart.advance(0.4, 0.3, 0.02)
    np.testing.assert_allclose(cart.position, bare.position, atol=1e-12)
    assert cart.heading == pytest.approx(bare.heading, abs=1e-12)
    assert cart.speed == pytest.approx(bare.speed, abs=1e-12)
    assert cart.arc_m == pytest.approx(track.project(*cart.position)[0], abs=1e-9)


def test_cart_never_reverses_and_wraps_heading() -> None:
    track = LoopTrack()
    cart = CartKinematics(track, SPEC, 5.0, 0.5)
    cart.advance(-3.0, 0.0, 0.5)  # would reach −1 m/s: clamped to exactly 0 (a = −1 m/s²)
    assert cart.speed == 0.0 and cart.accel_mps2 == pytest.approx(-1.0)
    stopped = cart.position.copy()
    for _ in range(50):
        cart.advance(-3.0, 0.0, 0.02)
    assert cart.speed == 0.0
    np.testing.assert_array_equal(cart.position, stopped)
    cart.advance(100.0, 0.0, 1.0)
    assert cart.speed == SPEC.max_speed_mps
    # drive full circles at maximum steering: the heading stays in (−π, π]
    headings = []
    for _ in range(400):
        cart.advance(-10.0, SPEC.max_steering_rad, 0.05)
        cart.advance(0.0, SPEC.max_steering_rad, 0.05)
        headings.append(cart.heading)
    assert all(-math.pi < h <= math.pi for h in headings)
    # the steering rate limit holds
    cart.steering_rad = 0.0
    cart.advance(0.0, 0.8, 0.1)
    assert cart.steering_rad == pytest.approx(SPEC.max_steering_rate_radps * 0.1)
