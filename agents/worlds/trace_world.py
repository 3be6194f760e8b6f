"""Replay of a recorded trace by interpolation: network benchmarks without the cost of motion."""

from __future__ import annotations

import bisect
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.vehicle import (
    FloatArray,
    VehicleConfigError,
    VehicleSpec,
    VehicleState,
    VehicleStates,
)
from agents.worlds.base import World

logger = logging.getLogger(__name__)

_SNAP_S = 1e-9


@dataclass(frozen=True, slots=True)
class Trace:
    """Recorded states of N vehicles at T instants.

    Attributes
    ----------
    names : tuple of str
        Vehicle names (N).
    times_s : ndarray of float, shape (T,)
        Strictly increasing record times (s).
    x_m, y_m, heading_rad, speed_mps, accel_mps2, steering_rad, arc_m : ndarray, shape (T, N)
        As in :class:`~agents.vehicle.VehicleStates`.
    abnormal : ndarray of bool, shape (T, N)
    """

    names: tuple[str, ...]
    times_s: FloatArray
    x_m: FloatArray
    y_m: FloatArray
    heading_rad: FloatArray
    speed_mps: FloatArray
    accel_mps2: FloatArray
    steering_rad: FloatArray
    arc_m: FloatArray
    abnormal: np.ndarray

    def __post_init__(self) -> None:
        problems: list[tuple[str, str]] = []
        t = np.asarray(self.times_s)
        if t.ndim != 1 or t.size < 1:
            problems.append(("times_s", f"expected shape (T,) with T >= 1, got {t.shape}"))
        elif t.size > 1 and not np.all(np.diff(t) > 0):
            problems.append(("times_s", "expected strictly increasing times"))
        shape = (t.size, len(self.names))
        for key in VehicleStates.FIELDS:
            if np.shape(getattr(self, key)) != shape:
                got = np.shape(getattr(self, key))
                problems.append((key, f"expected shape {shape}, got {got}"))
        if problems:
            raise VehicleConfigError(problems)

    def save(self, path: Path) -> None:
        """Write the trace to a ``.npz`` file."""
        arrays = {key: getattr(self, key) for key in VehicleStates.FIELDS}
        np.savez(path, names=np.array(self.names), times_s=self.times_s, **arrays)

    @staticmethod
    def load(path: Path) -> Trace:
        """Read a trace written by :meth:`save`."""
        with np.load(path) as data:
            fields = {key: data[key] for key in VehicleStates.FIELDS}
            return Trace(tuple(str(n) for n in data["names"]), data["times_s"], **fields)


def record_trace(world: World, dt_s: float, n_steps: int, record_every: int = 1) -> Trace:
    """Step ``world`` ``n_steps`` times by ``dt_s``, recording its states every ``record_every``.

    The initial state (before the first step) is recorded too.
    """
    times = [world.time_s]
    rows = [world.states()]
    for k in range(1, n_steps + 1):
        world.step(dt_s)
        if k % record_every == 0:
            times.append(world.time_s)
            rows.append(world.states())
    stacked = {key: np.stack([getattr(r, key) for r in rows]) for key in VehicleStates.FIELDS}
    return Trace(world.names, np.array(times), **stacked)


