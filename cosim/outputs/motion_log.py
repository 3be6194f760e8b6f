"""Recorders a run attaches at construction: true motion-step states and the population history.

:class:`MotionRecorder` keeps every present vehicle's true state (from the world, no sensor
noise) at time 0 and after every motion step and writes ``motion.csv`` in the recorded-log
format of :mod:`agents.worlds.trace_csv` (all sensor columns, full precision), so the file
replays as ``mobility.kind = "trace"`` and ``cosim export`` turns it into other formats.
``power_w`` is the rotor power the sensors would compute (or the log's, on a replay).

:class:`PopulationHistory` remembers how many vehicles existed when, for the broadcast
semantics of :mod:`cosim.outputs.one_report`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from agents.sensing import RecordedPower, rotor_power_w
from agents.worlds.trace_csv import write_trace_csv

if TYPE_CHECKING:
    from cosim.engine.kernel import Simulation

MOTION_FILE = "motion.csv"
MOTION_COLUMNS = (
    "x_m",
    "y_m",
    "heading_rad",
    "speed_mps",
    "accel_mps2",
    "steering_rad",
    "power_w",
)


class MotionRecorder:
    """Every active vehicle's true state at every motion step of ``sim`` (and at t = 0)."""

    def __init__(self, sim: Simulation) -> None:
        self._sim = sim
        self._mode = sim.scenario.sensing.power_mode
        self._times: list[float] = []
        self._rows: list[NDArray[np.float64]] = []
        self._labels: list[NDArray[np.bool_]] = []
        self._active: list[NDArray[np.bool_]] = []
        self._names: list[tuple[str, ...]] = []  # a slot's vehicle may change (SUMO)
        self._record(sim.env.now)
        sim.subscribe_ticks(self._record)

    def _power_w(
        self, speed: NDArray[np.float64], accel: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        world = self._sim.world
        n = speed.size
        if isinstance(world, RecordedPower) and world.recorded_power_w(0) is not None:
            return np.array([world.recorded_power_w(i) for i in range(n)], dtype=np.float64)
        # the scalar formula the sensors use, so the values are the same bits
        return np.array(
            [
                rotor_power_w(float(v), float(a), spec, self._mode)
                for v, a, spec in zip(speed.tolist(), accel.tolist(), world.specs, strict=True)
            ],
            dtype=np.float64,
        )

    def _record(self, now_s: float) -> None:
        s = self._sim.world.states()
        power = self._power_w(np.asarray(s.speed_mps), np.asarray(s.accel_mps2))
        self._times.append(now_s)
        self._rows.append(
            np.stack(
                [s.x_m, s.y_m, s.heading_rad, s.speed_mps, s.accel_mps2, s.steering_rad, power]
            )
        )
        self._labels.append(np.array(s.abnormal, dtype=np.bool_))
        self._active.append(self._sim.active.copy())
        self._names.append(tuple(self._sim.world.names))

    def write(self, path: Path) -> None:
        """Write ``motion.csv`` (rows by time, then station order; present vehicles only).

        The ``vehicle`` column is the id the slot held at that instant.
        """
        if not self._times:
            return
        table = np.stack(self._rows)  # (T, 7, N)
        active = np.stack(self._active)  # (T, N)
        t_idx, v_idx = np.nonzero(active)
        times = np.asarray(self._times)[t_idx]
        columns = {name: table[t_idx, k, v_idx] for k, name in enumerate(MOTION_COLUMNS)}
        labels = np.stack(self._labels)[t_idx, v_idx]
        vehicles = [self._names[t][i] for t, i in zip(t_idx.tolist(), v_idx.tolist(), strict=True)]
        write_trace_csv(path, times, vehicles, columns, labels)


class PopulationHistory:
    """How many vehicles exist over time: ``count_at(t)`` for any time of the run."""

    def __init__(self, sim: Simulation) -> None:
        self._times = [sim.env.now]
        self._counts = [int(np.count_nonzero(sim.active))]
        self._masks = [sim.active.copy()]
        sim.subscribe_population(self._changed)

    def _changed(
        self,
        active: NDArray[np.bool_],
        entered: tuple[int, ...],
        left: tuple[int, ...],
        now_s: float,
    ) -> None:
        self._times.append(now_s)
        self._counts.append(int(np.count_nonzero(active)))
        self._masks.append(active.copy())

    def _at(self, times_s: NDArray[np.float64]) -> NDArray[np.intp]:
        k = np.searchsorted(np.asarray(self._times), np.asarray(times_s), side="right") - 1
        return np.maximum(k, 0)

    def present(
        self, times_s: NDArray[np.float64], stations: NDArray[np.int_]
    ) -> NDArray[np.bool_]:
        """Whether ``stations[k]`` existed at ``times_s[k]`` (shapes (R,))."""
        masks = np.stack(self._masks)
        return masks[self._at(times_s), np.asarray(stations, dtype=np.intp)]

    def count_at(self, times_s: NDArray[np.float64]) -> NDArray[np.int64]:
        """Vehicles present at each of ``times_s`` (the latest change at or before it)."""
        return np.asarray(self._counts, dtype=np.int64)[self._at(times_s)]
