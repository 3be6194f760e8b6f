"""A leader and followers driving on a loop or a straight road, with pedestrian events."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from agents.controllers import (
    IdmParams,
    LaneKeepingGains,
    SpeedProfile,
    idm_equilibrium_gap_m,
)
from agents.drivers import (
    IdmFollowerDriver,
    LaneKeeper,
    LeaderDriver,
    ProfileFollowerDriver,
    bumper_gap_m,
)
from agents.labels import ManoeuvreLabeler
from agents.motion import CartKinematics
from agents.pedestrian import PedestrianCrossing, PedestrianEvent
from agents.track import LoopTrack, StraightRoad, Track
from agents.vehicle import (
    FloatArray,
    VehicleConfigError,
    VehicleSpec,
    VehicleState,
    VehicleStates,
    require_non_negative,
    require_positive,
)
from agents.worlds.names import default_names

logger = logging.getLogger(__name__)

GEOMETRIES = ("loop", "straight")
STOP_MARGIN_M = 0.5
"""Least distance (m) that must remain before a pedestrian after an emergency stop."""


@dataclass(frozen=True, slots=True)
class TrackWorldConfig:
    """A platoon on a track. Defaults reproduce the paper's perimeter monitoring (2 iCabs, loop).

    Attributes
    ----------
    geometry : str
        ``"loop"`` (rounded rectangle) or ``"straight"`` (one long lane along +x).
    track_width_m, track_height_m : float
        Outer extent of the loop's centreline (m): 38 × 33.
    corner_radius_m : float
        Loop corner radius (m); 3.5 gives a 136.0 m lap (800 samples at 10 Hz, 1.7 m/s).
    road_length_m : float
        Nominal length of the straight road (m); positions beyond extrapolate.
    n_vehicles : int
        Leader plus ``n_vehicles − 1`` followers, each following the one ahead.
    names : tuple of str or None
        Vehicle names, leader first; default ``("leader", "follower")`` or
        ``("leader", "follower_1", ...)``.
    cruise_speed_mps : float
        Leader's cruise speed (m/s); every vehicle starts at it.
    leader_start_arc_m : float or None
        Leader's initial arc position (m). None: 0 on the loop (followers wrap behind it); on
        the straight road, just far enough that the last follower starts at arc 0.
    initial_gap_m : float or None
        Initial bumper-to-bumper gap between consecutive vehicles (m). None: the IDM
        equilibrium gap at the cruise speed.
    vehicle : VehicleSpec
        Physical parameters shared by all vehicles.
    idm : IdmParams
        Car-following parameters of the IDM followers (and the safety cap of profile followers,
        with its desired speed raised above the profile).
    lane_keeping : LaneKeepingGains
        Steering gains of every vehicle.
    speed_gain_per_s : float
        Proportional speed-keeping gain (1/s), leader and profile followers.
    sensing_range_m : float
        Leader's pedestrian detection range, from its front bumper along the track (m).
    pedestrians : tuple of PedestrianEvent
        Pedestrian crossings in front of the leader (empty: perimeter monitoring).
    follower_speed_profile : tuple of (time_s, speed_mps) or None
        If given, every follower follows this piecewise-linear speed profile (with an IDM safety
        cap) instead of IDM.
    label_speed_fraction : float
        ``f`` of the ground-truth labels (:mod:`agents.labels`): slowed = below f·cruise.
    """

    geometry: str = "loop"
    track_width_m: float = 38.0
    track_height_m: float = 33.0
    corner_radius_m: float = 3.5
    road_length_m: float = 2000.0
    n_vehicles: int = 2
    names: tuple[str, ...] | None = None
    cruise_speed_mps: float = 1.7
    leader_start_arc_m: float | None = None
    initial_gap_m: float | None = None
    vehicle: VehicleSpec = field(default_factory=VehicleSpec)
    idm: IdmParams = field(default_factory=IdmParams)
    lane_keeping: LaneKeepingGains = field(default_factory=LaneKeepingGains)
    speed_gain_per_s: float = 1.0 / 0.6
    sensing_range_m: float = 15.0
    pedestrians: tuple[PedestrianEvent, ...] = ()
    follower_speed_profile: tuple[tuple[float, float], ...] | None = None
    label_speed_fraction: float = 0.9

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        if self.geometry not in GEOMETRIES:
            problems.append(("geometry", f"expected one of {GEOMETRIES}, got {self.geometry!r}"))
        if self.n_vehicles < 1:
            problems.append(("n_vehicles", f"expected >= 1, got {self.n_vehicles}"))
        if self.names is not None and len(self.names) != self.n_vehicles:
            problems.append(("names", f"expected {self.n_vehicles} names, got {len(self.names)}"))
        require_positive(problems, "cruise_speed_mps", self.cruise_speed_mps)
        require_positive(problems, "speed_gain_per_s", self.speed_gain_per_s)
        require_positive(problems, "sensing_range_m", self.sensing_range_m)
        if self.cruise_speed_mps > self.vehicle.max_speed_mps:
            problems.append(
                (
                    "cruise_speed_mps",
                    "expected <= vehicle.max_speed_mps "
                    f"{self.vehicle.max_speed_mps}, got {self.cruise_speed_mps}",
                )
            )
        if self.initial_gap_m is not None:
            require_non_negative(problems, "initial_gap_m", self.initial_gap_m)
        if not 0.0 < self.label_speed_fraction <= 1.0:
            problems.append(
                ("label_speed_fraction", f"expected in (0, 1], got {self.label_speed_fraction}")
            )
        stop_m = self.cruise_speed_mps**2 / (2.0 * self.vehicle.emergency_decel_mps2)
        for i, ped in enumerate(self.pedestrians):
            room = min(ped.distance_ahead_m, self.sensing_range_m)
            if room <= stop_m + STOP_MARGIN_M:
                problems.append(
                    (
                        f"pedestrians[{i}].distance_ahead_m",
                        f"expected min(distance_ahead_m, sensing_range_m) > "
                        f"{stop_m + STOP_MARGIN_M:.2f} m (emergency stopping distance "
                        f"+ {STOP_MARGIN_M} m), got {room}",
                    )
                )
        if self.follower_speed_profile is not None:
            try:
                SpeedProfile(self.follower_speed_profile)
            except VehicleConfigError as err:
                problems.extend(("follower_speed_profile", msg) for _, msg in err.problems)
        if problems:
            raise VehicleConfigError(problems)


def build_track(config: TrackWorldConfig) -> Track:
    """The config's track geometry."""
    if config.geometry == "loop":
        return LoopTrack(
            config.track_width_m,
            config.track_height_m,
            config.corner_radius_m,
            speed_limit_mps=config.vehicle.max_speed_mps,
        )
    return StraightRoad(config.road_length_m, speed_limit_mps=config.vehicle.max_speed_mps)


