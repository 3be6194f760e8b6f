"""Controllers as pure functions of scalars: lane keeping, speed keeping, IDM, speed profiles.

Lane keeping is highway-env's ``ControlledVehicle.steering_control`` cascade (lateral P → heading
reference → heading P → steering through the inverse bicycle model), evaluated on the track's
arc-length parametrisation instead of a highway-env lane index, so the reference is continuous
across segment boundaries (no early lane switch). The IDM is Treiber's, with the gap given as a
bumper-to-bumper arc length along the track.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agents.vehicle import VehicleConfigError, require_non_negative, require_positive


@dataclass(frozen=True, slots=True)
class LaneKeepingGains:
    """Gains of the lane-keeping cascade: highway-env's defaults, as gains, not time constants.

    highway-env computes ``KP_* = 1/TAU_*`` once at class definition, so overriding its ``TAU_*``
    changes nothing; here the gains themselves are the parameters.

    Attributes
    ----------
    kp_lateral_per_s : float
        Lateral-offset gain (1/s): lateral speed command = −kp·offset. highway-env: 1/0.6.
    kp_heading_per_s : float
        Heading gain (1/s): heading-rate command = kp·heading error. highway-env: 1/0.2.
    pursuit_time_s : float
        Preview time (s): the reference heading is the centreline heading at ``s + v·t``.
        highway-env: 0.1.
    min_control_speed_mps : float
        The cascade divides by the speed twice; it uses ``max(v, min_control_speed_mps)`` so the
        command stays finite and smooth near standstill (m/s). highway-env: 0.01.
    course_control : bool
        Track the reference with the direction of travel (heading + slip angle) and the
        previewed curvature as feed-forward (see :func:`lane_keeping_steering_rad`);
        False = highway-env's cascade.
    """

    kp_lateral_per_s: float = 1.0 / 0.6
    kp_heading_per_s: float = 1.0 / 0.2
    pursuit_time_s: float = 0.1
    min_control_speed_mps: float = 1.0
    course_control: bool = True

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        require_positive(problems, "kp_lateral_per_s", self.kp_lateral_per_s)
        require_positive(problems, "kp_heading_per_s", self.kp_heading_per_s)
        require_non_negative(problems, "pursuit_time_s", self.pursuit_time_s)
        require_positive(problems, "min_control_speed_mps", self.min_control_speed_mps)
        if problems:
            raise VehicleConfigError(problems)


def lane_keeping_steering_rad(
    lateral_m: float,
    heading_rad: float,
    preview_heading_rad: float,
    speed_mps: float,
    length_m: float,
    max_steering_rad: float,
    gains: LaneKeepingGains,
    preview_curvature_per_m: float = 0.0,
) -> float:
    """Steering command (rad): highway-env's lane-keeping cascade, optionally on the course.

    highway-env (``ControlledVehicle.steering_control``): lateral speed command
    ``−kp_lat·y``, heading reference ``ψ_ref = ψ_lane(s + v·τ_p) + asin(−kp_lat·y / v)``,
    heading-rate command ``r = kp_ψ·(ψ_ref − ψ)``, slip ``β = asin(L/2 · r/v)``, steering
    ``δ = atan(2·tan β)``.

    Its bicycle model moves the body centre along the *course* ``ψ + β``, not the heading; in a
    3.5 m corner β = 0.37 rad for a 2.5 m cart, and aligning the heading with the lane makes the
    cart cut ~0.3 m inside. With ``gains.course_control`` the reference is compared with the
    course that the commanded slip itself produces, ``κ + kp_ψ·(ψ_ref − ψ − β)/v =
    sin(β)·2/L``, solved for β by Newton's method (the left side falls and the right side rises
    with β, so the root is unique; 4 iterations reach 1e-12 rad). κ is the previewed centreline
    curvature (feed-forward of a steady turn). With ``course_control`` False and
    ``v ≥ min_control_speed_mps`` this is exactly highway-env's cascade.

    Parameters
    ----------
    lateral_m : float
        Signed offset from the centreline, positive to the left (m).
    heading_rad : float
        Vehicle heading (rad).
    preview_heading_rad : float
        Centreline heading at the preview point ``s + v·pursuit_time_s`` (rad).
    speed_mps : float
        Vehicle speed (m/s, ≥ 0); ``max(v, min_control_speed_mps)`` is used in the divisions.
    length_m : float
        Vehicle length = wheelbase of highway-env's bicycle model (m).
    max_steering_rad : float
        Steering limit (rad).
    gains : LaneKeepingGains
    preview_curvature_per_m : float
        Centreline curvature at the preview point (1/m, positive = left turn); used only with
        ``course_control``.

    Returns
    -------
    float
        Steering angle command (rad), clipped to ±max_steering_rad.
    """
    v = max(speed_mps, gains.min_control_speed_mps)
    half_length = 0.5 * length_m
    lateral_speed_command = -gains.kp_lateral_per_s * lateral_m
    heading_command = math.asin(min(max(lateral_speed_command / v, -1.0), 1.0))
    heading_ref = preview_heading_rad + min(max(heading_command, -math.pi / 4), math.pi / 4)
    error = (heading_ref - heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    if gains.course_control:
        gain = half_length * gains.kp_heading_per_s / v
        target = half_length * (preview_curvature_per_m + gains.kp_heading_per_s * error / v)
        slip_max = math.atan(0.5 * math.tan(max_steering_rad))
        slip = 0.0
        for _ in range(_NEWTON_ITERATIONS):
            slip -= (math.sin(slip) + gain * slip - target) / (math.cos(slip) + gain)
            slip = min(max(slip, -slip_max), slip_max)
    else:
        slip = math.asin(min(max(half_length * gains.kp_heading_per_s * error / v, -1.0), 1.0))
    steering = math.atan(2.0 * math.tan(slip))
    return min(max(steering, -max_steering_rad), max_steering_rad)


_NEWTON_ITERATIONS = 4


def rate_limited(previous: float, command: float, max_rate_per_s: float, dt_s: float) -> float:
    """Move from ``previous`` toward ``command`` by at most ``max_rate_per_s·dt_s``."""
    step = max_rate_per_s * dt_s
    return previous + min(max(command - previous, -step), step)


def speed_keeping_accel_mps2(
    speed_mps: float,
    target_speed_mps: float,
    kp_per_s: float,
    max_accel_mps2: float,
    max_decel_mps2: float,
) -> float:
    """highway-env's P speed controller ``kp·(v* − v)``, clipped to comfort limits (m/s²)."""
    accel = kp_per_s * (target_speed_mps - speed_mps)
    return min(max(accel, -max_decel_mps2), max_accel_mps2)


