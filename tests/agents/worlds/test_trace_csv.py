"""The CSV log reader: ids as text, interleaved irregular rows, and one line per bad cell."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.worlds.trace_csv import read_trace_csv, write_trace_csv
from agents.worlds.vehicle_log import LogFormatError


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "log.csv"
    path.write_text(text)
    return path


def problems(path: Path) -> list[str]:
    with pytest.raises(LogFormatError) as info:
        read_trace_csv(path)
    return [msg for _, msg in info.value.problems]


def test_ids_are_text_quoted_or_not_and_rows_interleave(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'time_s,vehicle,x_m,y_m\n0.0,1,0,0\n0.0,"01",5,5\n'
        '0.3," 1 ",1,0\n0.5,"1",2,0\n1.25,01,6,5\n',
    )
    logs = read_trace_csv(path)
    assert [log.name for log in logs] == ["1", "01"]
    np.testing.assert_array_equal(logs[0].times_s, [0.0, 0.3, 0.5])
    np.testing.assert_array_equal(logs[0].channels["x_m"], [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(logs[1].times_s, [0.0, 1.25])
    assert not logs[0].abnormal.any()
    assert set(logs[0].channels) == {"x_m", "y_m"}


def test_optional_columns_and_labels(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "vehicle,time_s,x_m,y_m,speed_mps,power_w,abnormal\n"
        "a,0,0,0,1.5,100,0\na,1,1,0,1.5,90,TRUE\na,2,2,0,1.5,80,false\n",
    )
    (log,) = read_trace_csv(path)
    np.testing.assert_array_equal(log.abnormal, [False, True, False])
    np.testing.assert_array_equal(log.channels["power_w"], [100, 90, 80])


def test_write_then_read_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 10, 20))
    x, y = rng.normal(size=20) * 1e3, rng.normal(size=20) / 3
    write_trace_csv(tmp_path / "t.csv", t, ["v"] * 20, {"x_m": x, "y_m": y}, t > 5)
    (log,) = read_trace_csv(tmp_path / "t.csv")
    np.testing.assert_array_equal(log.times_s, t)
    np.testing.assert_array_equal(log.channels["x_m"], x)
    np.testing.assert_array_equal(log.channels["y_m"], y)
    np.testing.assert_array_equal(log.abnormal, t > 5)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("time_s,vehicle,x_m\n0,a,1\n", "row 1, column y_m: missing required column"),
        ("time_s,vehicle,x_m,y_m,spead_mps\n0,a,1,1,1\n", "row 1, column spead_mps: unknown"),
        ("time_s,vehicle,x_m,y_m\n0,a,1,1\n1,a,nan,1\n", "row 3, column x_m: expected a finite"),
        ("time_s,vehicle,x_m,y_m\n0,a,1,1\n1,a,,1\n", "row 3, column x_m: empty"),
        ("time_s,vehicle,x_m,y_m\n0,a,1,1\n0,b,1,1\n0,a,2,2\n", "row 4, column time_s: duplicate"),
        (
            "time_s,vehicle,x_m,y_m\n1,a,1,1\n0.5,a,2,2\n",
            "row 3, column time_s: time goes back for vehicle 'a': 0.5 after 1.0 (row 2)",
        ),
        ("time_s,vehicle,x_m,y_m,abnormal\n0,a,1,1,maybe\n", "row 2, column abnormal: expected 0"),
        ("time_s,vehicle,x_m,y_m\n0,a,1\n", "row 2, column row: expected 4 fields, got 3"),
        ("time_s,vehicle,x_m,y_m\n", "row 2, column row: no data rows"),
    ],
)
def test_bad_input_names_file_row_and_column(tmp_path: Path, text: str, expected: str) -> None:
    path = write(tmp_path, text)
    found = problems(path)
    assert len(found) == 1
    assert found[0].startswith(f"{path}: ")
    assert expected in found[0]


def test_every_problem_is_listed(tmp_path: Path) -> None:
    path = write(tmp_path, "time_s,vehicle,x_m,y_m\n0,a,inf,1\n0,b,1,x\n")
    assert len(problems(path)) == 2


def test_missing_file(tmp_path: Path) -> None:
    assert problems(tmp_path / "none.csv") == [f"{tmp_path / 'none.csv'}: file not found"]
