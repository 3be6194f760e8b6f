"""Append-as-it-happens records of a run, exported as column tables at the end."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.vehicle import VehicleState, VehicleStates

OBSERVATION_COLUMNS = ("obs_x_m", "obs_y_m", "obs_steering_rad", "obs_power_w")
STATE_COLUMNS = VehicleStates.KINEMATIC_FIELDS
"""The true state columns of ``samples.csv`` (one home: :class:`agents.vehicle.VehicleStates`)."""


@dataclass(frozen=True, slots=True)
class Sample:
    """One sensor sample of one vehicle: what its frame carries.

    Attributes
    ----------
    vehicle : int
        Index of the vehicle that sensed it.
    index : int
        Sample number k of that vehicle (0, 1, ...).
    time_s : float
        Sampling instant (s), the frame's timestamp.
    observation : ndarray, shape (4,)
        x (m), y (m), steering (rad), rotor power (W), sensor noise included.
    abnormal : bool
        Ground truth at that instant (for evaluation; never read by another vehicle's filter).
    """

    vehicle: int
    index: int
    time_s: float
    observation: NDArray[np.float64]
    abnormal: bool


class SampleRecorder:
    """Per-vehicle state and sensor trace at the sampling instants.

    Rows are kept as Python tuples while the run goes (cheap appends) and stacked once.
    """

    def __init__(self, n_vehicles: int) -> None:
        self.n_vehicles = n_vehicles
        self._rows: list[tuple[Any, ...]] = []

    def append(self, sample: Sample, state: VehicleState) -> None:
        """Record one sample and the true state it was taken from."""
        self._rows.append(
            (
                sample.time_s,
                sample.vehicle,
                sample.index,
                *state[: len(STATE_COLUMNS)],
                sample.abnormal,
                *sample.observation.tolist(),
            )
        )

    def __len__(self) -> int:
        return len(self._rows)

    def columns(self) -> dict[str, NDArray[Any]]:
        """The trace as columns, sorted by (vehicle, time)."""
        names = ("time_s", "vehicle", "k", *STATE_COLUMNS, "abnormal", *OBSERVATION_COLUMNS)
        if not self._rows:
            return {name: np.empty(0) for name in names}
        table = list(zip(*self._rows, strict=True))
        out: dict[str, NDArray[Any]] = {}
        for name, values in zip(names, table, strict=True):
            if name in ("vehicle", "k"):
                out[name] = np.asarray(values, dtype=np.int64)
            elif name == "abnormal":
                out[name] = np.asarray(values, dtype=np.bool_)
            else:
                out[name] = np.asarray(values, dtype=np.float64)
        order = np.lexsort((out["time_s"], out["vehicle"]))
        return {name: col[order] for name, col in out.items()}

    def observations(
        self, vehicle: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """One vehicle's (times (T,), observations (T, 4), labels (T,)) in time order."""
        cols = self.columns()
        rows = cols["vehicle"] == vehicle
        obs = np.stack([cols[c][rows] for c in OBSERVATION_COLUMNS], axis=1)
        return cols["time_s"][rows], obs, cols["abnormal"][rows]