@dataclass(frozen=True, slots=True)
class IdmParams:
    """Intelligent Driver Model parameters, campus-sized (Treiber, Hennecke & Helbing 2000).

    Attributes
    ----------
    desired_speed_mps : float
        Free-road desired speed v0 (m/s). Above the leader's cruise speed so the follower keeps
        up; the steady gap then follows from :func:`idm_equilibrium_gap_m`.
    min_gap_m : float
        Jam distance s0, bumper to bumper (m).
    time_headway_s : float
        Desired time headway T (s).
    max_accel_mps2 : float
        Maximum acceleration a (m/s²).
    comfort_decel_mps2 : float
        Comfortable deceleration b (m/s², positive).
    delta : float
        Free-road exponent δ.
    """

    desired_speed_mps: float = 2.2
    min_gap_m: float = 3.0
    time_headway_s: float = 1.0
    max_accel_mps2: float = 1.0
    comfort_decel_mps2: float = 1.5
    delta: float = 4.0

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        for key in (
            "desired_speed_mps",
            "min_gap_m",
            "max_accel_mps2",
            "comfort_decel_mps2",
            "delta",
        ):
            require_positive(problems, key, getattr(self, key))
        require_non_negative(problems, "time_headway_s", self.time_headway_s)
        if problems:
            raise VehicleConfigError(problems)