class TrackWorld:
    """Leader + followers on a track, stepped by the kernel at its integration rate.

    Parameters
    ----------
    config : TrackWorldConfig

    Attributes
    ----------
    names, specs, time_s
        See :class:`~agents.worlds.base.World`.
    track : Track
        The geometry (and its highway-env Road, which holds the carts).
    carts : list of CartKinematics
        Leader first.
    brake_onsets_s : list of float
        Times at which the leader started an emergency brake.
    crossings : list of PedestrianCrossing
        Pedestrians placed so far.
    """

    def __init__(self, config: TrackWorldConfig) -> None:
        self.config = config
        n = config.n_vehicles
        self.names = config.names or default_names(n)
        self.specs = (config.vehicle,) * n
        self.time_s = 0.0
        self.track = build_track(config)
        spec = config.vehicle
        gap = (
            config.initial_gap_m
            if config.initial_gap_m is not None
            else idm_equilibrium_gap_m(config.cruise_speed_mps, config.idm)
        )
        pitch = gap + spec.length_m
        if self.track.closed and n * pitch >= self.track.length_m:
            raise VehicleConfigError(
                [
                    (
                        "n_vehicles",
                        f"expected a platoon shorter than the lap "
                        f"{self.track.length_m:.1f} m, got {n} × {pitch:.2f} m",
                    )
                ]
            )
        start = config.leader_start_arc_m
        if start is None:
            start = 0.0 if self.track.closed else (n - 1) * pitch
        self.carts = [
            CartKinematics(self.track, spec, start - i * pitch, config.cruise_speed_mps)
            for i in range(n)
        ]
        self.track.road.vehicles.extend(self.carts)
        self._keeper = LaneKeeper(config.lane_keeping)
        self._leader = LeaderDriver(
            config.cruise_speed_mps, config.speed_gain_per_s, config.sensing_range_m
        )
        self._followers: list[IdmFollowerDriver | ProfileFollowerDriver]
        if config.follower_speed_profile is None:
            self._followers = [IdmFollowerDriver(config.idm) for _ in range(n - 1)]
        else:
            profile = SpeedProfile(config.follower_speed_profile)
            top = max(float(profile.speeds_mps.max()), config.cruise_speed_mps)
            safety = _replace_desired_speed(config.idm, 10.0 * top + 1.0)
            self._followers = [
                ProfileFollowerDriver(profile, config.speed_gain_per_s, safety)
                for _ in range(n - 1)
            ]
        self._labelers = [
            ManoeuvreLabeler(config.cruise_speed_mps, config.label_speed_fraction) for _ in range(n)
        ]
        self._labels = [False] * n
        self._pending = sorted(config.pedestrians, key=lambda p: p.time_s)
        self.crossings: list[PedestrianCrossing] = []
        self.brake_onsets_s: list[float] = []
        self._braking = False
        self._cache: VehicleStates | None = None
        self._accel = [0.0] * n
        self._steer = [0.0] * n

    @property
    def leader_braking(self) -> bool:
        """True while the leader brakes for a pedestrian."""
        return self._braking

    def step(self, dt_s: float) -> None:
        """Advance by ``dt_s`` seconds: decide every command from the current states, then move."""
        if not dt_s > 0.0:
            raise VehicleConfigError([("dt_s", f"expected > 0, got {dt_s}")])
        t = self.time_s
        carts = self.carts
        leader = carts[0]
        while self._pending and self._pending[0].time_s <= t:
            event = self._pending.pop(0)
            arc = self.track.normalise_arc(
                leader.arc_m + 0.5 * leader.spec.length_m + event.distance_ahead_m
            )
            self.crossings.append(PedestrianCrossing(event, arc))
            logger.debug("pedestrian at arc %.2f m from t=%.2f s", arc, t)
        braking = self._leader.pedestrian_ahead(leader, t, self.crossings)
        if braking and not self._braking:
            self.brake_onsets_s.append(t)
            self._labelers[0].start_now()
            for labeler in self._labelers[1:]:
                labeler.arm()
        self._braking = braking
        accel, steer = self._accel, self._steer
        accel[0] = self._leader.acceleration_mps2(leader, braking)
        steer[0] = self._keeper.steering_command_rad(leader)
        for i, driver in enumerate(self._followers, start=1):
            accel[i] = driver.acceleration_mps2(carts[i], carts[i - 1], t)
            steer[i] = self._keeper.steering_command_rad(carts[i])
        for cart, a, d in zip(carts, accel, steer, strict=True):
            cart.advance(a, d, dt_s)
        self.time_s = t + dt_s
        for i, (cart, labeler) in enumerate(zip(carts, self._labelers, strict=True)):
            self._labels[i] = labeler.update(cart.speed)
        for ahead, behind in zip(self._labelers, self._labelers[1:], strict=False):
            if ahead.idle:
                behind.disarm()
        self._cache = None

    def positions_m(self) -> FloatArray:
        """Positions (N, 2) (m), a fresh array."""
        return np.array([cart.position for cart in self.carts])

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's current state."""
        return self.carts[index].snapshot(self._labels[index])

    def states(self) -> VehicleStates:
        """All vehicles' current states (cached until the next step; do not modify)."""
        if self._cache is None:
            self._cache = VehicleStates.from_rows(
                [cart.snapshot(label) for cart, label in zip(self.carts, self._labels, strict=True)]
            )
        return self._cache

    def bumper_gaps_m(self) -> FloatArray:
        """Bumper gap from each follower to the vehicle ahead, shape (N − 1,) (m)."""
        return np.array(
            [bumper_gap_m(self.carts[i], self.carts[i - 1]) for i in range(1, len(self.carts))]
        )

    def pedestrian_distance_m(self) -> float:
        """Arc distance (m) from the leader's front bumper to the nearest pedestrian on the path.

        ``inf`` when no pedestrian is on the path.
        """
        leader = self.carts[0]
        front = leader.arc_m + 0.5 * leader.spec.length_m
        distances = [
            self.track.gap_m(front, c.arc_m) for c in self.crossings if c.on_path(self.time_s)
        ]
        return min(distances, default=math.inf)


def _replace_desired_speed(params: IdmParams, desired_speed_mps: float) -> IdmParams:
    return IdmParams(
        desired_speed_mps,
        params.min_gap_m,
        params.time_headway_s,
        params.max_accel_mps2,
        params.comfort_decel_mps2,
        params.delta,
    )


def emergency_stop_config(
    pedestrian_time_s: float = 85.0,
    distance_ahead_m: float = 8.0,
    crossing_duration_s: float = 6.0,
) -> TrackWorldConfig:
    """The paper's Scenario II: the default loop platoon plus one pedestrian before the leader."""
    return TrackWorldConfig(
        pedestrians=(PedestrianEvent(pedestrian_time_s, distance_ahead_m, crossing_duration_s),)
    )
