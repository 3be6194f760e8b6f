"""Read a recorded vehicle log: a CSV file with one row per vehicle and time.

Columns (header row required, any order): ``time_s, vehicle, x_m, y_m`` required;
``heading_rad, speed_mps, accel_mps2, steering_rad, power_w, abnormal`` optional. Any other
column is an error (a misspelt optional column would otherwise be derived silently).

- **Vehicle ids are text**: the field as the CSV module returns it, surrounding whitespace
  removed. ``1`` and ``"1"`` (quoted) are the same vehicle ``"1"``; ``01`` is another one.
- Rows of different vehicles may interleave; each vehicle's times must increase strictly in
  file order (a repeated time is a duplicate (vehicle, time) row). Sampling may be irregular.
- ``abnormal`` is ``0/1`` or ``true/false`` (any case).
- Stations are numbered in the order of the vehicles' first rows.

Every problem is reported (up to :data:`MAX_PROBLEMS`) as ``file: row r, column c: …``, rows
counted from 1 with the header as row 1.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from agents.worlds.vehicle_log import OPTIONAL, REQUIRED, LogFormatError, VehicleLog

MAX_PROBLEMS = 20
TRUE_WORDS = {"1": True, "true": True, "0": False, "false": False}


def read_trace_csv(path: Path) -> tuple[VehicleLog, ...]:
    """The vehicles of a CSV log, in the order of their first rows.

    Raises
    ------
    LogFormatError
        The file is missing or unreadable, or any row is malformed (all problems listed).
    """
    problems: list[tuple[str, str]] = []

    def problem(row: int, column: str, message: str) -> None:
        if len(problems) < MAX_PROBLEMS:
            problems.append((column, f"{path}: row {row}, column {column}: {message}"))

    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except FileNotFoundError:
        raise LogFormatError([("path", f"{path}: file not found")]) from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise LogFormatError([("path", f"{path}: cannot read the file ({exc})")]) from None
    if not rows:
        raise LogFormatError([("path", f"{path}: row 1: empty file, expected a header row")])
    header = [h.strip() for h in rows[0]]
    for name in REQUIRED:
        if name not in header:
            problem(1, name, "missing required column")
    for name in header:
        if name not in REQUIRED and name not in OPTIONAL:
            problem(1, name, f"unknown column (expected {', '.join(REQUIRED + OPTIONAL)})")
    if len(set(header)) != len(header):
        problem(1, "header", "a column appears twice")
    if problems:
        raise LogFormatError(problems)
    col = {name: header.index(name) for name in header}
    floats = [n for n in header if n not in ("vehicle", "abnormal")]
    series: dict[str, dict[str, list[float]]] = {}
    labels: dict[str, list[bool]] = {}
    last_row: dict[str, int] = {}
    for row_no, row in enumerate(rows[1:], start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            problem(row_no, "row", f"expected {len(header)} fields, got {len(row)}")
            continue
        vehicle = row[col["vehicle"]].strip()
        if not vehicle:
            problem(row_no, "vehicle", "empty vehicle id")
            continue
        values: dict[str, float] = {}
        ok = True
        for name in floats:
            text = row[col[name]].strip()
            try:
                value = float(text)
            except ValueError:
                value = math.nan
                if not text:
                    problem(row_no, name, "empty, expected a number")
                    ok = False
                    continue
            if not math.isfinite(value):
                problem(row_no, name, f"expected a finite number, got {text!r}")
                ok = False
            values[name] = value
        label = False
        if "abnormal" in col:
            text = row[col["abnormal"]].strip().lower()
            if text not in TRUE_WORDS:
                problem(row_no, "abnormal", f"expected 0, 1, true or false, got {text!r}")
                ok = False
            else:
                label = TRUE_WORDS[text]
        if not ok:
            continue
        own = series.setdefault(vehicle, {n: [] for n in floats})
        times = own["time_s"]
        if times and values["time_s"] <= times[-1]:
            if values["time_s"] == times[-1]:
                problem(row_no, "time_s", f"duplicate (vehicle, time) ({vehicle!r}, {times[-1]})")
            else:
                problem(
                    row_no,
                    "time_s",
                    f"time goes back for vehicle {vehicle!r}: {values['time_s']} after "
                    f"{times[-1]} (row {last_row[vehicle]})",
                )
            continue
        for name in floats:
            own[name].append(values[name])
        labels.setdefault(vehicle, []).append(label)
        last_row[vehicle] = row_no
    if not series and not problems:
        problem(2, "row", "no data rows")
    if problems:
        raise LogFormatError(problems)
    logs = []
    for vehicle, own in series.items():
        arrays = {n: np.asarray(v, dtype=np.float64) for n, v in own.items()}
        row_times = arrays.pop("time_s")
        logs.append(
            VehicleLog(vehicle, row_times, arrays, np.asarray(labels[vehicle], dtype=np.bool_))
        )
    return tuple(logs)


def write_trace_csv(
    path: Path,
    times_s: np.ndarray,
    vehicles: list[str],
    columns: dict[str, np.ndarray],
    abnormal: np.ndarray | None = None,
) -> None:
    """Write rows (one per element of ``times_s``) in the format :func:`read_trace_csv` reads.

    Floats are written with ``repr`` (shortest text that reads back to the same double).
    """
    names = ["time_s", "vehicle", *columns]
    if abnormal is not None:
        names.append("abnormal")
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        lists = [np.asarray(c, dtype=np.float64).tolist() for c in columns.values()]
        flags = np.asarray(abnormal).tolist() if abnormal is not None else None
        for k, t in enumerate(np.asarray(times_s, dtype=np.float64).tolist()):
            out = [repr(t), vehicles[k], *(repr(c[k]) for c in lists)]
            if flags is not None:
                out.append("1" if flags[k] else "0")
            writer.writerow(out)
