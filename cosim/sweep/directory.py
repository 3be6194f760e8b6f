"""A sweep's directory: its lock, its manifest, what interrupted runs left, and whose it is.

``DIR`` must be new, empty or this sweep's (its ``manifest.json`` defines the same
configurations and seeds); a directory of user files is refused before anything is added to
it. Only one sweep writes a ``DIR`` at a time (an advisory lock on ``DIR/.lock``).
"""

from __future__ import annotations

import fcntl
import json
import logging
import re
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from cosim.errors import CosimError
from cosim.outputs.atomic import remove_leftovers, remove_stale_locks
from cosim.outputs.ownership import describe_foreign, inspect_directory
from cosim.sweep.expand import SweepPlan

logger = logging.getLogger("cosim.sweep")

MANIFEST = "manifest.json"
RUNS = "runs"
LOCK = ".lock"
TEMP_FILE = re.compile(r"\.[^/]+\.[a-z0-9_]+\.tmp")
"""A temporary file of :func:`~cosim.outputs.atomic.atomic_write_bytes` (``.NAME.<random>.tmp``)."""


class SweepLockedError(CosimError):
    """Another sweep is writing the same output directory."""


class SweepOutputError(CosimError):
    """The output directory cannot hold this sweep (not a directory, or another sweep's)."""


def manifest(plan: SweepPlan) -> dict[str, Any]:
    """The manifest content: the sweep's inputs and every run with its overrides."""
    spec = plan.spec
    return {
        "written_by": "cosim sweep",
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

    Staging and replaced directories and writer locks (``.<name>.lock``) of writers that are
    dead: the next run would remove them too, but a run that is already finished never looks.
    A writer on another host (a Dask worker on a shared file system) cannot be judged from
    here and is left alone; locks of earlier versions (a bare PID) are removed, since the
    caller holds the sweep's lock on the directory.
    """
    count = remove_leftovers(runs_dir) + remove_stale_locks(runs_dir, legacy_too=True)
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
        handle = (out_dir / LOCK).open("w")
    except OSError as exc:
        raise SweepOutputError(f"{out_dir}: cannot write there ({exc.strerror})") from None
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepLockedError(f"{out_dir}: another sweep is writing this directory") from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def read_sweep_manifest(out_dir: Path) -> dict[str, Any] | None:
    """The manifest of the sweep in ``out_dir``, or None if there is none.

    Raises
    ------
    SweepOutputError
        ``out_dir`` holds files cosim did not write: a sweep writes only into a new or empty
        directory, or one an earlier invocation of the same sweep wrote.
    """
    path = out_dir / MANIFEST
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(old, dict) and {"sweep", "configurations", "runs"} <= set(old):
            return old
    except FileNotFoundError:
        old = None
    except (OSError, ValueError):
        pass
    if path.exists() or any(not is_own_entry(out_dir, entry) for entry in out_dir.iterdir()):
        found = inspect_directory(out_dir)
        found.foreign[:] = [f for f in found.foreign if f != LOCK]
        raise SweepOutputError(
            f"{out_dir} holds files cosim did not write ({describe_foreign(out_dir, found)}); "
            "a sweep needs a new or empty directory, or one this sweep wrote: choose another --out"
        )
    return None


def is_own_entry(out_dir: Path, entry: Path) -> bool:
    """Whether ``entry`` of a directory without a manifest is what a starting sweep makes
    (its lock, an empty ``runs/``, the manifest's temporary file if it was killed writing it)."""
    if entry.name == LOCK or TEMP_FILE.fullmatch(entry.name):
        return True
    return entry.name == RUNS and entry.is_dir() and not any(entry.iterdir())


def remove_temp_files(out_dir: Path) -> int:
    """Remove temporary files of atomic writes killed half-way (only the sweep, which holds
    the directory's lock, writes here)."""
    found = [p for p in out_dir.iterdir() if TEMP_FILE.fullmatch(p.name) and p.is_file()]
    for path in found:
        path.unlink(missing_ok=True)
    return len(found)


def definition(content: dict[str, Any]) -> Any:
    """What makes two manifests the same sweep: its configurations and seeds."""
    return (
        [(c["label"], list(c["overrides"])) for c in content["configurations"]],
        list(content["seeds"]),
    )


def check_same_sweep(plan: SweepPlan, out_dir: Path) -> None:
    """Refuse to mix sweeps: an existing manifest must define the same configurations and seeds.

    Runs it lists under other keys (the code, the base scenario or the training data changed
    since) are not reused: their directories have other names; a warning says so.
    """
    old = read_sweep_manifest(out_dir)
    if old is None:
        return
    new = manifest(plan)
    try:
        same = definition(old) == definition(new)
        old_runs = {run["dir"] for run in old["runs"]}
    except (KeyError, TypeError) as exc:
        raise SweepOutputError(f"{out_dir / MANIFEST}: unreadable manifest ({exc})") from None
    if not same:
        raise SweepOutputError(
            f"{out_dir} holds another sweep ({old.get('sweep', '?')!r}, {len(old_runs)} runs; "
            f"this one has {len(new['runs'])} different ones): choose another --out"
        )
    stale = old_runs - {run["dir"] for run in new["runs"]}
    if stale:
        logger.warning(
            "%d finished runs in %s were made by other code or inputs (another key): they are "
            "not reused and are left where they are",
            len(stale),
            out_dir / RUNS,
        )


def remove_if_unused(out_dir: Path) -> bool:
    """Remove a sweep directory this invocation created if no run in it finished.

    Only what the sweep itself made goes (its lock, manifest and ``runs/`` holding nothing but
    leftovers of unfinished runs); anything else keeps the directory. Returns whether it went.
    """
    runs = out_dir / RUNS
    if runs.is_dir() and any(not p.name.startswith(".") for p in runs.iterdir()):
        return False
    if any(p.name not in (LOCK, MANIFEST, RUNS) for p in out_dir.iterdir()):
        return False
    shutil.rmtree(runs, ignore_errors=True)
    (out_dir / MANIFEST).unlink(missing_ok=True)
    (out_dir / LOCK).unlink(missing_ok=True)
    try:
        out_dir.rmdir()
    except OSError:
        return False
    logger.info("removed %s: the sweep stopped before any run finished", out_dir)
    return True
