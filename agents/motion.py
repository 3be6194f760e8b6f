"""Kinematics: highway-env's bicycle model on a track, with the guards a campus cart needs.

:class:`CartKinematics` is a highway-env ``Vehicle`` whose ``step`` (the modified bicycle model,
explicit Euler) does the integration. Around it:

- the acceleration is clamped so the speed stays in [0, max_speed] (highway-env integrates down to
  −40 m/s);
- the steering is slew-rate limited and clipped to the cart's limit;
- the heading is wrapped into (−π, π] (highway-env never wraps it);
- highway-env's per-step global closest-lane search is replaced by tracking the arc position
  along the track from the previous segment (also gives the lateral offset the controller needs).
"""

from __future__ import annotations

import math

from highway_env.road.lane import AbstractLane
from highway_env.vehicle.kinematics import Vehicle

from agents.controllers import rate_limited
from agents.track import Track, wrap_angle_rad
from agents.vehicle import VehicleSpec, VehicleState


class CartKinematics(Vehicle):
    """A campus cart moving on a :class:`~agents.track.Track`.

    Parameters
    ----------
    track : Track
        Track the cart drives on (its highway-env Road hosts the cart).
    spec : VehicleSpec
        Physical parameters.
    arc_m : float
        Initial arc position of the body centre (m).
    speed_mps : float
        Initial speed (m/s, ≥ 0).
    lateral_m : float
        Initial lateral offset from the centreline (m, positive to the left).

    Attributes
    ----------
    arc_m, lateral_m : float
        Current arc position (m) and lateral offset (m) of the body centre.
    accel_mps2, steering_rad : float
        Acceleration and steering applied over the last step (after clamping and rate limiting).
    """

    speed: float
    heading: float
    lane: AbstractLane | None

    def __init__(
        self,
        track: Track,
        spec: VehicleSpec,
        arc_m: float,
        speed_mps: float,
        lateral_m: float = 0.0,
    ) -> None:
        # Instance attributes shadow highway-env's highway-sized class constants.
        self.LENGTH = spec.length_m
        self.WIDTH = spec.width_m
        self.track = track
        self.spec = spec
        self._segment = track.segment_of(arc_m)
        pose = track.pose_at(arc_m)
        x = pose.x_m - lateral_m * math.sin(pose.heading_rad)
        y = pose.y_m + lateral_m * math.cos(pose.heading_rad)
        self.arc_m = track.normalise_arc(arc_m)
        self.lateral_m = lateral_m
        self.accel_mps2 = 0.0
        self.steering_rad = 0.0
        super().__init__(track.road, [x, y], pose.heading_rad, max(speed_mps, 0.0))
        self.MAX_SPEED = spec.max_speed_mps
        self.MIN_SPEED = 0.0
        self.on_state_update()

    def advance(self, accel_command_mps2: float, steering_command_rad: float, dt_s: float) -> None:
        """Apply commands for one integration step of ``dt_s`` seconds.

        The acceleration is clamped so that ``0 ≤ v + a·dt ≤ max_speed`` (a stop ends exactly at
        0 m/s, never reversing); the steering moves toward its command at most
        ``max_steering_rate_radps·dt`` and stays within ±``max_steering_rad``.
        """
        v = self.speed
        accel = min(max(accel_command_mps2, -v / dt_s), (self.spec.max_speed_mps - v) / dt_s)
        steering = rate_limited(
            self.steering_rad, steering_command_rad, self.spec.max_steering_rate_radps, dt_s
        )
        limit = self.spec.max_steering_rad
        steering = min(max(steering, -limit), limit)
        self.accel_mps2 = accel
        self.steering_rad = steering
        self.action = {"steering": steering, "acceleration": accel}
        Vehicle.step(self, dt_s)
        self.speed = max(float(self.speed), 0.0)
        self.heading = wrap_angle_rad(float(self.heading))

    def step(self, dt: float) -> None:
        """highway-env's entry point: integrate with the current action, with the same guards."""
        self.advance(float(self.action["acceleration"]), float(self.action["steering"]), dt)

    def on_state_update(self) -> None:
        """Track the arc position from the last segment (replaces highway-env's global search)."""
        arc, lateral, segment = self.track.track_point(
            float(self.position[0]), float(self.position[1]), self._segment
        )
        self.arc_m, self.lateral_m = arc, lateral
        if segment != self._segment or self.lane is None:
            self._segment = segment
            self.lane_index = self.track.lane_indices[segment]
            self.lane = self.track.road.network.get_lane(self.lane_index)

    @property
    def segment(self) -> int:
        """Index of the track segment the cart is on."""
        return self._segment

    def snapshot(self, abnormal: bool) -> VehicleState:
        """Current state as a :class:`~agents.vehicle.VehicleState`."""
        return VehicleState(
            float(self.position[0]),
            float(self.position[1]),
            self.heading,
            self.speed,
            self.accel_mps2,
            self.steering_rad,
            self.arc_m,
            abnormal,
        )
