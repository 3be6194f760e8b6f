"""The CLI on recorded logs: bad files give one line naming file, row and column, exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.cli import main

SCENARIO = """
[scenario]
duration_s = 2.0
[mobility]
kind = "trace"
record_motion = true
[mobility.trace]
path = "log.csv"
"""


def setup(tmp_path: Path, log: str) -> Path:
    (tmp_path / "log.csv").write_text(log)
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO)
    return path


@pytest.mark.parametrize(
    ("log", "where"),
    [
        ("time_s,vehicle,x_m\n0,a,1\n", "row 1, column y_m: missing required column"),
        ("time_s,vehicle,x_m,y_m\n0,a,1,1\n1,a,nan,2\n", "row 3, column x_m"),
        ("time_s,vehicle,x_m,y_m\n1,a,1,1\n0,a,1,2\n", "row 3, column time_s: time goes back"),
        ("time_s,vehicle,x_m,y_m\n0,a,1,1\n0,a,1,2\n", "row 3, column time_s: duplicate"),
    ],
)
def test_bad_log_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], log: str, where: str
) -> None:
    path = setup(tmp_path, log)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"error: {path}: mobility.trace.path: {tmp_path / 'log.csv'}: ")
    assert where in err[0]


def test_missing_log_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"error: {path}: mobility.trace.path: file not found: {tmp_path / 'log.csv'}"


def test_run_then_export_one_movement(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = setup(tmp_path, "time_s,vehicle,x_m,y_m\n0,a,0,0\n2,a,2,0\n0,b,0,5\n2,b,0,7\n")
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    assert (out / "motion.csv").is_file() and (out / "one_report.txt").is_file()
    assert main(["export", "one-movement", str(out), "--out", str(tmp_path / "m.txt")]) == 0
    lines = (tmp_path / "m.txt").read_text().splitlines()
    header = [float(v) for v in lines[0].split()]
    # motion steps 0 … 1.98 s; a at 1 m/s along x, b at 1 m/s along y from 5 m
    assert header == pytest.approx([0.0, 1.98, 0.0, 1.98, 0.0, 6.98], abs=1e-12)
    assert lines[1:3] == ["0.0 a 0.0 0.0", "0.0 b 0.0 5.0"]
    assert len(lines) == 1 + 2 * 100


def test_export_without_motion_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "one-movement", str(tmp_path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "motion.csv: not found (run the scenario with mobility.record_motion = true)" in line
