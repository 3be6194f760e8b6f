"""``mobility.kind = "highway"``: the scenario keys reach the world, bad values are named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.periodic import PeriodicWorld
from agents.worlds.highway_world import HighwayWorld
from cosim.config.scenario import load_scenario
from cosim.engine.worlds import build_world, vehicle_names
from cosim.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
HIGHWAY = ROOT / "scenarios" / "highway.toml"


def test_the_highway_scenario_builds_a_periodic_world() -> None:
    sc = load_scenario(HIGHWAY, ["mobility.highway.length_m=500", "mobility.highway.lanes=2"])
    world = build_world(sc)
    assert isinstance(world, HighwayWorld) and isinstance(world, PeriodicWorld)
    assert world.period_x_m == 500.0
    assert len(world.names) == 60 == len(vehicle_names(sc))
    pos = world.positions_m()
    assert set(np.unique(pos[:, 1])) == {0.0, 4.0}
    assert np.all((pos[:, 0] >= 0) & (pos[:, 0] < 500.0))


def test_uniform_placement_is_reproducible_from_the_seed() -> None:
    sets = ["mobility.highway.length_m=500", "mobility.highway.placement='uniform'"]
    a = build_world(load_scenario(HIGHWAY, sets)).positions_m()
    b = build_world(load_scenario(HIGHWAY, sets)).positions_m()
    c = build_world(load_scenario(HIGHWAY, [*sets, "scenario.seed=3"])).positions_m()
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize(
    "override,key",
    [
        ("mobility.highway.lanes=0", "mobility.highway.lanes"),
        ("mobility.highway.density_per_m=0.001", "mobility.highway.density_per_m"),
        ("mobility.highway.placement='random'", "mobility.highway.placement"),
        ("channel.error_model='goubet'", "channel.error_model"),
    ],
)
def test_bad_highway_values_name_their_key(override: str, key: str) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(HIGHWAY, ["mobility.highway.length_m=500", override])
    assert key in str(info.value)
