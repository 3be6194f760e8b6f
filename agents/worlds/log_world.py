"""Replay of recorded vehicle logs (CSV logs, ONE traces): vehicles that come and go.

Station ``i`` is ``logs[i]``'s vehicle. It exists (``active()[i]``) from its first to its last
row, both included (within 1 ns). At the world's clock every channel is interpolated
**linearly in time** between the two rows that bracket it (the heading on its unwrapped series,
re-wrapped into (−π, π]); the ``abnormal`` label is held from the row at or before the clock.
A clock within 1 ns of a row takes that row's values exactly (no interpolation arithmetic), so
a log recorded at the motion step replays bit for bit. Before its first row and after its last
a vehicle holds that row's state (it is inactive then: the kernel neither samples it nor lets
it send).

The clock starts at 0 and the log's ``time_s`` is simulation time (rows before 0 are allowed).
``arc_m`` of a replayed vehicle is the distance it has travelled along its recorded positions.
When the log has ``power_w``, :meth:`recorded_power_w` gives it to the sensors (which add their
noise); without it the sensors compute rotor power from speed and acceleration.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.vehicle import (
    FloatArray,
    VehicleConfigError,
    VehicleSpec,
    VehicleState,
    VehicleStates,
)
from agents.worlds.vehicle_log import VehicleLog, complete

SNAP_S = 1e-9
"""A clock this close to a row (s) reads that row exactly."""

# columns of the flat table
_X, _Y, _HEAD_UNWRAPPED, _SPEED, _ACCEL, _STEER, _ARC, _HEAD_RAW, _POWER = range(9)


class LogWorld:
    """A world replaying per-vehicle logs; a :class:`~cosim.engine.hooks.ChangingPopulation`.

    Parameters
    ----------
    logs : sequence of VehicleLog
        One per vehicle (station order), ``x_m`` and ``y_m`` at least.
    wheelbase_m : float
        Bicycle-model wheelbase for derived steering (m).
    smoothing_s : float
        Gaussian smoothing σ of positions for derived channels (s); 0 = none.
    specs : tuple of VehicleSpec, optional
        Physical parameters per vehicle (default :class:`VehicleSpec` defaults).
    """

    def __init__(
        self,
        logs: Sequence[VehicleLog],
        wheelbase_m: float = 2.5,
        smoothing_s: float = 0.0,
        specs: tuple[VehicleSpec, ...] | None = None,
    ) -> None:
        if not logs:
            raise VehicleConfigError([("logs", "expected at least one vehicle")])
        names = [log.name for log in logs]
        if len(set(names)) != len(names):
            raise VehicleConfigError([("logs", "vehicle names must be distinct")])
        done = [complete(log, wheelbase_m, smoothing_s) for log in logs]
        self.names = tuple(names)
        n = len(done)
        self.specs = specs if specs is not None else (VehicleSpec(),) * n
        if len(self.specs) != n:
            raise VehicleConfigError([("specs", f"expected {n} specs, got {len(self.specs)}")])
        self.has_power = all("power_w" in log.channels for log in done)
        blocks = []
        for log in done:
            ch = log.channels
            steps = np.hypot(np.diff(ch["x_m"]), np.diff(ch["y_m"]))
            arc = np.concatenate([[0.0], np.cumsum(steps)])
            power = ch["power_w"] if self.has_power else np.zeros(log.times_s.size)
            blocks.append(
                np.stack(
                    [
                        ch["x_m"],
                        ch["y_m"],
                        np.unwrap(ch["heading_rad"]),
                        ch["speed_mps"],
                        ch["accel_mps2"],
                        ch["steering_rad"],
                        arc,
                        ch["heading_rad"],
                        power,
                    ],
                    axis=1,
                )
            )
        sizes = np.array([log.times_s.size for log in done])
        self._end = np.cumsum(sizes)
        self._start = self._end - sizes
        self._times = np.concatenate([log.times_s for log in done])
        self._table = np.concatenate(blocks).astype(np.float64)
        self._labels = np.concatenate([log.abnormal for log in done]).astype(np.bool_)
        self._first = self._times[self._start]
        self._last = self._times[self._end - 1]
        self._cursor = self._start.copy()
        self.time_s = 0.0
        self._row: FloatArray = np.zeros((n, 9))
        self._labels_now = np.zeros(n, dtype=np.bool_)
        self._states: VehicleStates | None = None
        self._active = np.zeros(n, dtype=np.bool_)
        self._evaluate()

    @property
    def first_s(self) -> FloatArray:
        """Each vehicle's first row time (s), shape (N,)."""
        return self._first.copy()

    @property
    def last_s(self) -> FloatArray:
        """Each vehicle's last row time (s), shape (N,)."""
        return self._last.copy()

    def step(self, dt_s: float) -> None:
        """Advance the clock by ``dt_s`` (s) and evaluate every vehicle there."""
        if not dt_s > 0.0:
            raise VehicleConfigError([("dt_s", f"expected > 0, got {dt_s}")])
        self.time_s += dt_s
        self._evaluate()

    def _evaluate(self) -> None:
        t = self.time_s
        times = self._times
        last_row = self._end - 1
        cursor = self._cursor
        while True:  # the clock only moves forward: usually one pass
            nxt = np.minimum(cursor + 1, last_row)
            move = (nxt > cursor) & (times[nxt] <= t + SNAP_S)
            if not move.any():
                break
            cursor = np.where(move, nxt, cursor)
        self._cursor = cursor
        i = cursor
        j = np.minimum(i + 1, last_row)
        ti, tj = times[i], times[j]
        span = np.where(j > i, tj - ti, 1.0)
        w = np.clip((t - ti) / span, 0.0, 1.0)
        w[(j == i) | (np.abs(t - ti) <= SNAP_S)] = 0.0
        table = self._table
        row = table[i] + w[:, None] * (table[j] - table[i])
        exact = w == 0.0
        head = row[:, _HEAD_UNWRAPPED]
        wrapped = head - 2 * np.pi * np.ceil((head - np.pi) / (2 * np.pi))
        row[:, _HEAD_RAW] = np.where(exact, table[i, _HEAD_RAW], wrapped)
        self._row = row
        self._labels_now = self._labels[i]
        self._active = (t >= self._first - SNAP_S) & (t <= self._last + SNAP_S)
        self._states = None

    def active(self) -> np.ndarray:
        """Which vehicles exist now (between their first and last rows), shape (N,)."""
        return self._active.copy()

    def positions_m(self) -> FloatArray:
        """Positions (N, 2) (m), a fresh array."""
        return self._row[:, :2].copy()

    def states(self) -> VehicleStates:
        """All vehicles' states at ``time_s`` (do not modify)."""
        if self._states is None:
            r = self._row
            self._states = VehicleStates(
                r[:, _X].copy(),
                r[:, _Y].copy(),
                r[:, _HEAD_RAW].copy(),
                r[:, _SPEED].copy(),
                r[:, _ACCEL].copy(),
                r[:, _STEER].copy(),
                r[:, _ARC].copy(),
                self._labels_now.copy(),
            )
        return self._states

    def state_of(self, index: int) -> VehicleState:
        """One vehicle's state."""
        return self.states().state_of(index)

    def recorded_power_w(self, index: int) -> float | None:
        """The logged rotor power of vehicle ``index`` now (W), or None when not logged."""
        if not self.has_power:
            return None
        return float(self._row[index, _POWER])
