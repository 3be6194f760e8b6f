"""The object the co-simulation kernel steps: a set of named vehicles with states."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from agents.vehicle import FloatArray, VehicleSpec, VehicleState, VehicleStates


@runtime_checkable
class World(Protocol):
    """Structural type of every world (track, parked, trace replay).

    Attributes
    ----------
    names : tuple of str
        Vehicle names; index i of every array refers to ``names[i]``.
    specs : tuple of VehicleSpec
        Physical parameters per vehicle (the sensors need mass and drag for rotor power).
    time_s : float
        Current simulation time (s).
    """

    names: tuple[str, ...]
    specs: tuple[VehicleSpec, ...]
    time_s: float

    def step(self, dt_s: float) -> None:
        """Advance the world by ``dt_s`` seconds (> 0)."""
        ...

    def positions_m(self) -> FloatArray:
        """Positions of all vehicles, shape (N, 2), columns x, y (m). A fresh array."""
        ...

    def states(self) -> VehicleStates:
        """All vehicles' states at ``time_s`` (arrays of shape (N,))."""
        ...

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's state at ``time_s`` (scalars; cheap)."""
        ...


@runtime_checkable
class Closable(Protocol):
    """A world holding something outside Python (a SUMO simulation) until :meth:`close`."""

    def close(self) -> None:
        """Release it; the world is not stepped afterwards."""
        ...
