"""Atomic writes: a reader sees the old content or the new one, never half of either.

A run writes into a staging directory next to its destination and publishes it with one
``os.replace``; existing results are never overwritten unless asked for.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from cosim.errors import OutputExistsError


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same directory."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~current_umask())  # mkstemp makes 0600; results are for sharing
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def current_umask() -> int:
    """The process's file-creation mask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_text(path: Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def has_results(directory: Path) -> bool:
    """True when ``directory`` exists and is not empty."""
    return directory.is_dir() and any(directory.iterdir())


def lock_path(final: Path) -> Path:
    """The lock file that marks a run writing to ``final``."""
    return final.with_name(f".{final.name}.lock")


def pid_alive(pid: int) -> bool:
    """Whether a process with this id exists (a lock left by a killed run is stale)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def try_lock(final: Path) -> Path | None:
    """Take the writer's lock of ``final`` (a file made with O_EXCL); None if a live run has it."""
    path = lock_path(final)
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = int(path.read_text(encoding="utf-8") or "0")
            except (OSError, ValueError):
                holder = 0
            if holder and pid_alive(holder):
                return None
            path.unlink(missing_ok=True)  # stale: its run was killed
            continue
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(str(os.getpid()))
        return path
    return None


@contextmanager
def staged_directory(
    final: Path, *, force: bool = False, keep_existing: bool = False
) -> Iterator[Path]:
    """Yield an empty staging directory; on success it replaces ``final`` in one step.

    While the body runs, a lock file beside ``final`` keeps a second run from writing there.

    Parameters
    ----------
    final : Path
        Where the results go.
    force : bool
        Replace ``final`` if it already holds results; otherwise refuse before any work.
    keep_existing : bool
        For caches, where any complete copy is as good as another: if ``final`` holds results
        when the body ends, or another process is writing it, keep that and drop the new copy.

    Raises
    ------
    OutputExistsError
        ``final`` holds results and neither ``force`` nor ``keep_existing`` is given, or another
        run is writing to it (raised on entry, before any work).
    """
    if final.exists() and not final.is_dir():
        raise OutputExistsError(f"{final} exists and is not a directory")
    final.parent.mkdir(parents=True, exist_ok=True)
    lock = try_lock(final)
    if lock is None and not keep_existing:
        raise OutputExistsError(f"another run is writing to {final} ({lock_path(final)})")
    try:
        if has_results(final) and not (force or keep_existing):
            raise OutputExistsError(
                f"{final} already holds results; choose another --out or pass --force to "
                "replace them"
            )
        staging = Path(
            tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".staging", dir=final.parent)
        )
        try:
            yield staging
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        if keep_existing and (lock is None or has_results(final)):
            shutil.rmtree(staging, ignore_errors=True)
            return
        publish(staging, final)
    finally:
        if lock is not None:
            lock.unlink(missing_ok=True)


def publish(staging: Path, final: Path) -> None:
    """Move ``staging`` to ``final``; an existing ``final`` is removed only after the move.

    Between the two renames ``final`` is briefly absent; a crash there leaves the old results
    complete at ``.<name>.old-<pid>`` beside it.
    """
    old: Path | None = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        if old.exists():
            shutil.rmtree(old)
        os.replace(final, old)
    os.replace(staging, final)
    fsync_directory(final.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def fsync_directory(directory: Path) -> None:
    """Make a rename in ``directory`` durable."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
