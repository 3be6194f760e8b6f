"""Worlds: the objects the co-simulation kernel steps (track driving, parked, trace replay).

Build one from a plain config with :func:`build_world`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from agents.vehicle import VehicleConfigError
from agents.worlds.base import World
from agents.worlds.parked_world import ParkedWorld, ParkedWorldConfig
from agents.worlds.trace_world import Trace, TraceWorld, record_trace
from agents.worlds.track_world import TrackWorld, TrackWorldConfig, emergency_stop_config

__all__ = [
    "ParkedWorld",
    "ParkedWorldConfig",
    "Trace",
    "TraceWorld",
    "TraceWorldConfig",
    "TrackWorld",
    "TrackWorldConfig",
    "World",
    "build_world",
    "emergency_stop_config",
    "record_trace",
]


@dataclass(frozen=True, slots=True)
class TraceWorldConfig:
    """Replay of a trace file.

    Attributes
    ----------
    path : Path
        ``.npz`` file written by :meth:`Trace.save`.
    arc_period_m : float or None
        Lap length for unwrapping the arc position (None on an open road) (m).
    """

    path: Path
    arc_period_m: float | None = None


def build_world(config: TrackWorldConfig | ParkedWorldConfig | TraceWorldConfig) -> World:
    """The world described by ``config``."""
    if isinstance(config, TrackWorldConfig):
        return TrackWorld(config)
    if isinstance(config, ParkedWorldConfig):
        return ParkedWorld(config)
    if isinstance(config, TraceWorldConfig):
        return TraceWorld(Trace.load(config.path), arc_period_m=config.arc_period_m)
    raise VehicleConfigError(
        [
            (
                "world",
                "expected a TrackWorldConfig, ParkedWorldConfig or "
                f"TraceWorldConfig, got {type(config).__name__}",
            )
        ]
    )
