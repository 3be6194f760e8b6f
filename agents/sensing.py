"""On-board sensing: odometry x, y, steering angle and rotor power, with Gaussian sensor noise.

Rotor power is not simulated by highway-env; it is derived from the longitudinal motion:

    P = m·v·(a + g·c_rr) + ½·ρ·C_d·A·v³            (W)

(inertia and rolling resistance times speed, plus aerodynamic drag power). It is **signed** by
default: negative while braking (regenerative braking of an electric cart). ``"traction"``
clips it at 0 (a motor that only drives). At standstill P = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from agents.vehicle import (
    GRAVITY_MPS2,
    FloatArray,
    VehicleConfigError,
    VehicleSpec,
    VehicleState,
    require_non_negative,
)
from agents.worlds.base import World

POWER_MODES = ("signed", "traction")


@runtime_checkable
class RecordedPower(Protocol):
    """A world that may know its vehicles' rotor power (a replayed log with a power column)."""

    def recorded_power_w(self, index: int) -> float | None:
        """Vehicle ``index``'s power now (W), or None to compute it from speed and acceleration."""
        ...


def rotor_power_w(
    speed_mps: float, accel_mps2: float, spec: VehicleSpec, mode: str = "signed"
) -> float:
    """Rotor power (W) of a cart at speed ``speed_mps`` (m/s) accelerating at ``accel_mps2`` (m/s²).

    ``mode`` is ``"signed"`` (negative when braking) or ``"traction"`` (clipped at 0).
    """
    v = speed_mps
    power = (
        spec.mass_kg * v * (accel_mps2 + GRAVITY_MPS2 * spec.rolling_resistance)
        + 0.5 * spec.air_density_kgpm3 * spec.drag_coefficient * spec.frontal_area_m2 * v**3
    )
    return max(power, 0.0) if mode == "traction" else power


def rotor_power_w_array(
    speed_mps: FloatArray, accel_mps2: FloatArray, spec: VehicleSpec, mode: str = "signed"
) -> FloatArray:
    """Vectorised :func:`rotor_power_w`: arrays of any (common) shape in, same shape out (W)."""
    v = np.asarray(speed_mps, dtype=np.float64)
    power = (
        spec.mass_kg * v * (np.asarray(accel_mps2) + GRAVITY_MPS2 * spec.rolling_resistance)
        + 0.5 * spec.air_density_kgpm3 * spec.drag_coefficient * spec.frontal_area_m2 * v**3
    )
    return np.maximum(power, 0.0) if mode == "traction" else power


@dataclass(frozen=True, slots=True)
class SensorNoise:
    """Standard deviations of the zero-mean Gaussian noise added to each channel.

    Attributes
    ----------
    position_std_m : float
        Odometry noise on x and on y, independently (m).
    steering_std_rad : float
        Steering-angle encoder noise (rad).
    power_std_w : float
        Rotor-power measurement noise (W).
    power_mode : str
        ``"signed"`` or ``"traction"``, see :func:`rotor_power_w`.
    """

    position_std_m: float = 0.02
    steering_std_rad: float = 0.002
    power_std_w: float = 10.0
    power_mode: str = "signed"

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        require_non_negative(problems, "position_std_m", self.position_std_m)
        require_non_negative(problems, "steering_std_rad", self.steering_std_rad)
        require_non_negative(problems, "power_std_w", self.power_std_w)
        if self.power_mode not in POWER_MODES:
            problems.append(
                ("power_mode", f"expected one of {POWER_MODES}, got {self.power_mode!r}")
            )
        if problems:
            raise VehicleConfigError(problems)


class Observation(NamedTuple):
    """One sample of one vehicle: the observation vector Z_k = [x, y, s, p] and the label.

    Attributes
    ----------
    x_m, y_m : float
        Odometry position (m).
    steering_rad : float
        Steering angle (rad).
    power_w : float
        Rotor power (W).
    abnormal : bool
        Ground-truth label (not noisy).
    """

    x_m: float
    y_m: float
    steering_rad: float
    power_w: float
    abnormal: bool


class VehicleSensor:
    """The sensors of one vehicle of a world, with their own random generator.

    Parameters
    ----------
    world : World
        World the vehicle lives in.
    index : int
        Index of the vehicle in ``world.names``.
    noise : SensorNoise
    rng : numpy.random.Generator
        This sensor's own generator (one per vehicle): four standard normals per sample.
    """

    def __init__(
        self, world: World, index: int, noise: SensorNoise, rng: np.random.Generator
    ) -> None:
        if not 0 <= index < len(world.names):
            raise VehicleConfigError(
                [("index", f"expected in [0, {len(world.names)}), got {index}")]
            )
        self.world = world
        self.index = index
        self.noise = noise
        self.rng = rng
        self._spec = world.specs[index]
        self._recorded = world if isinstance(world, RecordedPower) else None
        self._std = (
            noise.position_std_m,
            noise.position_std_m,
            noise.steering_std_rad,
            noise.power_std_w,
        )

    def rekey(self, rng: np.random.Generator) -> None:
        """Draw noise from ``rng`` from now on (a new vehicle took this sensor's slot)."""
        self.rng = rng

    def sample(self, state: VehicleState | None = None) -> Observation:
        """Observe the vehicle now.

        Parameters
        ----------
        state : VehicleState, optional
            The vehicle's current state if the caller has already read it (saves reading the
            world twice); by default it is read from the world.
        """
        if state is None:
            state = self.world.state_of(self.index)
        zx, zy, zs, zp = self.rng.standard_normal(4).tolist()
        sx, sy, ss, sp = self._std
        recorded = self._recorded.recorded_power_w(self.index) if self._recorded else None
        power = (
            recorded
            if recorded is not None
            else rotor_power_w(state.speed_mps, state.accel_mps2, self._spec, self.noise.power_mode)
        )
        return Observation(
            state.x_m + sx * zx,
            state.y_m + sy * zy,
            state.steering_rad + ss * zs,
            power + sp * zp,
            state.abnormal,
        )
