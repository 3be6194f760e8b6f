"""The streamed outputs of one run: its logs, written into the staging directory as the run goes,
and the aggregates computed on the way.

A :class:`RunOutputs` is the :class:`~cosim.engine.records.RecordSinks` of the run's
:class:`~cosim.engine.kernel.Simulation` and gives it one more frame subscriber, the
:class:`~cosim.outputs.aggregates.RunAggregates`. What it writes:

=========================================  ================================================
``frames.csv`` / ``frames.parquet``        one row per (frame, candidate receiver)
``transmissions.csv`` / ``.parquet``       one row per frame on the air or dropped
``samples.csv`` / ``samples.parquet``      one row per sensor sample, by (vehicle, time)
=========================================  ================================================

The format of each follows ``[outputs]`` (:class:`~cosim.config.outputs_section.OutputsSection`:
CSV for small runs, Parquet above ``large_run_vehicles``, or as set).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from agents.worlds.base import World
from cosim.config.scenario import Scenario
from cosim.engine.records import SAMPLE_FILE_COLUMNS, SampleRecorder
from cosim.outputs.aggregates import RunAggregates
from cosim.outputs.frame_log import FRAME_FILE_COLUMNS, RECEPTION_FILE_COLUMNS, FrameLog
from cosim.outputs.table_io import TableWriter, TeeWriter, open_writer
from cosim.outputs.table_read import find_table, read_table

SPILL_DIR = ".spill"
"""Inside the staging directory: the per-vehicle sample files and the exact binary copies of CSV
logs (CSV text rounds floats), read back for the figures and removed before publishing."""


class RunOutputs:
    """Record sinks and aggregates of one run, streaming into ``directory``.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario (its ``[outputs]`` table).
    world : World
        The run's world (its vehicle names size the logs; the simulation is built on it).
    directory : Path
        The run's staging directory.
    """

    def __init__(self, scenario: Scenario, world: World, directory: Path) -> None:
        settings = scenario.outputs
        self.world = world
        self.names = tuple(world.names)
        self.directory = directory
        n = len(self.names)
        self.large = settings.is_large(n)
        self.frames_format = settings.format_of("frames", n)
        self.samples_format = settings.format_of("samples", n)
        self.aggregates = RunAggregates(
            settings.distance_bin_m, exact_delays=not self.large, delay_bin_s=settings.delay_bin_s
        )
        self.frame_subscribers = (self.aggregates,)
        self._log: FrameLog | None = None
        self._receptions: TableWriter | None = None
        self._transmissions: TableWriter | None = None
        self._samples: SampleRecorder | None = None

    def frame_log(self, wants_out_of_range: bool) -> FrameLog:
        """The frame log, streaming ``frames`` and ``transmissions`` into the directory."""
        fmt, spill = self.frames_format, self.directory / SPILL_DIR
        self._receptions = open_writer(
            self.directory, "frames", fmt, RECEPTION_FILE_COLUMNS, spill / "frames.raw"
        )
        self._transmissions = open_writer(
            self.directory, "transmissions", fmt, FRAME_FILE_COLUMNS, spill / "transmissions.raw"
        )
        self._log = FrameLog(
            wants_out_of_range, receptions=self._receptions, transmissions=self._transmissions
        )
        return self._log

    def sample_log(self) -> SampleRecorder:
        """The sample log, spilling per vehicle and written as ``samples`` when finished."""
        self._samples = SampleRecorder(
            len(self.names),
            writer=open_writer(self.directory, "samples", self.samples_format, SAMPLE_FILE_COLUMNS),
            spill_dir=self.directory / SPILL_DIR / "samples",
            names=self.names,
        )
        return self._samples

    def finish(self) -> None:
        """Complete every log file and the aggregates (idempotent)."""
        if self._log is not None:
            self._log.finish()
        if self._samples is not None:
            self._samples.finish()
        self.aggregates.finish()

    def discard_spill(self) -> None:
        """Finish, then remove the spill directory (the logs are read from their files after)."""
        self.finish()
        for writer in (self._receptions, self._transmissions):
            if isinstance(writer, TeeWriter):
                writer.copy.discard()
        if self._samples is not None:
            self._samples.discard()
        shutil.rmtree(self.directory / SPILL_DIR, ignore_errors=True)


LOG_COLUMNS = {
    "frames": RECEPTION_FILE_COLUMNS,
    "transmissions": FRAME_FILE_COLUMNS,
    "samples": SAMPLE_FILE_COLUMNS,
}
"""The logs of a run directory and their file columns."""


def read_run_log(run_dir: Path, log: str) -> dict[str, NDArray[Any]]:
    """The log ``frames``, ``transmissions`` or ``samples`` of a finished run, CSV or Parquet.

    Raises
    ------
    FileNotFoundError
        The run has no such log (``outputs.* = "none"``, or not a run directory).
    """
    if log not in LOG_COLUMNS:
        raise ValueError(f"unknown log {log!r}: expected one of {', '.join(LOG_COLUMNS)}")
    path = find_table(run_dir, log)
    if path is None:
        raise FileNotFoundError(f"{run_dir} has no {log}.csv or {log}.parquet")
    return read_table(path, LOG_COLUMNS[log])
