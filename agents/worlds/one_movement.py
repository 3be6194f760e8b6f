"""ONE's ``ExternalMovement`` trace format, read and written.

The format (``src/input/ExternalMovementReader.java`` in akeranen/the-one): a header line of at
least six whitespace-separated numbers ``minTime maxTime minX maxX minY maxY`` (more, such as
``minZ maxZ``, are ignored), then lines ``time id x y`` (tokens after ``y`` ignored). Blank
lines and lines starting with ``#`` are skipped. With normalisation on (ONE's default), time,
x and y are taken relative to ``minTime``, ``minX`` and ``minY``.

cosim is more lenient than ONE, and says where:

- a comment or blank line right after the header is skipped (ONE reads that line as data);
- a ``#`` after leading whitespace also starts a comment (ONE checks the raw line start);
- sampling intervals need not be uniform, and lines need not be sorted by time across
  vehicles: only each vehicle's own times must increase strictly (ONE requires one interval
  for the file and a global time order);
- ``normalize = False`` keeps absolute values (ONE's ``setNormalize(false)``).

Between its rows a vehicle moves linearly (as ONE's ExternalMovement does); it exists from its
first to its last row.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from agents.worlds.vehicle_log import LogFormatError, VehicleLog

MAX_PROBLEMS = 20


def read_one_movement(path: Path, normalize: bool = True) -> tuple[VehicleLog, ...]:
    """The vehicles of an ExternalMovement file, in the order of their first lines.

    Raises
    ------
    LogFormatError
        Missing file, bad header, malformed line or a vehicle's time not increasing; problems
        name the file, the line (from 1) and the field.
    """
    problems: list[tuple[str, str]] = []

    def problem(line: int, column: str, message: str) -> None:
        if len(problems) < MAX_PROBLEMS:
            problems.append((column, f"{path}: row {line}, column {column}: {message}"))

    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise LogFormatError([("path", f"{path}: file not found")]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise LogFormatError([("path", f"{path}: cannot read the file ({exc})")]) from None
    header = lines[0].split() if lines else []
    try:
        offsets = [float(tok) for tok in header[:6]]
    except ValueError:
        offsets = []
    if len(offsets) < 6 or not all(math.isfinite(v) for v in offsets):
        problem(1, "header", "expected at least 6 numbers: minTime maxTime minX maxX minY maxY")
        raise LogFormatError(problems)
    min_t, _, min_x, _, min_y, _ = offsets if normalize else (0.0,) * 6
    series: dict[str, list[tuple[float, float, float]]] = {}
    names = ("time", "id", "x", "y")
    for line_no, line in enumerate(lines[1:], start=2):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        tokens = stripped.split()
        if len(tokens) < 4:
            problem(line_no, names[len(tokens)], "missing: expected 'time id x y'")
            continue
        values: list[float] = []
        for k in (0, 2, 3):
            try:
                value = float(tokens[k])
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                problem(line_no, names[k], f"expected a finite number, got {tokens[k]!r}")
            values.append(value)
        if not all(math.isfinite(v) for v in values):
            continue
        t, x, y = values[0] - min_t, values[1] - min_x, values[2] - min_y
        own = series.setdefault(tokens[1], [])
        if own and t <= own[-1][0]:
            what = "duplicate (id, time)" if t == own[-1][0] else "time goes back"
            problem(line_no, "time", f"{what} for node {tokens[1]!r}")
            continue
        own.append((t, x, y))
    if not series and not problems:
        problem(2, "time", "no movement lines")
    if problems:
        raise LogFormatError(problems)
    logs = []
    for name, rows in series.items():
        table = np.asarray(rows, dtype=np.float64)
        logs.append(
            VehicleLog(
                name,
                table[:, 0].copy(),
                {"x_m": table[:, 1].copy(), "y_m": table[:, 2].copy()},
                np.zeros(len(rows), dtype=np.bool_),
            )
        )
    return tuple(logs)


def format_one_movement(
    times_s: np.ndarray, ids: list[str], x_m: np.ndarray, y_m: np.ndarray
) -> str:
    """ExternalMovement text of rows sorted by time (then input order), full precision.

    The header holds the true extremes (``minTime maxTime minX maxX minY maxY``); values are
    written with ``repr`` so that reading with ``normalize=False`` returns them exactly, and
    with normalisation returns them minus ``(minTime, minX, minY)``.
    """
    t = np.asarray(times_s, dtype=np.float64)
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    bad = [name for name in ids if not name or any(c.isspace() for c in name)]
    if bad:
        raise LogFormatError([("vehicle", f"ONE ids cannot be empty or hold spaces: {bad[:3]}")])
    order = np.argsort(t, kind="stable")
    header = " ".join(
        repr(float(v)) for v in (t.min(), t.max(), x.min(), x.max(), y.min(), y.max())
    )
    lines = [header]
    tl, xl, yl = t.tolist(), x.tolist(), y.tolist()
    for k in order.tolist():
        lines.append(f"{tl[k]!r} {ids[k]} {xl[k]!r} {yl[k]!r}")
    return "\n".join(lines) + "\n"