class TraceWorld:
    """A world that replays a :class:`Trace`.

    Continuous channels (x, y, speed, acceleration, steering) are interpolated linearly in time;
    the heading is interpolated on its unwrapped series and re-wrapped into (−π, π]; the arc
    position likewise when ``arc_period_m`` (the lap length) is given, else linearly; the
    abnormal label is held from the last record at or before the current time (times within
    1 ns of a record count as that record). Past the last
    record the last state is held (a warning is logged once).

    Parameters
    ----------
    trace : Trace
    specs : tuple of VehicleSpec or None
        Physical parameters per vehicle (default: :class:`VehicleSpec` defaults).
    arc_period_m : float or None
        Lap length for unwrapping ``arc_m`` (None: the trace is on an open road).
    """

    def __init__(
        self,
        trace: Trace,
        specs: tuple[VehicleSpec, ...] | None = None,
        arc_period_m: float | None = None,
    ) -> None:
        self.trace = trace
        self.names = trace.names
        n = len(trace.names)
        self.specs = specs if specs is not None else (VehicleSpec(),) * n
        if len(self.specs) != n:
            raise VehicleConfigError([("specs", f"expected {n} specs, got {len(self.specs)}")])
        self.time_s = float(trace.times_s[0])
        self._period = arc_period_m
        arc = (
            np.unwrap(trace.arc_m, period=arc_period_m, axis=0)
            if arc_period_m is not None
            else trace.arc_m
        )
        # (T, 7, N): x, y, unwrapped heading, speed, accel, steering, unwrapped arc
        self._table = np.stack(
            [
                trace.x_m,
                trace.y_m,
                np.unwrap(trace.heading_rad, axis=0),
                trace.speed_mps,
                trace.accel_mps2,
                trace.steering_rad,
                arc,
            ],
            axis=1,
        ).astype(np.float64)
        self._times = trace.times_s.tolist()
        self._abnormal = np.array(trace.abnormal, dtype=np.bool_)  # own copy: states share it
        self._abnormal.flags.writeable = False
        self._warned = False
        self._bracket: tuple[int, int, float, int] | None = None
        self._current: VehicleStates | None = None
        self._positions: FloatArray | None = None

    def step(self, dt_s: float) -> None:
        """Advance the replay clock by ``dt_s`` (s); states are interpolated when first read."""
        if not dt_s > 0.0:
            raise VehicleConfigError([("dt_s", f"expected > 0, got {dt_s}")])
        self.time_s += dt_s
        self._bracket = None
        self._current = None
        self._positions = None

    def _locate(self) -> tuple[int, int, float, int]:
        """Where the clock falls in the trace, found once per step.

        Returns
        -------
        i, j : int
            Records bracketing the clock (``i ≤ j``; equal at and past either end).
        w : float
            Weight of record ``j`` in the linear interpolation, in [0, 1].
        hold : int
            Record whose abnormal label holds (``j`` when the clock is within 1 ns of it).
        """
        if self._bracket is not None:
            return self._bracket
        time_s = self.time_s
        times = self._times
        last = len(times) - 1
        if time_s > times[-1] + _SNAP_S and not self._warned:
            logger.warning(
                "trace replay past its end (%.3f s > %.3f s): holding the last state",
                time_s,
                times[-1],
            )
            self._warned = True
        t = min(max(time_s, times[0]), times[-1])
        i = min(max(bisect.bisect_right(times, t) - 1, 0), last)
        j = min(i + 1, last)
        w = 0.0 if j == i else (t - times[i]) / (times[j] - times[i])
        # a clock that sums steps lands a few ulps off the record times: snap within 1 ns
        hold = j if times[j] - t <= _SNAP_S else i
        self._bracket = (i, j, w, hold)
        return self._bracket

    def positions_m(self) -> FloatArray:
        """Interpolated positions (N, 2) (m), a fresh array.

        When the states have not been read this step only x and y are interpolated, with the same
        element-wise operations as the states' row, so the values are the same either way.
        """
        if self._positions is None:
            i, j, w, _ = self._locate()
            table = self._table
            xy = table[i, :2] + w * (table[j, :2] - table[i, :2])
            self._positions = xy.T.copy()
        return self._positions.copy()

    def states(self) -> VehicleStates:
        """Interpolated states at ``time_s`` (do not modify); computed once per step."""
        if self._current is None:
            i, j, w, hold = self._locate()
            table = self._table
            row = table[i] + w * (table[j] - table[i])
            if self._positions is None:
                self._positions = row[:2].T.copy()
            heading = row[2] - 2 * np.pi * np.ceil((row[2] - np.pi) / (2 * np.pi))
            arc = np.mod(row[6], self._period) if self._period is not None else row[6]
            self._current = VehicleStates(
                row[0], row[1], heading, row[3], row[4], row[5], arc, self._abnormal[hold]
            )
        return self._current

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's interpolated state."""
        return self.states().state_of(index)
