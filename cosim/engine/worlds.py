"""Build the world of a scenario: the mobility source the engine steps."""

from __future__ import annotations

import dataclasses

from agents.worlds import LogWorldConfig, ParkedWorldConfig, SumoWorldConfig
from agents.worlds import build_world as build_agents_world
from agents.worlds.base import Closable, World
from agents.worlds.highway_world import HighwayWorld, highway_names
from agents.worlds.names import default_names
from cosim.config.mobility_checks import highway_config, world_config
from cosim.config.scenario import Scenario
from cosim.engine.seeds import Purpose, Streams


def sumo_seed(scenario: Scenario) -> int:
    """SUMO's ``--seed``: 31 bits of the scenario's ``(MOTION, "sumo")`` stream."""
    state = Streams(scenario.scenario.seed).sequence(Purpose.MOTION, "sumo").generate_state(1)
    return int(state[0]) & 0x7FFF_FFFF


def build_world(scenario: Scenario) -> World:
    """The world of ``scenario`` (motion is deterministic; sensor noise lives in the sensors)."""
    if scenario.mobility.kind == "highway":
        return highway_world(scenario)
    config = world_config(scenario.mobility)
    if isinstance(config, SumoWorldConfig):
        config = dataclasses.replace(config, seed=sumo_seed(scenario))
    return build_agents_world(config)


def close_world(world: World) -> None:
    """Release what a world holds outside Python (SUMO's simulation); others need nothing."""
    if isinstance(world, Closable):
        world.close()


def highway_world(scenario: Scenario) -> HighwayWorld:
    """The wrap-around highway of ``[mobility.highway]``; a ``"uniform"`` placement draws from
    the scenario seed's motion stream."""
    rng = Streams(scenario.scenario.seed).generator(Purpose.MOTION, "highway")
    return HighwayWorld(highway_config(scenario.mobility), rng)


def vehicle_names(scenario: Scenario) -> tuple[str, ...]:
    """Names of the scenario's vehicles, in station order, without building the world."""
    if scenario.mobility.kind == "highway":
        return highway_names(highway_config(scenario.mobility).count)
    config = world_config(scenario.mobility)
    if isinstance(config, LogWorldConfig):
        return tuple(log.name for log in config.read())
    if isinstance(config, ParkedWorldConfig):
        return config.names or default_names(config.count)
    if isinstance(config, SumoWorldConfig):
        return tuple(f"slot{i}" for i in range(config.max_vehicles))
    return config.names or default_names(config.n_vehicles)
