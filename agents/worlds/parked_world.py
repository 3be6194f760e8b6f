"""Vehicles standing still at fixed positions, for link-budget and MAC studies without motion."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agents.vehicle import (
    VehicleConfigError,
    VehicleSpec,
    VehicleState,
    VehicleStates,
    require_positive,
)
from agents.worlds.names import default_names

LAYOUTS = ("pair", "line", "road")


@dataclass(frozen=True, slots=True)
class ParkedWorldConfig:
    """Where the parked vehicles stand (all on the x axis, heading +x, speed 0).

    Attributes
    ----------
    layout : str
        ``"pair"``: two vehicles ``distance_m`` apart, at x = 0 and x = distance_m.
        ``"line"``: ``n_vehicles`` evenly spread over a segment of ``line_length_m``
        (x_i = i·line_length_m/(N−1)).
        ``"road"``: ``n_vehicles`` along a long road, ``spacing_m`` apart (x_i = i·spacing_m).
    distance_m : float
        Distance between the two vehicles of ``"pair"`` (m).
    n_vehicles : int
        Number of vehicles for ``"line"`` and ``"road"`` (``"pair"`` is always 2).
    line_length_m : float
        Length of the ``"line"`` segment (m).
    spacing_m : float
        Spacing of the ``"road"`` layout (m).
    names : tuple of str or None
        Vehicle names; default ``("leader", "follower")`` for two, else
        ``("leader", "follower_1", ...)``.
    vehicle : VehicleSpec
        Physical parameters shared by all vehicles.
    """

    layout: str = "pair"
    distance_m: float = 100.0
    n_vehicles: int = 2
    line_length_m: float = 100.0
    spacing_m: float = 50.0
    names: tuple[str, ...] | None = None
    vehicle: VehicleSpec = field(default_factory=VehicleSpec)

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        if self.layout not in LAYOUTS:
            problems.append(("layout", f"expected one of {LAYOUTS}, got {self.layout!r}"))
        if self.layout == "pair":
            require_positive(problems, "distance_m", self.distance_m)
        elif self.n_vehicles < 2:
            problems.append(("n_vehicles", f"expected >= 2, got {self.n_vehicles}"))
        if self.layout == "line":
            require_positive(problems, "line_length_m", self.line_length_m)
        if self.layout == "road":
            require_positive(problems, "spacing_m", self.spacing_m)
        if self.names is not None and len(self.names) != self.count:
            problems.append(("names", f"expected {self.count} names, got {len(self.names)}"))
        if problems:
            raise VehicleConfigError(problems)

    @property
    def count(self) -> int:
        """Number of vehicles."""
        return 2 if self.layout == "pair" else self.n_vehicles

    def x_positions_m(self) -> np.ndarray:
        """x coordinates of the vehicles, shape (N,) (m)."""
        if self.layout == "pair":
            return np.array([0.0, self.distance_m])
        if self.layout == "line":
            return np.linspace(0.0, self.line_length_m, self.n_vehicles)
        return np.arange(self.n_vehicles, dtype=np.float64) * self.spacing_m


class ParkedWorld:
    """Vehicles at fixed positions: time advances, nothing moves, nobody is abnormal.

    Parameters
    ----------
    config : ParkedWorldConfig
    """

    def __init__(self, config: ParkedWorldConfig) -> None:
        n = config.count
        self.names = config.names or default_names(n)
        self.specs = (config.vehicle,) * n
        self.time_s = 0.0
        x = config.x_positions_m()
        self._positions = np.column_stack([x, np.zeros(n)])
        zeros = np.zeros(n)
        self._states = VehicleStates(
            x.copy(),
            zeros.copy(),
            zeros.copy(),
            zeros.copy(),
            zeros.copy(),
            zeros.copy(),
            x.copy(),
            np.zeros(n, bool),
        )
        self._rows = [self._states.state_of(i) for i in range(n)]

    def step(self, dt_s: float) -> None:
        """Advance time by ``dt_s`` (s)."""
        if not dt_s > 0.0:
            raise VehicleConfigError([("dt_s", f"expected > 0, got {dt_s}")])
        self.time_s += dt_s

    def positions_m(self) -> np.ndarray:
        """Fixed positions, shape (N, 2) (m)."""
        return self._positions.copy()

    def states(self) -> VehicleStates:
        """States (constant); the arrays are shared, do not modify them."""
        return self._states

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's (constant) state."""
        return self._rows[index]
