"""``[mobility]``: how vehicles move (track, road, parked) and its sub-tables."""

from __future__ import annotations

from dataclasses import dataclass, field

from cosim.config.schema import meta


@dataclass(frozen=True)
class TrackSection:
    """``[mobility.track]``: the closed rounded-rectangle loop."""

    length_m: float = field(default=38.0, metadata=meta("outer extent along x (m)", gt=0.0))
    width_m: float = field(default=33.0, metadata=meta("outer extent along y (m)", gt=0.0))
    corner_radius_m: float = field(default=3.5, metadata=meta("corner radius (m)", gt=0.0))


@dataclass(frozen=True)
class LeaderSection:
    """``[mobility.leader]``."""

    cruise_speed_mps: float = field(
        default=1.7, metadata=meta("lane-following speed (m/s)", gt=0.0, max=20.0)
    )


@dataclass(frozen=True)
class FollowerSection:
    """``[mobility.follower]``: IDM car following, or a scripted speed profile."""

    initial_gap_m: float = field(
        default=6.0, metadata=meta("bumper-to-bumper gap at start, along the path (m)", gt=0.0)
    )
    time_headway_s: float = field(
        default=1.5, metadata=meta("IDM desired time headway (s)", gt=0.0)
    )
    min_gap_m: float = field(default=2.0, metadata=meta("IDM jam distance (m)", gt=0.0))
    speed_profile: tuple[tuple[float, float], ...] = field(
        default=(),
        metadata=meta("[[time_s, speed_mps], ...] replacing IDM (the distance study); [] = IDM"),
    )


@dataclass(frozen=True)
class PedestrianSection:
    """``[mobility.pedestrian]``: a pedestrian crossing in front of the leader."""

    enabled: bool = field(default=False, metadata=meta("whether the pedestrian appears"))
    time_s: float = field(default=100.0, metadata=meta("when it steps onto the track (s)", min=0.0))
    ahead_m: float = field(
        default=8.0, metadata=meta("where: distance ahead of the leader along the path (m)", gt=0.0)
    )
    crossing_duration_s: float = field(
        default=6.0, metadata=meta("how long it stays on the track (s)", gt=0.0)
    )


@dataclass(frozen=True)
class ParkedSection:
    """``[mobility.parked]``: vehicles at fixed positions (link-budget studies)."""

    layout: str = field(
        default="pair", metadata=meta("pair | line | road", choices=("pair", "line", "road"))
    )
    distance_m: float = field(
        default=20.0, metadata=meta("pair: distance between the two (m)", gt=0.0)
    )
    count: int = field(default=2, metadata=meta("line/road: number of vehicles", min=2, max=5000))
    length_m: float = field(
        default=100.0, metadata=meta("line: length they are spread over (m)", gt=0.0)
    )
    spacing_m: float = field(
        default=20.0, metadata=meta("road: distance between neighbours (m)", gt=0.0)
    )


@dataclass(frozen=True)
class HighwaySection:
    """``[mobility.highway]``: a straight multi-lane road that wraps around (infinite highway)."""

    length_m: float = field(
        default=5000.0, metadata=meta("road length (m); x wraps around at it", gt=0.0)
    )
    density_per_m: float = field(
        default=0.12, metadata=meta("vehicles per metre of road, all lanes (veh/m)", gt=0.0)
    )
    lanes: int = field(default=1, metadata=meta("parallel lanes", min=1, max=16))
    lane_width_m: float = field(
        default=4.0, metadata=meta("distance between lane centres (m)", gt=0.0)
    )
    speed_mps: float = field(
        default=0.0, metadata=meta("speed of every vehicle along +x (m/s); 0 parks them", min=0.0)
    )
    placement: str = field(
        default="regular",
        metadata=meta(
            "regular (equal spacing, lanes staggered) | uniform (random, from the seed)",
            choices=("regular", "uniform"),
        ),
    )


@dataclass(frozen=True)
class MobilitySection:
    """``[mobility]``: how vehicles move."""

    kind: str = field(
        default="track",
        metadata=meta(
            "track | road | parked | highway",
            choices=("track", "road", "parked", "highway"),
        ),
    )
    motion_step_s: float = field(
        default=0.02, metadata=meta("kinematics integration step (s)", gt=0.0, max=0.1)
    )
    followers: int = field(
        default=1, metadata=meta("track/road: vehicles behind the leader", min=0)
    )
    road_length_m: float = field(
        default=2000.0, metadata=meta("road: length of the straight road (m)", gt=0.0)
    )
    track: TrackSection = field(default_factory=TrackSection)
    leader: LeaderSection = field(default_factory=LeaderSection)
    follower: FollowerSection = field(default_factory=FollowerSection)
    pedestrian: PedestrianSection = field(default_factory=PedestrianSection)
    parked: ParkedSection = field(default_factory=ParkedSection)
    highway: HighwaySection = field(default_factory=HighwaySection)
