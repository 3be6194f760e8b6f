"""Resumable sweep execution: plan, skip finished runs, dispatch the rest, aggregate.

Layout of ``DIR``::

    DIR/manifest.json                 the expanded runs and their overrides (atomic)
    DIR/runs/<config>__seed-<n>--<key>/   one published run directory per run
    DIR/aggregate.csv, aggregate.md   every configuration and metric
    DIR/tables.md, table_*.csv        the paper's tables; *.png figures

A run is finished iff its ``summary.json`` exists: :func:`cosim.api.run` publishes the whole
directory with one rename, so an interrupted sweep leaves finished runs and, at worst, staging
directories (``runs/.*.staging``), which the next invocation deletes. Only one sweep may write a
``DIR`` at a time (an advisory lock on ``DIR/.lock``).
"""

from __future__ import annotations

import fcntl
import json
import logging
import shutil
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.awareness.models import obtain_models
from cosim.errors import CosimError
from cosim.outputs.atomic import atomic_write_text
from cosim.outputs.results import dumps_json
from cosim.sweep.aggregate import ConfigStats, aggregate
from cosim.sweep.executors import Executor, make_executor
from cosim.sweep.expand import SweepPlan, expand
from cosim.sweep.figures import write_figures
from cosim.sweep.progress import SweepProgress
from cosim.sweep.spec import load_sweep
from cosim.sweep.tables import write_tables
from cosim.sweep.task import RunTask, TaskOutcome, is_finished, run_task

logger = logging.getLogger("cosim.sweep")

MANIFEST = "manifest.json"
RUNS = "runs"


class SweepLockedError(CosimError):
    """Another sweep is writing the same output directory."""


class SweepOutputError(CosimError):
    """The output directory cannot hold this sweep (not a directory, or another sweep's)."""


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


def manifest(plan: SweepPlan) -> dict[str, Any]:
    """The manifest content: the sweep's inputs and every run with its overrides."""
    spec = plan.spec
    return {
        "sweep": spec.name,
        "source": spec.source,
        "base": str(spec.base),
        "seeds": list(spec.seeds),
        "observer": spec.observer,
        "observed": spec.observed,
        "configurations": [
            {
                "label": c.label,
                "reference": c.reference,
                "axes": {k: v for k, v in c.axis_values},
                "overrides": list(c.overrides),
            }
            for c in plan.configurations
        ],
        "runs": [
            {
                "dir": str(Path(RUNS) / run.dir_name),
                "configuration": run.config.label,
                "seed": run.seed,
                "key": run.key,
                "overrides": list(run.overrides),
            }
            for run in plan.runs
        ],
    }


def clean_stale(runs_dir: Path) -> int:
    """Delete what interrupted runs left in ``runs_dir``; return how many entries.

    Staging and replaced directories, and the runs' writer locks (``.<name>.lock``): the caller
    holds the sweep's lock on the directory, so no live run can be writing here, and a lock
    whose writer was killed may still name a process that has not been reaped yet.
    """
    count = 0
    for leftover in [*runs_dir.glob(".*.staging"), *runs_dir.glob(".*.old-*")]:
        shutil.rmtree(leftover, ignore_errors=True)
        count += 1
    for lock in runs_dir.glob(".*.lock"):
        lock.unlink(missing_ok=True)
        count += 1
    if count:
        logger.info("removed %d leftovers of interrupted runs in %s", count, runs_dir)
    return count


@contextmanager
def sweep_lock(out_dir: Path) -> Iterator[None]:
    """Hold an exclusive advisory lock on ``out_dir/.lock`` (refuse if another sweep holds it)."""
    if not str(out_dir).strip():
        raise SweepOutputError("--out: expected a directory path, got an empty one")
    if out_dir.exists() and not out_dir.is_dir():
        raise SweepOutputError(f"{out_dir} exists and is not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepOutputError(f"{out_dir}: cannot create the directory ({exc.strerror})") from None
    with (out_dir / ".lock").open("w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepLockedError(f"{out_dir}: another sweep is writing this directory") from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def check_same_sweep(plan: SweepPlan, out_dir: Path) -> None:
    """Refuse to mix sweeps: an existing manifest must list exactly this plan's runs."""
    path = out_dir / MANIFEST
    if not path.is_file():
        return
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
        old_runs = sorted(run["dir"] for run in old["runs"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SweepOutputError(f"{path}: unreadable manifest ({exc})") from None
    new_runs = sorted(str(Path(RUNS) / run.dir_name) for run in plan.runs)
    if old_runs != new_runs:
        raise SweepOutputError(
            f"{out_dir} holds another sweep ({old.get('sweep', '?')!r}, {len(old_runs)} runs; "
            f"this one has {len(new_runs)} different ones): choose another --out"
        )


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
    runs_dir.mkdir(parents=True, exist_ok=True)
    check_same_sweep(plan, out_dir)
    clean_stale(runs_dir)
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
    """Execute (resuming) and summarise an expanded sweep on a given executor."""
    out = Path(out_dir) if str(out_dir).strip() else Path("")
    start = time.perf_counter()
    with sweep_lock(out):
        ran, skipped = execute_plan(plan, out, executor, progress=progress)
        stats, files = summarise(plan, out)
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
