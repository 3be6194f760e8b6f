"""Derived sensing against closed forms: a circle at constant speed, lines, standstill."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.derived_sensing import (
    derive_kinematics,
    smooth_series,
    steering_from_curvature_rad,
)
from agents.sensing import rotor_power_w
from agents.vehicle import GRAVITY_MPS2, VehicleSpec
from agents.worlds.log_world import LogWorld
from agents.worlds.vehicle_log import VehicleLog

RADIUS_M = 10.0
SPEED_MPS = 2.0
WHEELBASE_M = 2.5


def circle(times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    omega = SPEED_MPS / RADIUS_M
    return RADIUS_M * np.cos(omega * times_s), RADIUS_M * np.sin(omega * times_s)


def bicycle_steering_rad(radius_m: float, wheelbase_m: float) -> float:
    """Steady circle of highway-env's bicycle model: R = (L/2) / sin β, tan δ = 2 tan β."""
    beta = math.asin(wheelbase_m / (2.0 * radius_m))
    return math.atan(2.0 * math.tan(beta))


def test_circle_at_constant_speed_matches_the_bicycle_and_power_closed_forms() -> None:
    dt = 0.01
    t = np.arange(0.0, 20.0, dt)
    x, y = circle(t)
    d = derive_kinematics(t, x, y, WHEELBASE_M)
    inner = slice(2, -2)  # first-order differences at the two ends
    # central differences: relative error (ω·dt)²/6 = 6.7e-7 on speed and curvature
    np.testing.assert_allclose(d["speed_mps"][inner], SPEED_MPS, rtol=2e-6)
    np.testing.assert_allclose(d["curvature_per_m"][inner], 1.0 / RADIUS_M, rtol=5e-6)
    expected = bicycle_steering_rad(RADIUS_M, WHEELBASE_M)
    np.testing.assert_allclose(d["steering_rad"][inner], expected, rtol=1e-5)
    omega = SPEED_MPS / RADIUS_M
    heading = np.angle(np.exp(1j * (omega * t + np.pi / 2)))
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (d["heading_rad"][inner] - heading[inner]))), 0.0, atol=1e-6
    )
    spec = VehicleSpec()
    closed = (
        spec.mass_kg * SPEED_MPS * GRAVITY_MPS2 * spec.rolling_resistance
        + 0.5 * spec.air_density_kgpm3 * spec.drag_coefficient * spec.frontal_area_m2 * SPEED_MPS**3
    )
    world = LogWorld(
        [VehicleLog("c", t, {"x_m": x, "y_m": y}, np.zeros(t.size, bool))], WHEELBASE_M
    )
    for _ in range(500):
        world.step(dt)
    state = world.state_of(0)
    assert state.steering_rad == pytest.approx(expected, rel=1e-5)
    # the speed's truncation error v·(ω·dt)²/6 = 1.3e-6 m/s moves P by dP/dv·Δv ≈ 1.2e-4 W
    # (7.4e-7 relative); the acceleration is 0 to rounding
    assert abs(state.accel_mps2) < 1e-9
    assert rotor_power_w(state.speed_mps, state.accel_mps2, spec) == pytest.approx(
        closed, rel=1.5e-6
    )
    assert world.recorded_power_w(0) is None  # the sensors compute it as for simulated carts


def test_irregular_sampling_on_the_circle_stays_second_order() -> None:
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.02, 0.08, size=600))
    x, y = circle(t)
    d = derive_kinematics(t, x, y, WHEELBASE_M)
    inner = slice(2, -2)
    # non-uniform central differences: error O(h²·ω²) ≈ (0.08·0.2)² = 2.6e-4 relative at most
    np.testing.assert_allclose(d["speed_mps"][inner], SPEED_MPS, rtol=3e-4)
    np.testing.assert_allclose(
        d["steering_rad"][inner], bicycle_steering_rad(RADIUS_M, WHEELBASE_M), rtol=3e-3
    )


def test_clockwise_circle_steers_right_and_wheelbase_is_used() -> None:
    t = np.arange(0.0, 10.0, 0.01)
    x, y = circle(t)
    d = derive_kinematics(t, x, -y, 1.0)
    np.testing.assert_allclose(
        d["steering_rad"][2:-2], -bicycle_steering_rad(RADIUS_M, 1.0), rtol=1e-5
    )


def test_steering_inverts_the_kinematic_model_heading_rate() -> None:
    delta = np.linspace(-0.7, 0.7, 15)
    beta = np.arctan(np.tan(delta) / 2.0)
    curvature = np.sin(beta) / (WHEELBASE_M / 2.0)  # heading rate / v of agents.motion
    np.testing.assert_allclose(
        steering_from_curvature_rad(curvature, WHEELBASE_M), delta, atol=1e-12
    )


def test_straight_line_with_constant_acceleration() -> None:
    t = np.linspace(0.0, 10.0, 101)
    x = 1.0 * t + 0.5 * 0.3 * t**2
    d = derive_kinematics(t, x, np.zeros_like(t), WHEELBASE_M)
    np.testing.assert_allclose(d["speed_mps"], 1.0 + 0.3 * t, rtol=1e-9)
    np.testing.assert_allclose(d["accel_mps2"], 0.3, rtol=1e-9)
    np.testing.assert_allclose(d["steering_rad"], 0.0, atol=1e-9)


def test_heading_is_held_at_standstill() -> None:
    t = np.arange(0.0, 6.0, 0.5)
    x = np.array([0, 0.5, 1.0, 1.5, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0])
    y = x.copy()
    d = derive_kinematics(t, x, y, WHEELBASE_M)
    np.testing.assert_allclose(d["heading_rad"], np.pi / 4, atol=1e-12)
    assert np.all(d["curvature_per_m"][d["speed_mps"] <= 1e-3] == 0.0)


def test_gaussian_smoothing_keeps_lines_inside_and_reduces_noise() -> None:
    t = np.arange(0.0, 20.0, 0.1)
    line = 3.0 + 2.0 * t
    smoothed = smooth_series(t, line, 0.3)
    inner = slice(12, -12)  # beyond 4σ from both ends the window is symmetric
    np.testing.assert_allclose(smoothed[inner], line[inner], rtol=1e-12)
    rng = np.random.default_rng(0)
    noisy = line + rng.normal(0.0, 0.05, t.size)
    # σ = 0.3 s at 10 Hz averages ≈ 2·√π·3 ≈ 10.6 samples: noise std drops ≈ 3.3×
    residual = np.std((smooth_series(t, noisy, 0.3) - line)[inner])
    assert 0.05 / 4.5 < residual < 0.05 / 2.5
    np.testing.assert_array_equal(smooth_series(t, noisy, 0.0), noisy)
