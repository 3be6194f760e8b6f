"""Sensing: rotor power against hand-computed values, noise statistics, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from agents.sensing import (
    Observation,
    SensorNoise,
    VehicleSensor,
    rotor_power_w,
    rotor_power_w_array,
)
from agents.vehicle import VehicleConfigError, VehicleSpec
from agents.worlds import ParkedWorld, ParkedWorldConfig, TrackWorld, TrackWorldConfig

SPEC = VehicleSpec()  # 500 kg, c_rr 0.015, C_d 0.9, A 2 m², ρ 1.2 kg/m³


def test_power_hand_computed() -> None:
    # v = 2 m/s, a = 0.5 m/s²: 500·2·(0.5 + 9.80665·0.015) + ½·1.2·0.9·2·2³
    #   = 1000·0.64709975 + 8.64 = 655.73975 W
    assert rotor_power_w(2.0, 0.5, SPEC) == pytest.approx(655.73975, abs=1e-9)
    # cruising at 1.7 m/s: 500·1.7·0.14709975 + 1.08·1.7³ = 125.0347875 + 5.30604 W
    assert rotor_power_w(1.7, 0.0, SPEC) == pytest.approx(125.0347875 + 1.08 * 4.913, abs=1e-9)
    # emergency braking at 1.7 m/s, −3 m/s²: negative (regenerative), clipped in traction mode
    braking = 500 * 1.7 * (-3.0 + 0.14709975) + 1.08 * 4.913
    assert rotor_power_w(1.7, -3.0, SPEC) == pytest.approx(braking, abs=1e-9)
    assert braking == pytest.approx(-2419.66, abs=0.01)
    assert rotor_power_w(1.7, -3.0, SPEC, mode="traction") == 0.0
    assert rotor_power_w(0.0, 1.0, SPEC) == 0.0


def test_power_vectorised_equals_loop() -> None:
    rng = np.random.default_rng(6)
    v, a = rng.uniform(0, 6, 500), rng.uniform(-3, 1, 500)
    for mode in ("signed", "traction"):
        loop = np.array(
            [rotor_power_w(float(x), float(y), SPEC, mode) for x, y in zip(v, a, strict=True)]
        )
        np.testing.assert_allclose(rotor_power_w_array(v, a, SPEC, mode), loop, rtol=1e-14)


def test_noise_statistics_fixed_seed() -> None:
    world = ParkedWorld(ParkedWorldConfig(distance_m=50.0))
    noise = SensorNoise(position_std_m=0.05, steering_std_rad=0.01, power_std_w=20.0)
    sensor = VehicleSensor(world, 1, noise, np.random.default_rng(7))
    n = 20000
    samples = np.array([sensor.sample()[:4] for _ in range(n)])
    truth = np.array([50.0, 0.0, 0.0, 0.0])  # parked: no power
    std = np.array([0.05, 0.05, 0.01, 20.0])
    # mean within 4 standard errors, std within 3 % (its standard error is 0.5 %)
    np.testing.assert_array_less(np.abs(samples.mean(axis=0) - truth), 4 * std / np.sqrt(n))
    np.testing.assert_allclose(samples.std(axis=0, ddof=1), std, rtol=0.03)
    corr = np.corrcoef(samples.T)
    assert np.abs(corr[np.triu_indices(4, 1)]).max() < 0.03  # independent channels


def test_same_seed_same_samples_and_per_vehicle_streams() -> None:
    def draws(seed: int, index: int) -> list[Observation]:
        world = TrackWorld(TrackWorldConfig())
        sensor = VehicleSensor(world, index, SensorNoise(), np.random.default_rng(seed))
        out = []
        for _ in range(20):
            world.step(0.1)
            out.append(sensor.sample())
        return out

    assert draws(11, 0) == draws(11, 0)
    assert draws(11, 0) != draws(12, 0)
    assert draws(11, 0) != draws(11, 1)


def test_noiseless_sample_is_the_state() -> None:
    world = TrackWorld(TrackWorldConfig())
    for _ in range(50):
        world.step(0.02)
    zero = SensorNoise(0.0, 0.0, 0.0)
    obs = VehicleSensor(world, 0, zero, np.random.default_rng(0)).sample()
    state = world.state_of(0)
    assert obs == (
        state.x_m,
        state.y_m,
        state.steering_rad,
        rotor_power_w(state.speed_mps, state.accel_mps2, SPEC),
        state.abnormal,
    )


def test_invalid_noise_and_index() -> None:
    with pytest.raises(VehicleConfigError):
        SensorNoise(position_std_m=-1.0)
    with pytest.raises(VehicleConfigError):
        SensorNoise(power_mode="absolute")
    world = ParkedWorld(ParkedWorldConfig())
    with pytest.raises(VehicleConfigError):
        VehicleSensor(world, 2, SensorNoise(), np.random.default_rng(0))
