"""Resumable sweep execution: plan, skip finished runs, dispatch the rest, aggregate.

Layout of ``DIR``::

    DIR/manifest.json                 the expanded runs and their overrides (atomic)
    DIR/runs/<config>__seed-<n>--<key>/   one published run directory per run
    DIR/aggregate.csv, aggregate.md   every configuration and metric
    DIR/tables.md, table_*.csv        the paper's tables; *.png figures

A run is finished iff its ``summary.json`` exists: :func:`cosim.api.run` publishes the whole
directory with one rename, so an interrupted sweep leaves finished runs and, at worst, staging
directories (``runs/.*.staging``) of dead writers, which the next invocation deletes. Only one
sweep may write a ``DIR`` at a time (an advisory lock on ``DIR/.lock``), ``DIR`` must be new,
empty or this sweep's, and a new ``DIR`` in which no run finished is removed again when the
sweep fails or is interrupted.
"""

from __future__ import annotations

import json
import logging
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from cosim.awareness.models import obtain_models
from cosim.errors import CosimError, Interrupted
from cosim.outputs.atomic import atomic_write_text
from cosim.outputs.results import dumps_json
from cosim.sweep.aggregate import ConfigStats, aggregate
from cosim.sweep.directory import (
    MANIFEST,
    RUNS,
    SweepLockedError,
    SweepOutputError,
    check_same_sweep,
    clean_stale,
    manifest,
    read_sweep_manifest,
    remove_if_unused,
    remove_temp_files,
    sweep_lock,
)
from cosim.sweep.executors import Executor, make_executor
from cosim.sweep.expand import SweepPlan, expand
from cosim.sweep.figures import write_figures
from cosim.sweep.progress import SweepProgress
from cosim.sweep.spec import load_sweep
from cosim.sweep.tables import write_tables
from cosim.sweep.task import RunTask, TaskOutcome, is_finished, run_task

logger = logging.getLogger("cosim.sweep")

__all__ = [
    "SweepIncompleteError",
    "SweepInterrupted",
    "SweepLockedError",
    "SweepOutputError",
    "SweepResult",
    "clean_stale",
    "run_plan",
    "run_sweep",
    "sweep_lock",
]


class SweepIncompleteError(CosimError):
    """Some runs failed; the others are published and a re-run retries only the failed ones.

    Attributes
    ----------
    failures : list of (str, str)
        Run directory name and the error it raised.
    """

    def __init__(self, failures: list[tuple[str, str]]) -> None:
        self.failures = failures
        listed = "\n".join(f"  {name}: {error}" for name, error in failures)
        super().__init__(
            f"{len(failures)} run(s) failed (re-run the sweep to retry them):\n{listed}"
        )


class SweepInterrupted(Interrupted):
    """SIGINT or SIGTERM stopped the sweep; finished runs are kept and a re-run resumes.

    Attributes
    ----------
    finished, total : int
        Runs of the plan published so far, and in all.
    removed : bool
        The sweep created ``DIR``, no run finished, and ``DIR`` was removed again.
    """

    def __init__(self, signum: int, finished: int, total: int, removed: bool) -> None:
        what = (
            "nothing written"
            if removed
            else f"{finished} of {total} runs finished, rerun to resume"
        )
        super().__init__(signum, what)
        self.finished = finished
        self.total = total
        self.removed = removed


@dataclass(frozen=True)
class SweepResult:
    """What a sweep produced.

    Attributes
    ----------
    out_dir : Path
    plan : SweepPlan
    ran : int
        Runs simulated by this invocation.
    skipped : int
        Runs already finished by an earlier invocation.
    wall_s : float
        Wall time of this invocation (s).
    stats : list of ConfigStats
        The aggregate per configuration.
    files : list of Path
        Tables and figures written.
    """

    out_dir: Path
    plan: SweepPlan
    ran: int
    skipped: int
    wall_s: float
    stats: list[ConfigStats] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)

    def report(self) -> str:
        """A few lines for the CLI."""
        total = len(self.plan.runs)
        configs, seeds = len(self.plan.configurations), len(self.plan.spec.seeds)
        lines = [
            f"sweep {self.plan.spec.name}: {configs} configuration{'s' * (configs != 1)} × "
            f"{seeds} seed{'s' * (seeds != 1)} = {total} runs; ran {self.ran}, "
            f"{self.skipped} already finished; {self.wall_s:.1f} s wall",
        ]
        tables = self.out_dir / "tables.md"
        lines.append(f"tables: {tables if tables.is_file() else self.out_dir / 'aggregate.md'}")
        return "\n".join(lines)


def prepare_models(plan: SweepPlan) -> None:
    """Train or load the awareness models once, in this process, before any worker starts."""
    seen: set[str] = set()
    for run in plan.runs:
        awareness = run.scenario.awareness
        if not awareness.enabled:
            continue
        key = json.dumps(
            [
                run.scenario.to_table()["awareness"],
                run.scenario.traffic.sample_rate_hz,
                run.scenario.mobility.followers,
            ],
            sort_keys=True,
            default=str,
        )
        if key not in seen:
            seen.add(key)
            models = obtain_models(run.scenario)
            logger.info("awareness models for the sweep: %s", models.origin)


