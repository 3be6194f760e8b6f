"""A pedestrian crossing the track in front of the leader: the emergency-stop scenario event."""

from __future__ import annotations

from dataclasses import dataclass

from agents.vehicle import VehicleConfigError, require_non_negative, require_positive


@dataclass(frozen=True, slots=True)
class PedestrianEvent:
    """A pedestrian steps onto the track at a given time, some distance ahead of the leader.

    The trigger is a time (not an arc position): at ``time_s`` the pedestrian appears
    ``distance_ahead_m`` ahead of the leader's front bumper, measured along the track, and stays
    on the driven path for ``crossing_duration_s``.

    Attributes
    ----------
    time_s : float
        Simulation time at which the pedestrian appears (s).
    distance_ahead_m : float
        Arc distance from the leader's front bumper to the crossing line at ``time_s`` (m).
    crossing_duration_s : float
        How long the pedestrian occupies the path (s).
    """

    time_s: float
    distance_ahead_m: float = 8.0
    crossing_duration_s: float = 6.0

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        require_non_negative(problems, "time_s", self.time_s)
        require_positive(problems, "distance_ahead_m", self.distance_ahead_m)
        require_positive(problems, "crossing_duration_s", self.crossing_duration_s)
        if problems:
            raise VehicleConfigError(problems)

    @property
    def end_s(self) -> float:
        """Time at which the pedestrian has crossed (s)."""
        return self.time_s + self.crossing_duration_s


@dataclass(slots=True)
class PedestrianCrossing:
    """A pedestrian placed on the track: where it crosses and when it is on the path.

    Attributes
    ----------
    event : PedestrianEvent
    arc_m : float
        Arc position of the crossing line (m).
    """

    event: PedestrianEvent
    arc_m: float

    def on_path(self, time_s: float) -> bool:
        """True while the pedestrian occupies the driven path."""
        return self.event.time_s <= time_s < self.event.end_s
