"""Live SUMO traffic through libsumo: vehicles that enter and leave, in a fixed set of slots.

SUMO runs in this process (libsumo, no TraCI socket). The kernel's motion step calls
:meth:`SumoWorld.step`; SUMO is stepped every ``step_length_s`` of that clock, and between two
SUMO steps every vehicle's state is **held** (not interpolated). Set the kernel's motion step to
``step_length_s`` (or a divisor of it). The state cosim sees at time ``t`` is the one SUMO's
FCD output labels ``t`` (SUMO's step ``t`` moves the vehicles; ``simulation.getTime()`` then
already reads ``t + step_length_s``).

Conventions converted (SUMO → cosim):

- SUMO's position is the **front bumper's centre**; cosim's is the **vehicle's centre**, which
  is also where the antenna is: ``centre = front − (length / 2)·(cos h, sin h)``.
- SUMO's angle is navigational (degrees, 0 = north, clockwise); cosim's heading is
  mathematical (radians, 0 = +x, counter-clockwise, in (−π, π]): ``h = π/2 − radians(angle)``.
- speed and acceleration are SUMO's; steering is derived from the heading rate through the
  bicycle model (:func:`agents.derived_sensing.steering_from_curvature_rad`); no label
  (``abnormal`` is False).

Vehicles take the lowest free slot when SUMO inserts them and free it when SUMO removes them;
``names[i]`` is slot ``i``'s current SUMO id (``slot<i>`` while it has never been used), so the
engine can key the newcomer's random streams by its own id. libsumo holds **one simulation per
process**: a second :class:`SumoWorld` while one is open raises :class:`SumoError`; call
:meth:`close` when done (runs do).
"""

from __future__ import annotations

import contextlib
import heapq
import io
import logging
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.derived_sensing import steering_from_curvature_rad
from agents.vehicle import FloatArray, VehicleConfigError, VehicleSpec, VehicleState, VehicleStates

logger = logging.getLogger(__name__)

INSTALL_HINT = 'SUMO is not installed: pip install -e ".[sumo]"'
MOVING_MPS = 0.1
"""Below this speed the derived steering is 0."""


