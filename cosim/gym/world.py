"""A world with parked background vehicles added after the moving ones."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from agents.vehicle import FloatArray, VehicleSpec, VehicleState, VehicleStates
from agents.worlds.base import World


class WithParked:
    """``inner``'s vehicles (stations ``0 .. M−1``) and ``K`` parked ones (``M .. M+K−1``).

    Parked vehicles stand at fixed positions, heading +x, speed 0, never abnormal.

    Parameters
    ----------
    inner : World
        The moving vehicles (the carts of the track).
    parked_m : ndarray, shape (K, 2)
        Positions of the parked vehicles (m).
    spec : VehicleSpec, optional
        Physical parameters of the parked vehicles (default: the first moving vehicle's).
    """

    def __init__(
        self, inner: World, parked_m: NDArray[np.float64], spec: VehicleSpec | None = None
    ) -> None:
        self.inner = inner
        self.time_s = inner.time_s
        self.members = len(inner.names)
        self.parked_m = np.asarray(parked_m, dtype=np.float64).reshape(-1, 2)
        k = self.parked_m.shape[0]
        self.names = (*inner.names, *(f"parked_{i:02d}" for i in range(k)))
        self.specs = (*inner.specs, *((spec or inner.specs[0]),) * k)
        self._parked_states = [
            VehicleState(float(x), float(y), 0.0, 0.0, 0.0, 0.0, 0.0, False)
            for x, y in self.parked_m
        ]

    def step(self, dt_s: float) -> None:
        """Advance the moving vehicles by ``dt_s`` seconds."""
        self.inner.step(dt_s)
        self.time_s = self.inner.time_s

    def positions_m(self) -> FloatArray:
        """Positions of all vehicles, shape (M + K, 2) (m)."""
        return np.concatenate([self.inner.positions_m(), self.parked_m])

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's state."""
        if index < self.members:
            return self.inner.state_of(index)
        return self._parked_states[index - self.members]

    def states(self) -> VehicleStates:
        """All vehicles' states."""
        inner = self.inner.states()
        rows = [inner_row(inner, i) for i in range(self.members)]
        return VehicleStates.from_rows([*rows, *self._parked_states])


def inner_row(states: VehicleStates, i: int) -> VehicleState:
    """Row ``i`` of ``states`` as a :class:`VehicleState`."""
    return VehicleState(
        float(states.x_m[i]),
        float(states.y_m[i]),
        float(states.heading_rad[i]),
        float(states.speed_mps[i]),
        float(states.accel_mps2[i]),
        float(states.steering_rad[i]),
        float(states.arc_m[i]),
        bool(states.abnormal[i]),
    )
