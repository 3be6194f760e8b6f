"""Build the world of a scenario: the mobility source the engine steps."""

from __future__ import annotations

from agents.worlds import LogWorldConfig, ParkedWorldConfig
from agents.worlds import build_world as build_agents_world
from agents.worlds.base import World
from agents.worlds.names import default_names
from cosim.config.mobility_checks import world_config
from cosim.config.scenario import Scenario


def build_world(scenario: Scenario) -> World:
    """The world of ``scenario`` (motion is deterministic; sensor noise lives in the sensors)."""
    return build_agents_world(world_config(scenario.mobility))


def vehicle_names(scenario: Scenario) -> tuple[str, ...]:
    """Names of the scenario's vehicles, in station order, without building the world."""
    config = world_config(scenario.mobility)
    if isinstance(config, LogWorldConfig):
        return tuple(log.name for log in config.read())
    if isinstance(config, ParkedWorldConfig):
        return config.names or default_names(config.count)
    return config.names or default_names(config.n_vehicles)