def idm_acceleration_mps2(
    speed_mps: float, leader_speed_mps: float, gap_m: float, params: IdmParams
) -> float:
    """IDM acceleration (m/s²), unclipped.

    ``a·[1 − (v/v0)^δ − (s*/s)²]`` with ``s* = s0 + max(0, v·T + v·(v − v_l)/(2·√(a·b)))``.

    Parameters
    ----------
    speed_mps : float
        Ego speed v (m/s), ≥ 0.
    leader_speed_mps : float
        Leader speed v_l (m/s).
    gap_m : float
        Bumper-to-bumper gap s (m); values ≤ 1 mm are treated as 1 mm.
    params : IdmParams
    """
    p = params
    dynamic = speed_mps * p.time_headway_s + speed_mps * (speed_mps - leader_speed_mps) / (
        2.0 * math.sqrt(p.max_accel_mps2 * p.comfort_decel_mps2)
    )
    desired_gap = p.min_gap_m + max(0.0, dynamic)
    free = 1.0 - (max(speed_mps, 0.0) / p.desired_speed_mps) ** p.delta
    return p.max_accel_mps2 * (free - (desired_gap / max(gap_m, 1e-3)) ** 2)


def idm_equilibrium_gap_m(speed_mps: float, params: IdmParams) -> float:
    """Steady bumper gap (m) at which IDM keeps ``speed_mps`` behind a leader at the same speed.

    ``s_e(v) = (s0 + v·T) / √(1 − (v/v0)^δ)``; requires ``v < v0``.
    """
    p = params
    ratio = (speed_mps / p.desired_speed_mps) ** p.delta
    if ratio >= 1.0:
        raise VehicleConfigError(
            [
                (
                    "desired_speed_mps",
                    "expected above the cruise speed "
                    f"{speed_mps} m/s for a steady following gap, got "
                    f"{p.desired_speed_mps}",
                )
            ]
        )
    return (p.min_gap_m + speed_mps * p.time_headway_s) / math.sqrt(1.0 - ratio)


class SpeedProfile:
    """Piecewise-linear speed profile: speed (m/s) against time (s), held constant past both ends.

    Parameters
    ----------
    points : sequence of (time_s, speed_mps)
        Breakpoints with strictly increasing times and non-negative speeds.
    """

    def __init__(self, points: tuple[tuple[float, float], ...]) -> None:
        problems: list[tuple[str, str]] = []
        if len(points) < 1:
            problems.append(("speed_profile", "expected at least one (time_s, speed_mps) point"))
        times = np.array([p[0] for p in points], dtype=np.float64)
        speeds = np.array([p[1] for p in points], dtype=np.float64)
        if times.size > 1 and not np.all(np.diff(times) > 0):
            problems.append(("speed_profile", "expected strictly increasing times"))
        if not (np.all(np.isfinite(speeds)) and np.all(speeds >= 0)):
            problems.append(("speed_profile", "expected finite speeds >= 0 m/s"))
        if problems:
            raise VehicleConfigError(problems)
        self.times_s = times
        self.speeds_mps = speeds

    def speed_at(self, time_s: float) -> float:
        """Profile speed (m/s) at ``time_s`` (linear between breakpoints)."""
        return float(np.interp(time_s, self.times_s, self.speeds_mps))

    def slope_at(self, time_s: float) -> float:
        """Profile acceleration (m/s²) at ``time_s`` (of the piece containing it; 0 outside)."""
        t = self.times_s
        if t.size < 2 or time_s < t[0] or time_s >= t[-1]:
            return 0.0
        i = int(np.searchsorted(t, time_s, side="right")) - 1
        return float((self.speeds_mps[i + 1] - self.speeds_mps[i]) / (t[i + 1] - t[i]))
