"""A straight multi-lane highway that wraps around: the setting of highway-scale radio studies.

Vehicles stand on ``lanes`` parallel lanes of a road of ``length_m`` at a density of
``density_per_m`` vehicles per metre of road (all lanes together), and drive along +x at a
constant speed per lane (0: parked). The road is a torus in x: a vehicle leaving at
``x = length_m`` re-enters at ``x = 0``, and the distance between two vehicles is measured the
short way round (:func:`wrapped_offsets_m`), so that every vehicle sees the same density of
neighbours and interferers on both sides — an infinite highway without edges. (A ring road would
do the same but distorts distances: 1.6 % at 500 m on a 5 km ring.)

Placement: ``"regular"`` puts vehicles at equal spacing ``lanes / density_per_m`` along each
lane, lanes staggered (the analytical model of Sepulcre et al. 2022 assumes equal spacing);
``"uniform"`` draws positions uniformly on the road from the caller's generator (a Poisson
process conditioned on the count).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agents.periodic import wrapped_offsets_m
from agents.vehicle import (
    FloatArray,
    VehicleConfigError,
    VehicleSpec,
    VehicleState,
    VehicleStates,
    require_non_negative,
    require_positive,
)

PLACEMENTS = ("regular", "uniform")

__all__ = ["HighwayWorld", "HighwayWorldConfig", "highway_names", "wrapped_offsets_m"]


@dataclass(frozen=True, slots=True)
class HighwayWorldConfig:
    """Where the highway's vehicles are and how fast they go.

    Attributes
    ----------
    length_m : float
        Road length (m); x wraps around at it.
    density_per_m : float
        Vehicles per metre of road, all lanes together (veh/m).
    lanes : int
        Parallel lanes, ``lane_width_m`` apart (y = 0, w, 2w, ...).
    lane_width_m : float
        Distance between lane centres (m).
    speed_mps : float
        Speed of every vehicle along +x (m/s); 0 parks them.
    placement : str
        ``"regular"`` or ``"uniform"`` (see the module docstring).
    vehicle : VehicleSpec
        Physical parameters shared by all vehicles.
    """

    length_m: float = 5000.0
    density_per_m: float = 0.12
    lanes: int = 1
    lane_width_m: float = 4.0
    speed_mps: float = 0.0
    placement: str = "regular"
    vehicle: VehicleSpec = field(default_factory=VehicleSpec)

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        require_positive(problems, "length_m", self.length_m)
        require_positive(problems, "density_per_m", self.density_per_m)
        require_positive(problems, "lane_width_m", self.lane_width_m)
        require_non_negative(problems, "speed_mps", self.speed_mps)
        if self.lanes < 1:
            problems.append(("lanes", f"expected >= 1, got {self.lanes}"))
        if self.placement not in PLACEMENTS:
            problems.append(("placement", f"expected one of {PLACEMENTS}, got {self.placement!r}"))
        if not problems and self.count < 2:
            problems.append(
                ("density_per_m", f"{self.density_per_m} veh/m on {self.length_m} m: < 2 vehicles")
            )
        if problems:
            raise VehicleConfigError(problems)

    @property
    def count(self) -> int:
        """Number of vehicles, round(density × length)."""
        return round(self.density_per_m * self.length_m)


def highway_names(count: int) -> tuple[str, ...]:
    """``("v0000", "v0001", ...)``: ids that sort in slot order."""
    width = max(4, len(str(count - 1)))
    return tuple(f"v{i:0{width}d}" for i in range(count))


class HighwayWorld:
    """Vehicles on a wrap-around highway, at constant speed (see :class:`HighwayWorldConfig`).

    Parameters
    ----------
    config : HighwayWorldConfig
    rng : numpy.random.Generator, optional
        Draws the positions of the ``"uniform"`` placement (required for it).
    """

    def __init__(self, config: HighwayWorldConfig, rng: np.random.Generator | None = None) -> None:
        n = config.count
        self.config = config
        self.length_m = config.length_m
        self.period_x_m = config.length_m
        """x wraps around at this (m): a :class:`~agents.periodic.PeriodicWorld`."""
        self.names = highway_names(n)
        self.specs = (config.vehicle,) * n
        self.time_s = 0.0
        lane = np.arange(n) % config.lanes
        if config.placement == "regular":
            x0 = np.arange(n, dtype=np.float64) * (config.length_m / n)
        else:
            if rng is None:
                raise VehicleConfigError([("placement", "'uniform' needs a random generator")])
            x0 = np.sort(rng.uniform(0.0, config.length_m, n))
        self._x0 = x0
        self._y = lane * config.lane_width_m
        self._speed = np.full(n, config.speed_mps)
        self._refresh()

    def _refresh(self) -> None:
        x = np.mod(self._x0 + self._speed * self.time_s, self.length_m)
        n = x.shape[0]
        zeros = np.zeros(n)
        self._states = VehicleStates(
            x,
            self._y.astype(np.float64),
            zeros,
            self._speed.copy(),
            zeros,
            zeros,
            x.copy(),
            np.zeros(n, dtype=np.bool_),
        )
        self._positions = np.column_stack([x, self._states.y_m])

    def step(self, dt_s: float) -> None:
        """Advance time by ``dt_s`` (s); moving vehicles wrap around at ``length_m``."""
        if not dt_s > 0.0:
            raise VehicleConfigError([("dt_s", f"expected > 0, got {dt_s}")])
        self.time_s += dt_s
        if self.config.speed_mps > 0.0:
            self._refresh()

    def positions_m(self) -> FloatArray:
        """Positions, shape (N, 2), x in [0, length_m) (m). A fresh array."""
        return self._positions.copy()

    def states(self) -> VehicleStates:
        """States now; the arrays are shared, do not modify them."""
        return self._states

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's state now."""
        return self._states.state_of(index)
