"""``cosim export``: a finished run's true motion in other tools' formats.

A run records every vehicle's true state at every motion step in ``motion.csv`` when its
scenario sets ``mobility.record_motion = true``; the exporters read that file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.worlds import LogFormatError
from agents.worlds.one_movement import format_one_movement
from agents.worlds.trace_csv import read_trace_csv
from cosim.errors import CosimError
from cosim.outputs.atomic import atomic_write_text
from cosim.outputs.motion_log import MOTION_FILE

FORMATS = ("one-movement",)
ONE_MOVEMENT_FILE = "movement_one.txt"


class ExportError(CosimError):
    """The run directory cannot be exported (no motion log, unreadable, ...)."""


def export_one_movement(run_dir: Path, out: Path | None = None) -> Path:
    """Write ``run_dir``'s true positions at every motion step as a ONE ExternalMovement file.

    Rows are sorted by time, then by station; values are written at full precision and the
    header holds the true ``minTime maxTime minX maxX minY maxY``, so ONE (and cosim's
    ``kind = "one"`` with ``normalize = true``) sees positions relative to ``(minX, minY)``
    and times relative to ``minTime``. Returns the file written (default
    ``RUN_DIR/movement_one.txt``).
    """
    motion = run_dir / MOTION_FILE
    if not motion.is_file():
        raise ExportError(
            f"{motion}: not found (run the scenario with mobility.record_motion = true)"
        )
    try:
        logs = read_trace_csv(motion)
    except LogFormatError as exc:
        raise ExportError("; ".join(msg for _, msg in exc.problems)) from None
    times = np.concatenate([log.times_s for log in logs])
    x = np.concatenate([log.channels["x_m"] for log in logs])
    y = np.concatenate([log.channels["y_m"] for log in logs])
    ids = [log.name for log in logs for _ in range(log.times_s.size)]
    try:
        text = format_one_movement(times, ids, x, y)
    except LogFormatError as exc:
        raise ExportError(f"{motion}: {exc.problems[0][1]}") from None
    target = out if out is not None else run_dir / ONE_MOVEMENT_FILE
    try:
        atomic_write_text(target, text)
    except OSError as exc:
        raise ExportError(f"{target}: cannot write ({exc.strerror})") from None
    return target
