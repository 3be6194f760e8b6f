"""What a simulated vehicle is: its physical parameters, its state, and the typed config error.

The kinematics that move a vehicle are in :mod:`agents.motion`, the controllers that drive it in
:mod:`agents.controllers`, the worlds that step many of them in :mod:`agents.worlds`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

GRAVITY_MPS2 = 9.80665
"""Standard gravity (m/s²)."""


class VehicleConfigError(ValueError):
    """A vehicle, track, controller or world parameter is invalid.

    Parameters
    ----------
    problems : iterable of (key, message)
        Every problem found, each naming the parameter (e.g. ``"corner_radius_m"``) and what was
        expected. Callers that know where the parameters came from (a scenario file) prefix the
        keys with their dotted path.
    """

    def __init__(self, problems: Iterable[tuple[str, str]]) -> None:
        self.problems: list[tuple[str, str]] = list(problems)
        super().__init__("; ".join(f"{key}: {msg}" for key, msg in self.problems))


def require_positive(problems: list[tuple[str, str]], key: str, value: float) -> None:
    """Append a problem to ``problems`` unless ``value`` is finite and > 0."""
    if not (math.isfinite(value) and value > 0.0):
        problems.append((key, f"expected a finite value > 0, got {value!r}"))


def require_non_negative(problems: list[tuple[str, str]], key: str, value: float) -> None:
    """Append a problem to ``problems`` unless ``value`` is finite and >= 0."""
    if not (math.isfinite(value) and value >= 0.0):
        problems.append((key, f"expected a finite value >= 0, got {value!r}"))


@dataclass(frozen=True, slots=True)
class VehicleSpec:
    """Physical parameters of a campus cart (defaults: an iCab-like electric golf cart).

    Attributes
    ----------
    length_m : float
        Body length (m). highway-env's bicycle model also uses it as the wheelbase: the heading
        rate is ``v·sin(β)/(length_m/2)`` with slip angle ``β = atan(tan(δ)/2)``.
    width_m : float
        Body width (m).
    mass_kg : float
        Mass including payload (kg); used by the rotor-power formula.
    max_steering_rad : float
        Steering-angle limit |δ| (rad). Must exceed the steady steering of the tightest corner,
        ``atan(2·tan(asin(length_m / (2·R))))`` (0.65 rad for R = 3.5 m, length 2.5 m).
    max_steering_rate_radps : float
        Steering slew-rate limit (rad/s); it also removes the step at a corner entry.
    max_speed_mps : float
        Speed limit of the cart (m/s).
    comfort_accel_mps2 : float
        Largest acceleration of normal driving (m/s²).
    comfort_decel_mps2 : float
        Largest deceleration of normal driving (m/s², positive number).
    emergency_decel_mps2 : float
        Deceleration of an emergency brake (m/s², positive); clearly harder than normal driving.
    rolling_resistance : float
        Rolling-resistance coefficient c_rr (dimensionless).
    drag_coefficient : float
        Aerodynamic drag coefficient C_d (dimensionless).
    frontal_area_m2 : float
        Frontal area A (m²).
    air_density_kgpm3 : float
        Air density ρ (kg/m³).
    """

    length_m: float = 2.5
    width_m: float = 1.2
    mass_kg: float = 500.0
    max_steering_rad: float = 0.8
    max_steering_rate_radps: float = 1.5
    max_speed_mps: float = 6.0
    comfort_accel_mps2: float = 1.0
    comfort_decel_mps2: float = 1.5
    emergency_decel_mps2: float = 3.0
    rolling_resistance: float = 0.015
    drag_coefficient: float = 0.9
    frontal_area_m2: float = 2.0
    air_density_kgpm3: float = 1.2

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        for key in (
            "length_m",
            "width_m",
            "mass_kg",
            "max_steering_rate_radps",
            "max_speed_mps",
            "comfort_accel_mps2",
            "comfort_decel_mps2",
            "emergency_decel_mps2",
        ):
            require_positive(problems, key, getattr(self, key))
        for key in (
            "rolling_resistance",
            "drag_coefficient",
            "frontal_area_m2",
            "air_density_kgpm3",
        ):
            require_non_negative(problems, key, getattr(self, key))
        if not (0.0 < self.max_steering_rad < math.pi / 2):
            problems.append(
                ("max_steering_rad", f"expected in (0, π/2), got {self.max_steering_rad}")
            )
        if self.emergency_decel_mps2 <= self.comfort_decel_mps2:
            problems.append(
                (
                    "emergency_decel_mps2",
                    "expected larger than comfort_decel_mps2 (an emergency "
                    f"brake is harder than normal driving), got {self.emergency_decel_mps2} <= "
                    f"{self.comfort_decel_mps2}",
                )
            )
        if problems:
            raise VehicleConfigError(problems)


class VehicleState(NamedTuple):
    """Snapshot of one vehicle (scalars; cheap to build and to unpack).

    Attributes
    ----------
    x_m, y_m : float
        Position of the body centre in the world frame (m).
    heading_rad : float
        Heading, wrapped into (−π, π] (rad, counter-clockwise from +x).
    speed_mps : float
        Speed, never negative (m/s).
    accel_mps2 : float
        Acceleration applied over the last integration step (m/s²).
    steering_rad : float
        Front-wheel steering angle applied over the last step (rad, positive = left).
    arc_m : float
        Position along the track's centreline (m); in [0, lap length) on a closed track.
    abnormal : bool
        Ground-truth label: is the vehicle in an abnormal manoeuvre at this instant.
    """

    x_m: float
    y_m: float
    heading_rad: float
    speed_mps: float
    accel_mps2: float
    steering_rad: float
    arc_m: float
    abnormal: bool


@dataclass(frozen=True, slots=True)
class VehicleStates:
    """States of all N vehicles of a world at one instant; every array has shape (N,).

    Attributes
    ----------
    x_m, y_m, heading_rad, speed_mps, accel_mps2, steering_rad, arc_m : ndarray of float
        As in :class:`VehicleState`, one entry per vehicle in the world's ``names`` order.
    abnormal : ndarray of bool
        Ground-truth abnormal-manoeuvre labels.
    """

    x_m: FloatArray
    y_m: FloatArray
    heading_rad: FloatArray
    speed_mps: FloatArray
    accel_mps2: FloatArray
    steering_rad: FloatArray
    arc_m: FloatArray
    abnormal: BoolArray

    FIELDS = VehicleState._fields
    """The state columns, in order: one home for the names (samples, traces and records)."""
    KINEMATIC_FIELDS = VehicleState._fields[:-1]
    """Every column but the ``abnormal`` label."""

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's snapshot (index into the world's ``names``)."""
        return VehicleState(
            float(self.x_m[index]),
            float(self.y_m[index]),
            float(self.heading_rad[index]),
            float(self.speed_mps[index]),
            float(self.accel_mps2[index]),
            float(self.steering_rad[index]),
            float(self.arc_m[index]),
            bool(self.abnormal[index]),
        )

    @staticmethod
    def from_rows(rows: list[VehicleState]) -> VehicleStates:
        """Stack per-vehicle snapshots into arrays (row order = vehicle order)."""

        table = np.array([row[:7] for row in rows], dtype=np.float64).reshape(len(rows), 7).T
        return VehicleStates(
            table[0],
            table[1],
            table[2],
            table[3],
            table[4],
            table[5],
            table[6],
            np.array([row.abnormal for row in rows], dtype=np.bool_),
        )
