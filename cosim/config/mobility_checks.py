"""Map a scenario's ``[mobility]`` table onto :mod:`agents.worlds` configurations, and check it.

Imported only when a table is otherwise valid: it imports the agents (highway-env).
"""

from __future__ import annotations

from pathlib import Path

from agents.controllers import IdmParams
from agents.pedestrian import PedestrianEvent
from agents.vehicle import VehicleConfigError
from agents.worlds import (
    LogFormatError,
    LogWorldConfig,
    ParkedWorldConfig,
    SumoWorldConfig,
    TrackWorldConfig,
)
from agents.worlds import build_world as build_agents_world
from agents.worlds.highway_world import HighwayWorldConfig
from agents.worlds.sumo_world import SumoError, load_libsumo, sumo_binary
from cosim.config.mobility_section import MobilitySection
from cosim.errors import Problem

# agents' config field → scenario dotted key, for error messages
TRACK_KEYS = {
    "track_width_m": "mobility.track.length_m",
    "track_height_m": "mobility.track.width_m",
    "corner_radius_m": "mobility.track.corner_radius_m",
    "road_length_m": "mobility.road_length_m",
    "n_vehicles": "mobility.followers",
    "cruise_speed_mps": "mobility.leader.cruise_speed_mps",
    "initial_gap_m": "mobility.follower.initial_gap_m",
    "follower_speed_profile": "mobility.follower.speed_profile",
    "time_s": "mobility.pedestrian.time_s",
    "distance_ahead_m": "mobility.pedestrian.ahead_m",
    "crossing_duration_s": "mobility.pedestrian.crossing_duration_s",
}
PARKED_KEYS = {
    "layout": "mobility.parked.layout",
    "distance_m": "mobility.parked.distance_m",
    "n_vehicles": "mobility.parked.count",
    "line_length_m": "mobility.parked.length_m",
    "spacing_m": "mobility.parked.spacing_m",
}


HIGHWAY_KEYS = {
    name: f"mobility.highway.{name}"
    for name in ("length_m", "density_per_m", "lanes", "lane_width_m", "speed_mps", "placement")
}


def highway_config(mobility: MobilitySection) -> HighwayWorldConfig:
    """The agents-side configuration of ``[mobility.highway]`` (raises VehicleConfigError)."""
    h = mobility.highway
    return HighwayWorldConfig(
        length_m=h.length_m,
        density_per_m=h.density_per_m,
        lanes=h.lanes,
        lane_width_m=h.lane_width_m,
        speed_mps=h.speed_mps,
        placement=h.placement,
    )


LOG_KEYS = {
    "wheelbase_m": "mobility.derive.wheelbase_m",
    "smoothing_s": "mobility.derive.smoothing_s",
}

WorldConfig = TrackWorldConfig | ParkedWorldConfig | LogWorldConfig | SumoWorldConfig


def sumo_config(mobility: MobilitySection, seed: int = 0) -> SumoWorldConfig:
    """The SUMO world of a ``kind = "sumo"`` table (``seed``: SUMO's ``--seed``)."""
    s = mobility.sumo
    return SumoWorldConfig(
        route_file=Path(s.route_file),
        net_file=Path(s.net_file) if s.net_file else None,
        nodes_file=Path(s.nodes_file) if s.nodes_file else None,
        edges_file=Path(s.edges_file) if s.edges_file else None,
        step_length_s=s.step_length_s,
        seed=seed,
        max_vehicles=s.max_vehicles,
        wheelbase_m=mobility.derive.wheelbase_m,
    )


def log_config(mobility: MobilitySection) -> LogWorldConfig:
    """The log replay of a ``kind = "trace"`` or ``"one"`` mobility table."""
    one = mobility.kind == "one"
    return LogWorldConfig(
        path=Path(mobility.one.path if one else mobility.trace.path),
        format="one" if one else "csv",
        normalize=mobility.one.normalize,
        wheelbase_m=mobility.derive.wheelbase_m,
        smoothing_s=mobility.derive.smoothing_s,
    )