def execute_plan(
    plan: SweepPlan, out_dir: Path, executor: Executor, *, progress: bool = False
) -> tuple[int, int]:
    """Run every unfinished run of ``plan`` on ``executor``; return ``(ran, skipped)``.

    Raises
    ------
    SweepIncompleteError
        Some runs raised; every other run is published.
    """
    runs_dir = out_dir / RUNS
    check_same_sweep(plan, out_dir)
    runs_dir.mkdir(parents=True, exist_ok=True)
    clean_stale(runs_dir)
    remove_temp_files(out_dir)
    atomic_write_text(out_dir / MANIFEST, dumps_json(manifest(plan)))
    todo = [
        RunTask(run.dir_name, run.scenario, runs_dir / run.dir_name)
        for run in plan.runs
        if not is_finished(runs_dir / run.dir_name)
    ]
    skipped = len(plan.runs) - len(todo)
    logger.info("%d runs to do, %d already finished, on %s", len(todo), skipped, executor.name)
    if not todo:
        return 0, skipped
    prepare_models(plan)
    failures: list[tuple[str, str]] = []
    with SweepProgress(len(todo), bar=progress) as bar, executor:
        for i, outcome in executor.map_unordered(run_task, todo):
            ok = isinstance(outcome, TaskOutcome)
            if not ok:
                failures.append((todo[i].name, f"{type(outcome).__name__}: {outcome}"))
                logger.error("run %s failed: %s", todo[i].name, outcome)
            bar.advance(todo[i].name, ok)
    if failures:
        raise SweepIncompleteError(sorted(failures))
    return len(todo), skipped


def summarise(plan: SweepPlan, out_dir: Path) -> tuple[list[ConfigStats], list[Path]]:
    """Aggregate the finished runs and write the tables and figures."""
    runs_dir = out_dir / RUNS
    stats = aggregate(plan, runs_dir)
    pair = f"{plan.spec.observer}'s model of {plan.spec.observed}"
    files = write_tables(stats, plan.spec.axes, out_dir, pair)
    files.extend(write_figures(plan, stats, runs_dir, out_dir))
    return stats, files


def run_plan(
    plan: SweepPlan, out_dir: str | Path, executor: Executor, *, progress: bool = False
) -> SweepResult:
    """Execute (resuming) and summarise an expanded sweep on a given executor.

    Raises
    ------
    SweepInterrupted
        SIGINT or SIGTERM (as ``KeyboardInterrupt``): the executor's workers are stopped,
        finished runs kept.
    """
    out = Path(out_dir) if str(out_dir).strip() else Path("")
    start = time.perf_counter()
    created = bool(str(out).strip()) and not out.exists()
    if out.is_dir():
        read_sweep_manifest(out)  # refuse a directory of user files before adding a lock to it
    with sweep_lock(out):
        try:
            ran, skipped = execute_plan(plan, out, executor, progress=progress)
            stats, files = summarise(plan, out)
        except KeyboardInterrupt as exc:
            removed = created and remove_if_unused(out)
            finished = sum(is_finished(out / RUNS / run.dir_name) for run in plan.runs)
            signum = getattr(exc, "signum", signal.SIGINT)
            raise SweepInterrupted(signum, finished, len(plan.runs), removed) from None
        except BaseException:
            if created:
                remove_if_unused(out)
            raise
    return SweepResult(out, plan, ran, skipped, time.perf_counter() - start, stats, files)


def run_sweep(
    path: str | Path,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    dask_address: str | None = None,
    progress: bool = False,
    overrides: Sequence[str] = (),
) -> SweepResult:
    """Run the sweep file ``path`` into ``out_dir``; finished runs are kept, not redone.

    Parameters
    ----------
    path : str or Path
        The sweep TOML file.
    out_dir : str or Path
        The sweep's results directory (created).
    workers : int or None
        ``1`` serial, ``N`` a local pool of N processes (or N local Dask workers), ``None`` all
        cores.
    dask_address : str or None
        ``"tcp://host:8786"`` for a running Dask scheduler, ``"local"`` for a ``LocalCluster``.
    progress : bool
        Draw a progress bar (else progress goes to ``logging`` at INFO).
    overrides : sequence of str
        ``"dotted.key=value"`` assignments to the sweep file's keys (see
        :func:`~cosim.sweep.spec.load_sweep`).

    Raises
    ------
    ScenarioError
        The sweep file or any expanded scenario is invalid (nothing was run or created).
    SweepLockedError
        Another sweep is writing ``out_dir``.
    SweepIncompleteError
        Some runs failed (the others are kept; re-run to retry).
    ExecutorError
        The executor could not start (bad ``workers``, Dask missing or unreachable).
    ModelFileError
        The awareness models could not be obtained.
    """
    plan = expand(load_sweep(path, overrides))
    executor = make_executor(workers, dask_address)
    return run_plan(plan, out_dir, executor, progress=progress)
