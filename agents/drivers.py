"""Drivers: who decides a cart's acceleration and steering each step.

- :class:`LaneKeeper` — steering for every cart (highway-env's cascade on the arc-length
  parametrisation, with curvature feed-forward and a speed floor near standstill).
- :class:`LeaderDriver` — cruise at a set speed; emergency brake for a pedestrian on the path
  within sensing range, wait, resume.
- :class:`IdmFollowerDriver` — IDM behind the cart ahead, gap measured as arc length.
- :class:`ProfileFollowerDriver` — follow a piecewise-linear speed profile, with an IDM safety
  cap so it never drives into the cart ahead.
"""

from __future__ import annotations

from collections.abc import Sequence

from agents.controllers import (
    IdmParams,
    LaneKeepingGains,
    SpeedProfile,
    idm_acceleration_mps2,
    lane_keeping_steering_rad,
    speed_keeping_accel_mps2,
)
from agents.motion import CartKinematics
from agents.pedestrian import PedestrianCrossing


def bumper_gap_m(rear: CartKinematics, front: CartKinematics) -> float:
    """Bumper-to-bumper arc gap (m) from ``rear``'s front bumper to ``front``'s rear bumper."""
    centre_gap = rear.track.gap_m(rear.arc_m, front.arc_m)
    return centre_gap - 0.5 * (rear.spec.length_m + front.spec.length_m)


class LaneKeeper:
    """Lane-keeping steering command of one cart.

    Parameters
    ----------
    gains : LaneKeepingGains
    """

    def __init__(self, gains: LaneKeepingGains) -> None:
        self.gains = gains

    def steering_command_rad(self, cart: CartKinematics) -> float:
        """Steering command (rad) from the cart's arc position, lateral offset and heading."""
        v = cart.speed
        preview = cart.track.pose_at(cart.arc_m + v * self.gains.pursuit_time_s)
        return lane_keeping_steering_rad(
            cart.lateral_m,
            cart.heading,
            preview.heading_rad,
            v,
            cart.spec.length_m,
            cart.spec.max_steering_rad,
            self.gains,
            preview.curvature_per_m,
        )


class LeaderDriver:
    """Cruise control plus an emergency brake for pedestrians.

    Parameters
    ----------
    cruise_speed_mps : float
        Target speed (m/s).
    speed_gain_per_s : float
        Gain of the proportional speed controller (1/s); highway-env's ``KP_A`` is 1/0.6.
    sensing_range_m : float
        A pedestrian on the path is detected when the arc distance from the front bumper to it
        is within [0, sensing_range_m] (m).
    """

    def __init__(
        self, cruise_speed_mps: float, speed_gain_per_s: float, sensing_range_m: float
    ) -> None:
        self.cruise_speed_mps = cruise_speed_mps
        self.speed_gain_per_s = speed_gain_per_s
        self.sensing_range_m = sensing_range_m

    def pedestrian_ahead(
        self, cart: CartKinematics, time_s: float, crossings: Sequence[PedestrianCrossing]
    ) -> bool:
        """True if a pedestrian on the path is within sensing range ahead of the front bumper."""
        front_arc = cart.arc_m + 0.5 * cart.spec.length_m
        for crossing in crossings:
            if crossing.on_path(time_s):
                distance = cart.track.gap_m(front_arc, crossing.arc_m)
                if 0.0 <= distance <= self.sensing_range_m:
                    return True
        return False

    def acceleration_mps2(self, cart: CartKinematics, braking: bool) -> float:
        """Acceleration command (m/s²): full emergency deceleration while ``braking``."""
        if braking:
            return -cart.spec.emergency_decel_mps2
        spec = cart.spec
        return speed_keeping_accel_mps2(
            cart.speed,
            self.cruise_speed_mps,
            self.speed_gain_per_s,
            spec.comfort_accel_mps2,
            spec.comfort_decel_mps2,
        )


class IdmFollowerDriver:
    """IDM car-following on the arc gap, braking capped at the cart's emergency deceleration.

    Parameters
    ----------
    params : IdmParams
    """

    def __init__(self, params: IdmParams) -> None:
        self.params = params

    def acceleration_mps2(
        self, cart: CartKinematics, ahead: CartKinematics, time_s: float
    ) -> float:
        """Acceleration command (m/s²) behind ``ahead`` (``time_s`` unused: IDM is stationary)."""
        accel = idm_acceleration_mps2(
            cart.speed, ahead.speed, bumper_gap_m(cart, ahead), self.params
        )
        return min(max(accel, -cart.spec.emergency_decel_mps2), self.params.max_accel_mps2)


class ProfileFollowerDriver:
    """Speed-profile tracking (feed-forward slope + P), never above the IDM safety acceleration.

    Parameters
    ----------
    profile : SpeedProfile
        Speed to follow against simulation time.
    speed_gain_per_s : float
        Proportional gain on the speed error (1/s).
    safety : IdmParams
        IDM used only as a cap; its ``desired_speed_mps`` should exceed every profile speed so the
        cap binds only when the cart ahead is close.
    """

    def __init__(self, profile: SpeedProfile, speed_gain_per_s: float, safety: IdmParams) -> None:
        self.profile = profile
        self.speed_gain_per_s = speed_gain_per_s
        self.safety = safety

    def acceleration_mps2(
        self, cart: CartKinematics, ahead: CartKinematics, time_s: float
    ) -> float:
        """Acceleration command (m/s²) at ``time_s``."""
        spec = cart.spec
        target = self.profile.speed_at(time_s)
        track = self.profile.slope_at(time_s) + self.speed_gain_per_s * (target - cart.speed)
        track = min(max(track, -spec.comfort_decel_mps2), spec.comfort_accel_mps2)
        cap = idm_acceleration_mps2(cart.speed, ahead.speed, bumper_gap_m(cart, ahead), self.safety)
        return max(min(track, cap), -spec.emergency_decel_mps2)
