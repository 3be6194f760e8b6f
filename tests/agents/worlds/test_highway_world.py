"""The wrap-around highway: density, lanes, placement, motion and distances the short way round."""

from __future__ import annotations

import numpy as np
import pytest

from agents.vehicle import VehicleConfigError
from agents.worlds.highway_world import HighwayWorld, HighwayWorldConfig, wrapped_offsets_m


def test_regular_placement_has_the_density_and_equal_spacing() -> None:
    world = HighwayWorld(HighwayWorldConfig(length_m=5000.0, density_per_m=0.12, lanes=3))
    pos = world.positions_m()
    assert pos.shape == (600, 2) and len(set(world.names)) == 600
    np.testing.assert_allclose(np.diff(pos[:, 0]), 5000.0 / 600)
    assert sorted(set(pos[:, 1].tolist())) == [0.0, 4.0, 8.0]
    # along each lane, vehicles are lanes / density apart
    lane0 = np.sort(pos[pos[:, 1] == 0.0, 0])
    np.testing.assert_allclose(np.diff(lane0), 3 / 0.12)


def test_uniform_placement_is_uniform_and_reproducible() -> None:
    config = HighwayWorldConfig(length_m=10_000.0, density_per_m=0.5, placement="uniform")
    a = HighwayWorld(config, np.random.default_rng(3)).positions_m()
    b = HighwayWorld(config, np.random.default_rng(3)).positions_m()
    np.testing.assert_array_equal(a, b)
    # 5000 uniform points in 10 bins: each bin count ~ Binomial(5000, 0.1), sd 21.2
    counts = np.histogram(a[:, 0], bins=10, range=(0, 10_000))[0]
    assert np.all(np.abs(counts - 500) < 4.5 * 21.2)
    with pytest.raises(VehicleConfigError, match="random generator"):
        HighwayWorld(config)


def test_moving_vehicles_wrap_around() -> None:
    world = HighwayWorld(HighwayWorldConfig(length_m=100.0, density_per_m=0.02, speed_mps=30.0))
    x0 = world.positions_m()[:, 0]
    for _ in range(10):
        world.step(0.5)  # 150 m in 5 s
    np.testing.assert_allclose(world.positions_m()[:, 0], np.mod(x0 + 150.0, 100.0))
    assert world.states().speed_mps.tolist() == [30.0, 30.0]


def test_wrapped_offsets_take_the_short_way() -> None:
    dx = np.array([0.0, 10.0, -10.0, 2490.0, 2510.0, -4990.0, 4999.0])
    np.testing.assert_allclose(
        wrapped_offsets_m(dx, 5000.0), [0.0, 10.0, -10.0, 2490.0, -2490.0, 10.0, -1.0]
    )


def test_bad_configs_are_named() -> None:
    with pytest.raises(VehicleConfigError) as info:
        HighwayWorldConfig(length_m=-1.0, lanes=0, placement="random")
    keys = {key for key, _ in info.value.problems}
    assert {"length_m", "lanes", "placement"} <= keys
