"""Append-as-it-happens records of a run: sensor samples, and how a run chooses its record sinks."""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import DTypeLike, NDArray

from agents.vehicle import VehicleState, VehicleStates

OBSERVATION_COLUMNS = ("obs_x_m", "obs_y_m", "obs_steering_rad", "obs_power_w")
STATE_COLUMNS = VehicleStates.KINEMATIC_FIELDS
"""The true state columns of ``samples.csv`` (one home: :class:`agents.vehicle.VehicleStates`)."""

SAMPLE_COLUMNS: dict[str, DTypeLike] = {
    "time_s": np.float64,
    "vehicle": np.int64,
    "k": np.int64,
    **dict.fromkeys(STATE_COLUMNS, np.float64),
    "abnormal": np.bool_,
    **dict.fromkeys(OBSERVATION_COLUMNS, np.float64),
}
"""Columns of the sample log and their types; files add the vehicle's ``name`` after ``vehicle``."""
SAMPLE_FILE_COLUMNS: dict[str, DTypeLike] = {}
for _name, _dtype in SAMPLE_COLUMNS.items():
    SAMPLE_FILE_COLUMNS[_name] = _dtype
    if _name == "vehicle":
        SAMPLE_FILE_COLUMNS["name"] = object
_ROW = np.dtype(list(SAMPLE_COLUMNS.items()))
SPILL_ROWS = 16_384
"""Samples buffered before they are appended to the per-vehicle spill files."""
BLOCK_ROWS = 65_536
"""Rows per block handed to the writer when the log is finished."""

