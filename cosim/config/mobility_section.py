"""``[mobility]``: how vehicles move (track, road, parked, logs, SUMO) and its sub-tables."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from cosim.config.schema import meta
from cosim.errors import Problem

KINDS = ("track", "road", "parked", "trace", "one", "sumo", "highway")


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
class TraceSection:
    """``[mobility.trace]``: a recorded CSV log (``docs/worlds.md``)."""

    path: str = field(
        default="",
        metadata=meta("trace: CSV log time_s, vehicle, x_m, y_m[, ...] (relative to this file)"),
    )


@dataclass(frozen=True)
class OneSection:
    """``[mobility.one]``: a ONE ExternalMovement trace."""

    path: str = field(
        default="", metadata=meta("one: ExternalMovement file (relative to this file)")
    )
    normalize: bool = field(
        default=True,
        metadata=meta("one: times and positions relative to the header's minima, as ONE does"),
    )


@dataclass(frozen=True)
class SumoSection:
    """``[mobility.sumo]``: live SUMO traffic through libsumo (``pip install -e ".[sumo]"``)."""

    route_file: str = field(
        default="", metadata=meta("sumo: routes and flows .rou.xml (relative to this file)")
    )
    net_file: str = field(
        default="", metadata=meta("sumo: a .net.xml; empty = netconvert nodes_file + edges_file")
    )
    nodes_file: str = field(
        default="", metadata=meta("sumo: plain node XML for netconvert (relative to this file)")
    )
    edges_file: str = field(
        default="", metadata=meta("sumo: plain edge XML for netconvert (relative to this file)")
    )
    step_length_s: float = field(
        default=0.1, metadata=meta("sumo: SUMO's step (s); states are held between steps", gt=0.0)
    )
    max_vehicles: int = field(
        default=100, metadata=meta("sumo: radio slots, the most vehicles present at once", min=1)
    )


@dataclass(frozen=True)
class DeriveSection:
    """``[mobility.derive]``: sensor channels derived from logged positions."""

    wheelbase_m: float = field(
        default=2.5, metadata=meta("bicycle-model wheelbase for derived steering (m)", gt=0.0)
    )
    smoothing_s: float = field(
        default=0.0,
        metadata=meta("Gaussian σ on positions before differentiating (s); 0 = none", min=0.0),
    )


@dataclass(frozen=True)
class MobilitySection:
    """``[mobility]``: how vehicles move."""

    kind: str = field(
        default="track",
        metadata=meta("track | road | parked | trace | one | sumo | highway", choices=KINDS),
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
    trace: TraceSection = field(default_factory=TraceSection)
    one: OneSection = field(default_factory=OneSection)
    sumo: SumoSection = field(default_factory=SumoSection)
    derive: DeriveSection = field(default_factory=DeriveSection)
    record_motion: bool = field(
        default=False,
        metadata=meta(
            "write motion.csv: every vehicle's true state at every motion step "
            "(cosim export reads it)"
        ),
    )


def resolve_mobility(
    section: MobilitySection, base_dir: Path, problems: list[Problem]
) -> MobilitySection:
    """Make the log paths of ``section`` absolute (against ``base_dir``) and check they exist."""
    trace_path = str((base_dir / section.trace.path).resolve()) if section.trace.path else ""
    one_path = str((base_dir / section.one.path).resolve()) if section.one.path else ""
    wanted = {"trace": ("mobility.trace.path", trace_path), "one": ("mobility.one.path", one_path)}
    if section.kind in wanted:
        key, path = wanted[section.kind]
        if not path:
            problems.append(Problem(key, f"missing: kind = {section.kind!r} needs a file"))
        elif not Path(path).is_file():
            problems.append(Problem(key, f"file not found: {path}"))
    sumo = section.sumo
    sumo_paths = {
        key: str((base_dir / getattr(sumo, key)).resolve()) if getattr(sumo, key) else ""
        for key in ("route_file", "net_file", "nodes_file", "edges_file")
    }
    if section.kind == "sumo":
        needed = ["route_file", "net_file"] if sumo.net_file else ["route_file"]
        if not sumo.net_file:
            needed += ["nodes_file", "edges_file"] if sumo.nodes_file or sumo.edges_file else []
            if not (sumo.nodes_file or sumo.edges_file):
                problems.append(
                    Problem(
                        "mobility.sumo.net_file",
                        "missing: give net_file, or nodes_file and edges_file for netconvert",
                    )
                )
        for key in needed:
            if not sumo_paths[key]:
                problems.append(Problem(f"mobility.sumo.{key}", "missing: kind = 'sumo' needs it"))
            elif not Path(sumo_paths[key]).is_file():
                problems.append(
                    Problem(f"mobility.sumo.{key}", f"file not found: {sumo_paths[key]}")
                )
    return dataclasses.replace(
        section,
        trace=dataclasses.replace(section.trace, path=trace_path),
        one=dataclasses.replace(section.one, path=one_path),
        sumo=dataclasses.replace(
            sumo,
            route_file=sumo_paths["route_file"],
            net_file=sumo_paths["net_file"],
            nodes_file=sumo_paths["nodes_file"],
            edges_file=sumo_paths["edges_file"],
        ),
    )


def input_files(section: MobilitySection) -> tuple[Path, ...]:
    """Files the motion of ``section`` is read from (its paths are absolute once resolved)."""
    if section.kind == "trace":
        return (Path(section.trace.path),)
    if section.kind == "one":
        return (Path(section.one.path),)
    if section.kind == "sumo":
        s = section.sumo
        files = (s.route_file, s.net_file, s.nodes_file, s.edges_file)
        return tuple(Path(f) for f in files if f)
    return ()