class SumoError(VehicleConfigError):
    """SUMO is missing, failed to start or to build the network; ``problems[0][1]`` says why."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__([(key, message)])


@dataclass(frozen=True, slots=True)
class SumoWorldConfig:
    """A SUMO simulation as the mobility source.

    Attributes
    ----------
    route_file : Path
        Routes and flows (``.rou.xml``).
    net_file : Path or None
        A ready network (``.net.xml``); if None, ``nodes_file`` and ``edges_file`` are turned
        into one by ``netconvert`` in a temporary directory when the world starts.
    nodes_file, edges_file : Path or None
        Plain node and edge XML for ``netconvert``.
    step_length_s : float
        SUMO's step (s).
    seed : int
        SUMO's ``--seed``.
    max_vehicles : int
        Slots (stations): the most vehicles present at once.
    wheelbase_m : float
        Bicycle-model wheelbase for derived steering (m).
    extra_args : tuple of str
        More SUMO command-line options.
    """

    route_file: Path
    net_file: Path | None = None
    nodes_file: Path | None = None
    edges_file: Path | None = None
    step_length_s: float = 0.1
    seed: int = 0
    max_vehicles: int = 100
    wheelbase_m: float = 2.5
    extra_args: tuple[str, ...] = ()
    vehicle: VehicleSpec = field(default_factory=VehicleSpec)

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        if self.net_file is None and (self.nodes_file is None or self.edges_file is None):
            problems.append(("net_file", "expected a net file, or nodes and edges files"))
        if not self.step_length_s > 0.0:
            problems.append(("step_length_s", f"expected > 0, got {self.step_length_s}"))
        if self.max_vehicles < 1:
            problems.append(("max_vehicles", f"expected >= 1, got {self.max_vehicles}"))
        if problems:
            raise VehicleConfigError(problems)


def sumo_binary(name: str = "sumo") -> str:
    """Path of a SUMO tool (``sumo``, ``netconvert``) of the installed ``eclipse-sumo``."""
    try:
        import sumo  # the eclipse-sumo wheel

        candidate = Path(sumo.SUMO_HOME) / "bin" / name
        if candidate.is_file():
            return str(candidate)
    except ImportError:
        pass
    found = shutil.which(name)
    if found is None:
        raise SumoError("mobility.kind", INSTALL_HINT)
    return found


def load_libsumo() -> Any:
    """The libsumo module, or :class:`SumoError` with the install hint."""
    # libsumo prints a pyarrow version warning on import (it matters only for Parquet output,
    # which cosim does not use): keep it out of the run's stdout, in the debug log
    captured = io.StringIO()
    try:
        with contextlib.redirect_stdout(captured):
            import libsumo
    except ImportError:
        raise SumoError("mobility.kind", INSTALL_HINT) from None
    if captured.getvalue():
        logger.debug("libsumo on import: %s", captured.getvalue().strip())
    return libsumo


def build_network(nodes_file: Path, edges_file: Path, out_file: Path) -> None:
    """Run ``netconvert`` on plain node/edge XML; :class:`SumoError` with its own message."""
    command = [
        sumo_binary("netconvert"),
        "--node-files",
        str(nodes_file),
        "--edge-files",
        str(edges_file),
        "--output-file",
        str(out_file),
        "--no-warnings",
    ]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        text = (done.stderr or done.stdout).strip().splitlines()
        raise SumoError("mobility.sumo.edges_file", f"netconvert failed: {' '.join(text[-3:])}")


class SumoWorld:
    """SUMO's vehicles in ``max_vehicles`` slots; a :class:`~cosim.engine.hooks.ChangingPopulation`.

    Parameters
    ----------
    config : SumoWorldConfig
    """

    def __init__(self, config: SumoWorldConfig) -> None:
        self.config = config
        self._sumo = load_libsumo()
        if self._sumo.simulation.isLoaded():
            raise SumoError(
                "mobility.kind",
                "libsumo runs one simulation per process and one is open (close it first)",
            )
        n = config.max_vehicles
        self.names: tuple[str, ...] = tuple(f"slot{i}" for i in range(n))
        self.specs = (config.vehicle,) * n
        self.time_s = 0.0
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        net = config.net_file
        nodes, edges = config.nodes_file, config.edges_file
        if net is None and nodes is not None and edges is not None:
            self._tmp = tempfile.TemporaryDirectory(prefix="cosim-sumo-")
            net = Path(self._tmp.name) / "network.net.xml"
            try:
                build_network(nodes, edges, net)
            except SumoError:
                self._close_quietly()
                raise
        self.command = [
            sumo_binary("sumo"),
            "--net-file",
            str(net),
            "--route-files",
            str(config.route_file),
            "--step-length",
            repr(config.step_length_s),
            "--seed",
            str(config.seed),
            "--no-step-log",
            "true",
            *config.extra_args,
        ]
        try:
            self._sumo.start(self.command)
        except Exception as exc:  # libsumo raises TraCIException or FatalTraCIError
            self._close_quietly()
            raise SumoError("mobility.sumo", f"SUMO failed to start: {exc}") from None
        tc = self._sumo.constants
        self._vars = (
            tc.VAR_POSITION,
            tc.VAR_SPEED,
            tc.VAR_ANGLE,
            tc.VAR_ACCELERATION,
            tc.VAR_LENGTH,
        )
        self._slot_of: dict[str, int] = {}
        self._free = list(range(n))
        heapq.heapify(self._free)
        self._ids: list[str] = list(self.names)
        self._table = np.zeros((n, 6))  # x, y, heading, speed, accel, steering
        self._active = np.zeros(n, dtype=np.bool_)
        self._states: VehicleStates | None = None
        self._label_s = -config.step_length_s
        self.sumo_steps = 0
        self._advance()  # SUMO's step 0: the state labelled t = 0

    def _advance(self) -> None:
        sumo = self._sumo
        try:
            sumo.simulationStep()
        except Exception as exc:
            raise SumoError("mobility.sumo", f"SUMO stopped: {exc}") from None
        self.sumo_steps += 1
        self._label_s += self.config.step_length_s
        for vid in sumo.simulation.getDepartedIDList():
            sumo.vehicle.subscribe(vid, self._vars)
        results = sumo.vehicle.getAllSubscriptionResults()
        for vid in [v for v in self._slot_of if v not in results]:
            slot = self._slot_of.pop(vid)
            self._active[slot] = False
            heapq.heappush(self._free, slot)
        if results:
            self._store(results)
        self.names = tuple(self._ids)
        self._states = None

    def _slot_for(self, vid: str) -> int:
        """The slot of a vehicle SUMO has just inserted (the lowest free one)."""
        if not self._free:
            raise SumoError(
                "mobility.sumo.max_vehicles",
                f"more than {self.config.max_vehicles} vehicles at once at "
                f"t = {self._label_s:.1f} s: raise mobility.sumo.max_vehicles",
            )
        slot = heapq.heappop(self._free)
        self._slot_of[vid] = slot
        self._ids[slot] = vid
        self._active[slot] = True
        return slot

    def _store(self, results: dict[str, dict[int, Any]]) -> None:
        """Convert one step's subscription results into the slots' rows (vectorised)."""
        tc = self._sumo.constants
        slot_of = self._slot_of
        known = [slot_of.get(vid, -1) for vid in results]
        new = np.array([k < 0 for k in known])
        slots = np.array(
            [k if k >= 0 else self._slot_for(vid) for vid, k in zip(results, known, strict=True)]
        )
        values = list(results.values())
        front = np.array([v[tc.VAR_POSITION] for v in values], dtype=np.float64)
        angle_deg = np.array([v[tc.VAR_ANGLE] for v in values], dtype=np.float64)
        half = 0.5 * np.array([v[tc.VAR_LENGTH] for v in values], dtype=np.float64)
        speed = np.array([v[tc.VAR_SPEED] for v in values], dtype=np.float64)
        accel = np.array([v[tc.VAR_ACCELERATION] for v in values], dtype=np.float64)
        h = np.pi / 2 - np.radians(angle_deg)
        cos_h, sin_h = np.cos(h), np.sin(h)
        heading = np.arctan2(sin_h, cos_h)
        table = self._table
        # steering: heading change per metre (curvature) through the bicycle model
        turn = np.remainder(heading - table[slots, 2] + np.pi, 2 * np.pi) - np.pi
        moving = ~new & (speed > MOVING_MPS)
        curvature = np.where(
            moving, turn / (np.maximum(speed, MOVING_MPS) * self.config.step_length_s), 0.0
        )
        table[slots, 0] = front[:, 0] - half * cos_h
        table[slots, 1] = front[:, 1] - half * sin_h
        table[slots, 2] = heading
        table[slots, 3] = speed
        table[slots, 4] = accel
        table[slots, 5] = steering_from_curvature_rad(curvature, self.config.wheelbase_m)

    def step(self, dt_s: float) -> None:
        """Advance the clock by ``dt_s`` (s); SUMO steps each time its next label is reached."""
        if not dt_s > 0.0:
            raise VehicleConfigError([("dt_s", f"expected > 0, got {dt_s}")])
        self.time_s += dt_s
        while self._label_s + self.config.step_length_s <= self.time_s + 1e-9:
            self._advance()

    def active(self) -> np.ndarray:
        """Which slots hold a vehicle SUMO has now, shape (N,)."""
        return self._active.copy()

    def vehicle_ids(self) -> dict[str, int]:
        """SUMO id → slot of every vehicle present."""
        return dict(self._slot_of)

    def positions_m(self) -> FloatArray:
        """Centre (antenna) positions (N, 2) (m); a freed slot holds its last vehicle's."""
        return self._table[:, :2].copy()

    def states(self) -> VehicleStates:
        """All slots' states (do not modify)."""
        if self._states is None:
            t = self._table
            n = t.shape[0]
            self._states = VehicleStates(
                t[:, 0].copy(),
                t[:, 1].copy(),
                t[:, 2].copy(),
                t[:, 3].copy(),
                t[:, 4].copy(),
                t[:, 5].copy(),
                np.zeros(n),
                np.zeros(n, dtype=np.bool_),
            )
        return self._states

    def state_of(self, index: int) -> VehicleState:
        """One slot's state."""
        return self.states().state_of(index)

    def _close_quietly(self) -> None:
        try:
            self._sumo.close()
        except Exception:  # nothing open, or SUMO already gone
            pass
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def close(self) -> None:
        """End the SUMO simulation (frees libsumo for the next world in this process)."""
        self._close_quietly()