if TYPE_CHECKING:
    from cosim.outputs.frame_log import FrameLog
    from cosim.outputs.table_io import TableWriter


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
    """Per-vehicle state and sensor trace at the sampling instants, sorted by (vehicle, time).

    In memory (no ``writer``), rows are kept as Python tuples while the run goes (cheap
    appends) and stacked once. Streamed, every :data:`SPILL_ROWS` samples are appended, as
    fixed-width binary records, to one spill file per vehicle; :meth:`finish` copies the spill
    files in vehicle order to ``writer`` a block at a time and removes them, so memory holds at
    most one block however long the run.

    Parameters
    ----------
    n_vehicles : int
        Number of vehicles (station slots).
    writer : TableWriter, optional
        Where the finished log goes (columns :data:`SAMPLE_FILE_COLUMNS`).
    spill_dir : Path, optional
        Directory of the spill files (required with ``writer``; removed by :meth:`finish`).
    names : sequence of str, optional
        Vehicle names by index, for the ``name`` column of the file.
    """

    def __init__(
        self,
        n_vehicles: int,
        *,
        writer: TableWriter | None = None,
        spill_dir: Path | None = None,
        names: Sequence[str] = (),
    ) -> None:
        if writer is not None and spill_dir is None:
            raise ValueError("a streamed sample log needs a spill directory")
        self.n_vehicles = n_vehicles
        self._rows: list[tuple[Any, ...]] = []
        self._writer = writer
        self._spill_dir = spill_dir
        self._names = np.asarray(list(names) or [str(i) for i in range(n_vehicles)], dtype=object)
        self._counts = np.zeros(n_vehicles, dtype=np.int64)
        self._finished = False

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
        if self._writer is not None and len(self._rows) >= SPILL_ROWS:
            self._spill()

    def __len__(self) -> int:
        return int(self._counts.sum()) + len(self._rows)

    def counts(self) -> NDArray[np.int64]:
        """Samples recorded per vehicle so far, shape (n_vehicles,)."""
        pending = np.zeros(self.n_vehicles, dtype=np.int64)
        if self._rows:
            vehicles = np.fromiter((r[1] for r in self._rows), dtype=np.int64)
            pending = np.bincount(vehicles, minlength=self.n_vehicles)
        return self._counts + pending

    def _spill_path(self, vehicle: int) -> Path:
        if self._spill_dir is None:
            raise RuntimeError("the sample log has no spill files (in memory, or discarded)")
        return self._spill_dir / f"{vehicle}.bin"

    def _spill(self) -> None:
        if not self._rows:
            return
        if self._finished:
            raise RuntimeError("the sample log is finished")
        self._spill_path(0).parent.mkdir(parents=True, exist_ok=True)
        records = np.array(self._rows, dtype=_ROW)
        self._rows = []
        vehicle = records["vehicle"]
        self._counts += np.bincount(vehicle, minlength=self.n_vehicles)
        records = records[np.argsort(vehicle, kind="stable")]
        starts = np.searchsorted(records["vehicle"], np.arange(self.n_vehicles + 1))
        for v in np.flatnonzero(np.diff(starts)).tolist():
            with self._spill_path(v).open("ab") as handle:
                handle.write(records[starts[v] : starts[v + 1]].tobytes())

    def _spilled(self, vehicle: int) -> NDArray[Any]:
        path = self._spill_path(vehicle)
        if not path.exists() or path.stat().st_size == 0:
            return np.empty(0, dtype=_ROW)
        return np.memmap(path, dtype=_ROW, mode="r")

    def finish(self) -> None:
        """Write a streamed log to its writer, a block at a time (the spill files stay, for
        exact reading back, until :meth:`discard`)."""
        if self._writer is None or self._finished:
            return
        self._spill()
        kept = self._writer.path is not None  # a "none" log writes nothing
        for v in range(self.n_vehicles if kept else 0):
            records = self._spilled(v)
            for start in range(0, records.shape[0], BLOCK_ROWS):
                self._writer.write(self._file_block(records[start : start + BLOCK_ROWS]))
            del records
        self._writer.close()
        self._finished = True

    def discard(self) -> None:
        """Remove the spill files (after :meth:`finish`; the log is then read from its file)."""
        self.finish()
        if self._spill_dir is not None:
            shutil.rmtree(self._spill_dir, ignore_errors=True)
            self._spill_dir = None

    def _file_block(self, records: NDArray[Any]) -> dict[str, NDArray[Any]]:
        block: dict[str, NDArray[Any]] = {}
        for name in SAMPLE_FILE_COLUMNS:
            if name == "name":
                block[name] = self._names[records["vehicle"]]
            else:
                block[name] = np.array(records[name])
        return block

    def columns(self) -> dict[str, NDArray[Any]]:
        """The trace as columns, sorted by (vehicle, time) (the whole log in memory)."""
        if self._writer is not None:
            return self._streamed_columns()
        names = tuple(SAMPLE_COLUMNS)
        if not self._rows:
            return {name: np.empty(0) for name in names}
        table = list(zip(*self._rows, strict=True))
        out = {
            name: np.asarray(values, dtype=SAMPLE_COLUMNS[name])
            for name, values in zip(names, table, strict=True)
        }
        order = np.lexsort((out["time_s"], out["vehicle"]))
        return {name: col[order] for name, col in out.items()}

    def _streamed_columns(self) -> dict[str, NDArray[Any]]:
        if self._spill_dir is None:
            from cosim.outputs.table_read import read_table

            if self._writer is None or self._writer.path is None:
                raise RuntimeError("this log was not kept (outputs.samples = 'none')")
            table = read_table(self._writer.path, SAMPLE_FILE_COLUMNS)
            return {name: table[name] for name in SAMPLE_COLUMNS}
        if not self._finished:
            self._spill()
        records = np.concatenate([self._spilled(v) for v in range(self.n_vehicles)])
        return {name: np.array(records[name]) for name in SAMPLE_COLUMNS}

    def observations(
        self, vehicle: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """One vehicle's (times (T,), observations (T, 4), labels (T,)) in time order."""
        cols = self.columns()
        rows = cols["vehicle"] == vehicle
        obs = np.stack([cols[c][rows] for c in OBSERVATION_COLUMNS], axis=1)
        return cols["time_s"][rows], obs, cols["abnormal"][rows]


class RecordSinks(Protocol):
    """Where a simulation's records go: the run's outputs stream them to files.

    :class:`~cosim.engine.kernel.Simulation` calls both methods once, in its constructor; by
    default (no sinks) both logs are kept in memory.
    """

    def frame_log(self, wants_out_of_range: bool) -> FrameLog:
        """The run's frame log (the first frame subscriber)."""
        ...

    def sample_log(self) -> SampleRecorder:
        """The run's sample log."""
        ...
