"""Per-vehicle recorded series (from a CSV log, a ONE trace or a run) and their completion.

A :class:`VehicleLog` holds one vehicle's rows in time order with whatever columns the source
had; :func:`complete` fills the missing sensor channels with :mod:`agents.derived_sensing`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agents.derived_sensing import derive_kinematics
from agents.vehicle import FloatArray, VehicleConfigError

REQUIRED = ("time_s", "vehicle", "x_m", "y_m")
OPTIONAL = ("heading_rad", "speed_mps", "accel_mps2", "steering_rad", "power_w", "abnormal")
CHANNELS = ("x_m", "y_m", "heading_rad", "speed_mps", "accel_mps2", "steering_rad", "power_w")
"""Float channels of a completed log (``power_w`` only when recorded: see :func:`complete`)."""


class LogFormatError(VehicleConfigError):
    """A recorded log is malformed; ``problems`` are ``(column, "file: row r, column c: …")``."""


@dataclass(frozen=True)
class VehicleLog:
    """One vehicle's rows, strictly increasing in time.

    Attributes
    ----------
    name : str
        Vehicle id, as text.
    times_s : ndarray, shape (T,)
        Row times (s), strictly increasing.
    channels : dict of str to ndarray (T,)
        Float columns present (any of :data:`CHANNELS`).
    abnormal : ndarray of bool, shape (T,)
        Labels (all False when the source has none).
    """

    name: str
    times_s: FloatArray
    channels: dict[str, FloatArray]
    abnormal: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.bool_))

    @property
    def first_s(self) -> float:
        """Time of the first row (s): the vehicle enters."""
        return float(self.times_s[0])

    @property
    def last_s(self) -> float:
        """Time of the last row (s): the vehicle leaves after it."""
        return float(self.times_s[-1])


def complete(log: VehicleLog, wheelbase_m: float, smoothing_s: float = 0.0) -> VehicleLog:
    """``log`` with every channel of :data:`CHANNELS` but ``power_w`` present.

    Recorded channels are kept as they are; missing ones come from
    :func:`agents.derived_sensing.derive_kinematics`. ``power_w`` is left absent when not
    recorded: the sensors then compute it from speed and acceleration as for simulated vehicles.
    """
    if not wheelbase_m > 0.0:
        raise VehicleConfigError([("wheelbase_m", f"expected > 0, got {wheelbase_m}")])
    ch = dict(log.channels)
    derived = derive_kinematics(
        log.times_s, ch["x_m"], ch["y_m"], wheelbase_m, smoothing_s, ch.get("speed_mps")
    )
    for key in ("heading_rad", "speed_mps", "accel_mps2", "steering_rad"):
        if key not in ch:
            ch[key] = derived[key]
    abnormal = (
        log.abnormal if log.abnormal.size == log.times_s.size else np.zeros(log.times_s.size, bool)
    )
    return VehicleLog(log.name, log.times_s, ch, abnormal)
