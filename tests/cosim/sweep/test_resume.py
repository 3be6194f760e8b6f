"""An interrupted sweep keeps whole runs only; re-running it finishes every run exactly once and
aggregates exactly as an uninterrupted sweep does."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest
from sweep_files import ROOT, summaries

from cosim.outputs.owners import Owner
from cosim.sweep import (
    SweepIncompleteError,
    SweepInterrupted,
    SweepLockedError,
    SweepResult,
    expand,
    load_sweep,
    run_plan,
)
from cosim.sweep.execute import clean_stale, sweep_lock
from cosim.sweep.executors import SerialExecutor

TABLES = ("aggregate.csv", "aggregate.md", "tables.md", "table_loss.csv", "table_roc_18mbps.csv")


class FaultyExecutor(SerialExecutor):
    """The serial executor, with task ``fail_at`` failing as a lost worker would and a
    KeyboardInterrupt (as Ctrl-C would raise) when task ``stop_after`` is due."""

    name = "faulty"

    def __init__(self, fail_at: int, stop_after: int) -> None:
        self.fail_at = fail_at
        self.stop_after = stop_after

    def map_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        def task(i: int) -> Any:
            if i == self.stop_after:
                raise KeyboardInterrupt
            if i == self.fail_at:
                raise RuntimeError("worker lost")
            return fn(items[i])

        return super().map_unordered(task, range(len(items)))


def dead_pid() -> int:
    finished = subprocess.Popen(["true"])
    finished.wait()
    return finished.pid


def test_leftovers_of_live_writers_and_other_hosts_are_kept(tmp_path: Path) -> None:
    """On a shared file system (Dask), another host's PIDs cannot be judged from here."""
    me = Owner.current()
    live = [
        f".a.{me.token()}.abcdefgh.staging",
        f".b.{Owner('other-host', dead_pid(), 1).token()}.abcdefgh.staging",
    ]
    dead = [f".c.{Owner(me.host, dead_pid(), 1).token()}.abcdefgh.staging", ".d.abcdefgh.staging"]
    for name in live + dead:
        (tmp_path / name).mkdir()
    (tmp_path / ".b.lock").write_text(Owner("other-host", 1, 1).to_json())
    (tmp_path / ".c.lock").write_text(Owner(me.host, dead_pid(), 1).to_json())
    assert clean_stale(tmp_path) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*live, ".b.lock"])


def published(out_dir: Path) -> list[Path]:
    """Run directories visible under their final name."""
    return [p for p in (out_dir / "runs").iterdir() if not p.name.startswith(".")]


def assert_same_as_uninterrupted(out_dir: Path, reference: SweepResult) -> None:
    assert summaries(out_dir) == summaries(reference.out_dir)
    assert sorted(p.name for p in published(out_dir)) == sorted(
        r.dir_name for r in reference.plan.runs
    )
    assert not [p for p in (out_dir / "runs").iterdir() if p.name.startswith(".")]
    for name in TABLES:
        assert (out_dir / name).read_bytes() == (reference.out_dir / name).read_bytes(), name


def test_failure_and_interrupt_then_resume(
    serial_sweep: SweepResult, small_sweep_file: Path, tmp_path: Path
) -> None:
    plan = expand(load_sweep(small_sweep_file))
    out = tmp_path / "out"
    # run 1 fails, runs 0 and 2 finish, then Ctrl-C: nothing is aggregated
    with pytest.raises(SweepInterrupted) as interrupted:
        run_plan(plan, out, FaultyExecutor(fail_at=1, stop_after=3))
    assert (interrupted.value.finished, interrupted.value.total) == (2, 8)
    assert interrupted.value.what == "2 of 8 runs finished, rerun to resume"
    assert sorted(summaries(out)) == sorted([plan.runs[0].dir_name, plan.runs[2].dir_name])
    assert not (out / "aggregate.csv").exists()
    # what killed workers leave (staging directories of this and an earlier version, writer
    # locks of a dead process and of an earlier version naming a live one) is cleaned; a
    # failing run is reported
    dead = Owner(Owner.current().host, dead_pid(), 1)
    (out / "runs" / f".{plan.runs[4].dir_name}.x1y2.staging").mkdir()
    (out / "runs" / f".{plan.runs[3].dir_name}.{dead.token()}.abcdefgh.staging").mkdir()
    (out / "runs" / f".{plan.runs[5].dir_name}.lock").write_text(str(os.getpid()))
    (out / "runs" / f".{plan.runs[6].dir_name}.lock").write_text(dead.to_json())
    (out / ".aggregate.csv.k3j4h5g6.tmp").write_text("half")  # an atomic write killed half-way
    with pytest.raises(SweepIncompleteError) as info:
        run_plan(plan, out, FaultyExecutor(fail_at=0, stop_after=99))
    assert [name for name, _ in info.value.failures] == [plan.runs[1].dir_name]
    assert "RuntimeError: worker lost" in info.value.failures[0][1]
    result = run_plan(plan, out, SerialExecutor())
    assert (result.ran, result.skipped) == (1, 7)
    assert_same_as_uninterrupted(out, serial_sweep)
    assert not list(out.glob(".*.tmp"))


def test_killed_sweep_resumes_to_the_same_tables(
    serial_sweep: SweepResult, small_sweep_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    code = (
        "from cosim.sweep import run_sweep\n"
        f"run_sweep({str(small_sweep_file)!r}, {str(out)!r}, workers=2)\n"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    child = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 90.0
        while not (out / "runs").is_dir() or len(summaries(out)) < 2:
            assert child.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "no run finished in 90 s"
            time.sleep(0.05)
    finally:
        os.killpg(child.pid, signal.SIGKILL)  # the sweep, its pool and the workers' runs in flight
        child.wait()
    finished = summaries(out)
    assert 2 <= len(finished) < 8
    for run_dir in published(out):  # whatever is published is whole
        assert (run_dir / "summary.json").is_file() and (run_dir / "roc.csv").is_file()
    plan = expand(load_sweep(small_sweep_file))
    result = run_plan(plan, out, SerialExecutor())
    assert result.skipped == len(finished) and result.ran == 8 - len(finished)
    assert {k: v for k, v in summaries(out).items() if k in finished} == finished
    assert_same_as_uninterrupted(out, serial_sweep)


def test_finished_sweep_reruns_nothing_and_a_busy_directory_is_refused(
    serial_sweep: SweepResult, small_sweep_file: Path
) -> None:
    plan = expand(load_sweep(small_sweep_file))
    before = {name: (serial_sweep.out_dir / name).read_bytes() for name in TABLES}
    # stop_after=0: the executor raises if it is asked to run anything at all
    result = run_plan(plan, serial_sweep.out_dir, FaultyExecutor(fail_at=-1, stop_after=0))
    assert (result.ran, result.skipped) == (0, 8)
    assert {name: (serial_sweep.out_dir / name).read_bytes() for name in TABLES} == before
    with sweep_lock(serial_sweep.out_dir), pytest.raises(SweepLockedError):
        run_plan(plan, serial_sweep.out_dir, SerialExecutor())
