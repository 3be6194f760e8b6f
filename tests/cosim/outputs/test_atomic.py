"""Results are published atomically and never silently overwritten."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from cosim.errors import OutputExistsError
from cosim.outputs.atomic import atomic_write_text, staged_directory


def test_staged_directory_publishes_on_success(tmp_path: Path) -> None:
    final = tmp_path / "out"
    with staged_directory(final) as staging:
        (staging / "a.txt").write_text("new")
        assert not final.exists()  # nothing visible until the end
    assert (final / "a.txt").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging left behind


def test_existing_results_are_refused_before_any_work(tmp_path: Path) -> None:
    final = tmp_path / "out"
    final.mkdir()
    (final / "old.txt").write_text("old")
    with pytest.raises(OutputExistsError, match="--force"), staged_directory(final):
        pytest.fail("the body must not run")
    assert (final / "old.txt").read_text() == "old"


def test_force_replaces_whole_directory(tmp_path: Path) -> None:
    final = tmp_path / "out"
    final.mkdir()
    (final / "old.txt").write_text("old")
    with staged_directory(final, force=True) as staging:
        (staging / "new.txt").write_text("new")
    assert sorted(p.name for p in final.iterdir()) == ["new.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_failure_keeps_old_results_and_removes_staging(tmp_path: Path) -> None:
    final = tmp_path / "out"
    final.mkdir()
    (final / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), staged_directory(final, force=True) as staging:
        (staging / "half.txt").write_text("half")
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in final.iterdir()) == ["old.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_atomic_write_replaces_content_and_leaves_no_temp(tmp_path: Path) -> None:
    path = tmp_path / "f.json"
    atomic_write_text(path, "1")
    atomic_write_text(path, "2")
    assert path.read_text() == "2"
    assert [p.name for p in tmp_path.iterdir()] == ["f.json"]


def test_a_second_writer_is_refused_while_the_first_runs(tmp_path: Path) -> None:
    final = tmp_path / "out"
    with staged_directory(final) as first:
        (first / "a.txt").write_text("first")
        with pytest.raises(OutputExistsError, match="another run"), staged_directory(final):
            pytest.fail("the body must not run")
    assert (final / "a.txt").read_text() == "first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # lock released


def test_a_stale_lock_of_a_killed_run_is_taken_over(tmp_path: Path) -> None:
    final = tmp_path / "out"
    finished = subprocess.Popen(["true"])
    finished.wait()  # its pid names no live process now
    (tmp_path / ".out.lock").write_text(str(finished.pid))
    with staged_directory(final) as staging:
        (staging / "a.txt").write_text("new")
    assert (final / "a.txt").read_text() == "new"


def test_keep_existing_keeps_the_first_complete_copy(tmp_path: Path) -> None:
    final = tmp_path / "cache"
    with staged_directory(final, keep_existing=True) as outer:
        (outer / "m.txt").write_text("outer")
        with staged_directory(final, keep_existing=True) as inner:  # lock held: dropped
            (inner / "m.txt").write_text("inner")
        assert not final.exists()
    assert (final / "m.txt").read_text() == "outer"
    with staged_directory(final, keep_existing=True) as late:
        (late / "m.txt").write_text("late")
    assert (final / "m.txt").read_text() == "outer"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache"]


def test_written_files_get_ordinary_permissions(tmp_path: Path) -> None:
    path = tmp_path / "f.csv"
    atomic_write_text(path, "x")
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