def world_config(mobility: MobilitySection) -> WorldConfig:
    """The agents-side configuration of a scenario's mobility.

    Raises
    ------
    VehicleConfigError
        The combination of values is not drivable (e.g. a pedestrian closer than the
        emergency stopping distance).
    """
    if mobility.kind in ("trace", "one"):
        return log_config(mobility)
    if mobility.kind == "sumo":
        return sumo_config(mobility)
    if mobility.kind == "parked":
        p = mobility.parked
        return ParkedWorldConfig(
            layout=p.layout,
            distance_m=p.distance_m,
            n_vehicles=p.count,
            line_length_m=p.length_m,
            spacing_m=p.spacing_m,
        )
    f = mobility.follower
    defaults = IdmParams()
    idm = IdmParams(
        desired_speed_mps=max(defaults.desired_speed_mps, 1.3 * mobility.leader.cruise_speed_mps),
        min_gap_m=f.min_gap_m,
        time_headway_s=f.time_headway_s,
        max_accel_mps2=defaults.max_accel_mps2,
        comfort_decel_mps2=defaults.comfort_decel_mps2,
        delta=defaults.delta,
    )
    ped = mobility.pedestrian
    pedestrians = (
        (PedestrianEvent(ped.time_s, ped.ahead_m, ped.crossing_duration_s),) if ped.enabled else ()
    )
    return TrackWorldConfig(
        geometry="loop" if mobility.kind == "track" else "straight",
        track_width_m=mobility.track.length_m,
        track_height_m=mobility.track.width_m,
        corner_radius_m=mobility.track.corner_radius_m,
        road_length_m=mobility.road_length_m,
        n_vehicles=1 + mobility.followers,
        cruise_speed_mps=mobility.leader.cruise_speed_mps,
        initial_gap_m=f.initial_gap_m,
        idm=idm,
        pedestrians=pedestrians,
        follower_speed_profile=f.speed_profile or None,
    )


def mobility_problems(mobility: MobilitySection) -> list[Problem]:
    """Problems the agents' own checks find in a mobility table, with scenario dotted keys.

    The world is built (a few milliseconds) because some checks, such as a platoon longer
    than the lap, need the track.
    """
    if mobility.kind == "highway":
        try:
            highway_config(mobility)
        except VehicleConfigError as exc:
            return [Problem(dotted_key(key, HIGHWAY_KEYS), msg) for key, msg in exc.problems]
        return []
    if mobility.kind in ("trace", "one"):
        return log_problems(mobility)
    if mobility.kind == "sumo":
        return sumo_problems(mobility)
    keys = PARKED_KEYS if mobility.kind == "parked" else TRACK_KEYS
    try:
        build_agents_world(world_config(mobility))  # some checks need the built track
    except VehicleConfigError as exc:
        return [Problem(dotted_key(key, keys), msg) for key, msg in exc.problems]
    return []


def log_problems(mobility: MobilitySection) -> list[Problem]:
    """Problems of a log replay: the file's rows and columns, or the derivation keys."""
    path_key = f"mobility.{mobility.kind}.path"
    config = log_config(mobility)
    if not config.path.is_file():
        return []  # reported by resolve_mobility
    try:
        build_agents_world(config)
    except LogFormatError as exc:
        return [Problem(path_key, msg) for _, msg in exc.problems]
    except VehicleConfigError as exc:
        return [Problem(dotted_key(key, LOG_KEYS), msg) for key, msg in exc.problems]
    return []


def sumo_problems(mobility: MobilitySection) -> list[Problem]:
    """SUMO installed, and the motion step a divisor of SUMO's step (SUMO is not started)."""
    problems = []
    try:
        load_libsumo()
        sumo_binary("sumo")
    except SumoError as exc:
        problems.append(Problem("mobility.kind", exc.problems[0][1]))
    ratio = mobility.sumo.step_length_s / mobility.motion_step_s
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        problems.append(
            Problem(
                "mobility.motion_step_s",
                f"expected a divisor of mobility.sumo.step_length_s "
                f"{mobility.sumo.step_length_s} s, got {mobility.motion_step_s} s",
            )
        )
    return problems


def dotted_key(agents_key: str, keys: dict[str, str]) -> str:
    """Translate an agents config key (``pedestrians[0].time_s``) to a scenario dotted key."""
    leaf = agents_key.rsplit(".", 1)[-1]
    return keys.get(leaf, f"mobility ({agents_key})")
