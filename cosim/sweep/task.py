"""The unit of work an executor runs: one scenario into one run directory."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from cosim.config.scenario import Scenario

logger = logging.getLogger(__name__)

SUMMARY = "summary.json"


@dataclass(frozen=True)
class RunTask:
    """What a worker needs (picklable): the scenario and where its results go.

    Attributes
    ----------
    name : str
        The run's directory name (for logs and reports).
    scenario : Scenario
        The validated scenario, seed included.
    out_dir : Path
        The run directory; published atomically by :func:`cosim.api.run`.
    """

    name: str
    scenario: Scenario
    out_dir: Path


@dataclass(frozen=True)
class TaskOutcome:
    """What a worker reports back: the run and its wall time (s)."""

    name: str
    wall_s: float


def is_finished(run_dir: Path) -> bool:
    """A run is finished iff its ``summary.json`` exists (the directory is published whole)."""
    return (run_dir / SUMMARY).is_file()


def run_task(task: RunTask) -> TaskOutcome:
    """Simulate one run and publish its directory (replacing an unfinished leftover, if any).

    Idempotent: a run already finished (e.g. a task an executor retried) is left as it is.
    """
    from cosim import api

    if is_finished(task.out_dir):
        return TaskOutcome(task.name, 0.0)
    leftover = task.out_dir.exists() and not is_finished(task.out_dir)
    result = api.run(task.scenario, task.out_dir, force=leftover, plots=False)
    logger.info("%s: %.2f s wall", task.name, result.wall_s)
    return TaskOutcome(task.name, result.wall_s)
