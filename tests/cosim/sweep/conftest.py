"""One uninterrupted serial run of the small sweep, shared by the executor and resume tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from sweep_files import SMALL_SWEEP, write_sweep

from cosim.sweep import SweepResult, expand, load_sweep, run_plan
from cosim.sweep.executors import SerialExecutor


@pytest.fixture(scope="session")
def small_sweep_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_sweep(tmp_path_factory.mktemp("sweepfile"), SMALL_SWEEP)


@pytest.fixture(scope="session")
def serial_sweep(small_sweep_file: Path, tmp_path_factory: pytest.TempPathFactory) -> SweepResult:
    """The small sweep run serially, uninterrupted: the reference of every comparison."""
    plan = expand(load_sweep(small_sweep_file))
    return run_plan(plan, tmp_path_factory.mktemp("serial") / "out", SerialExecutor())
