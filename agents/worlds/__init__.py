"""Worlds: the objects the co-simulation kernel steps (track, parked, trace replay, recorded logs).

Build one from a plain config with :func:`build_world`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from agents.vehicle import VehicleConfigError
from agents.worlds.base import World
from agents.worlds.log_world import LogWorld
from agents.worlds.one_movement import read_one_movement
from agents.worlds.parked_world import ParkedWorld, ParkedWorldConfig
from agents.worlds.sumo_world import SumoWorld, SumoWorldConfig
from agents.worlds.trace_csv import read_trace_csv
from agents.worlds.trace_world import Trace, TraceWorld, record_trace
from agents.worlds.track_world import TrackWorld, TrackWorldConfig, emergency_stop_config
from agents.worlds.vehicle_log import LogFormatError, VehicleLog

__all__ = [
    "LogFormatError",
    "LogWorld",
    "LogWorldConfig",
    "ParkedWorld",
    "ParkedWorldConfig",
    "SumoWorld",
    "SumoWorldConfig",
    "Trace",
    "TraceWorld",
    "TraceWorldConfig",
    "TrackWorld",
    "TrackWorldConfig",
    "VehicleLog",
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


LOG_FORMATS = ("csv", "one")


@dataclass(frozen=True, slots=True)
class LogWorldConfig:
    """Replay of recorded vehicle logs whose vehicles come and go (:class:`LogWorld`).

    Attributes
    ----------
    path : Path
        The log file.
    format : str
        ``"csv"`` (:mod:`agents.worlds.trace_csv`) or ``"one"`` (ONE ExternalMovement,
        :mod:`agents.worlds.one_movement`).
    normalize : bool
        ONE only: times and positions relative to the header's minima (ONE's default).
    wheelbase_m : float
        Bicycle-model wheelbase of derived steering (m).
    smoothing_s : float
        Gaussian smoothing σ of positions before deriving speed, heading, steering (s).
    """

    path: Path
    format: str = "csv"
    normalize: bool = True
    wheelbase_m: float = 2.5
    smoothing_s: float = 0.0

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        if self.format not in LOG_FORMATS:
            problems.append(("format", f"expected one of {LOG_FORMATS}, got {self.format!r}"))
        if not self.wheelbase_m > 0.0:
            problems.append(("wheelbase_m", f"expected > 0, got {self.wheelbase_m}"))
        if not self.smoothing_s >= 0.0:
            problems.append(("smoothing_s", f"expected >= 0, got {self.smoothing_s}"))
        if problems:
            raise VehicleConfigError(problems)

    def read(self) -> tuple[VehicleLog, ...]:
        """The vehicles' logs (raises :class:`LogFormatError`)."""
        if self.format == "one":
            return read_one_movement(self.path, self.normalize)
        return read_trace_csv(self.path)


def build_world(
    config: TrackWorldConfig
    | ParkedWorldConfig
    | TraceWorldConfig
    | LogWorldConfig
    | SumoWorldConfig,
) -> World:
    """The world described by ``config``."""
    if isinstance(config, SumoWorldConfig):
        return SumoWorld(config)
    if isinstance(config, LogWorldConfig):
        return LogWorld(config.read(), config.wheelbase_m, config.smoothing_s)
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
