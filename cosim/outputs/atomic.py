"""Atomic writes: a reader sees the old content or the new one, never half of either.

A run writes into a staging directory next to its destination and publishes it with one
``os.replace``. An existing destination is replaced only if asked (``force``) and only if
cosim wrote everything in it (:mod:`cosim.outputs.ownership`); files cosim did not write are
never deleted.

Beside a destination ``NAME``, while a run writes it::

    .NAME.lock                          the writer's host, PID and start time (created atomically)
    .NAME.<host>~<pid>~<start>.<random>.staging   what it is writing
    .NAME.<host>~<pid>~<start>.old      the results being replaced (only during the swap)

A run killed by SIGKILL leaves these behind; the next writer of ``NAME`` removes those whose
owner is dead (same host only: on a shared file system another host's PIDs mean nothing) and
restores an ``.old`` whose swap did not finish.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

from cosim.errors import OutputDirectoryError, OutputExistsError
from cosim.outputs.owners import TOKEN_TEXT, Owner
from cosim.outputs.ownership import MARKER, describe_foreign, inspect_directory, marker_text

logger = logging.getLogger(__name__)

EMPTY_LOCK_GRACE_S = 10.0
"""An empty lock file is a writer between creating and filling it, unless older than this."""

LEFTOVER = re.compile(
    rf"\.(?P<final>.+?)\.(?:(?P<token>{TOKEN_TEXT})\.[A-Za-z0-9_]+\.staging"
    rf"|(?P<old_token>{TOKEN_TEXT})\.old"
    r"|(?P<legacy_random>[a-z0-9_]+)\.staging|old-(?P<legacy_pid>\d+))"
)
"""Staging and replaced directories beside a destination, this version's and earlier ones'."""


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


_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process's file-creation mask (read by setting and restoring it)."""
    with _UMASK_LOCK:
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


def destination(final: Path) -> Path:
    """``final`` made absolute (a symlink followed) and checked: it needs a name, and must not
    hold the current directory (replacing it would pull the directory out from under the shell).

    Raises
    ------
    OutputDirectoryError
        ``final`` is ``/``, the current directory or one of its parents, or not a directory.
    """
    absolute = Path(os.path.abspath(final))
    if absolute.is_symlink():  # replace what it points to, not the link (which would be left)
        absolute = absolute.resolve()
    if not absolute.name:
        raise OutputDirectoryError(f"{final}: cannot write results over the root directory")
    cwd = Path.cwd()
    if absolute == cwd or absolute in cwd.parents:
        raise OutputDirectoryError(
            f"{final}: cannot replace the current directory or one of its parents; "
            "choose a new subdirectory, e.g. --out results/NAME"
        )
    if absolute.exists() and not absolute.is_dir():
        raise OutputExistsError(f"{final} exists and is not a directory")
    return absolute


def holder(path: Path) -> Owner | None:
    """The live owner of lock ``path``; None when the lock is stale (its writer is dead)."""
    try:
        text = path.read_text(encoding="utf-8")
        age_s = time.time() - path.stat().st_mtime
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError):
        text, age_s = "", EMPTY_LOCK_GRACE_S
    owner = Owner.from_lock_text(text)
    if owner is None:  # empty or garbled: a writer between creating and filling it, or junk
        return Owner("", 0, 0) if age_s < EMPTY_LOCK_GRACE_S else None
    return None if owner.is_dead() else owner


def try_lock(final: Path) -> Path | None:
    """Take the writer's lock of ``final``; None if a live run (or another host's) holds it.

    The lock is written in full to a temporary file and linked into place, so no reader ever
    sees a half-written lock; a lock whose writer is dead is taken over.
    """
    path = lock_path(final)
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".lock-new", dir=final.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(Owner.current().to_json())
        os.chmod(tmp, 0o666 & ~current_umask())
        for _ in range(3):
            try:
                os.link(tmp, path)
                return path
            except FileExistsError:
                if holder(path) is not None:
                    return None
                logger.info("taking over the stale lock %s (its writer is gone)", path)
                path.unlink(missing_ok=True)
        return None
    finally:
        Path(tmp).unlink(missing_ok=True)


def busy_message(shown: Path, lock: Path) -> str:
    """Why ``shown`` cannot be written now, naming the lock's holder."""
    owner = holder(lock)
    who = f"PID {owner.pid} on {owner.host}" if owner is not None and owner.pid else "a writer"
    return (
        f"another run is writing to {shown} ({who}, lock {lock}); wait for it to finish, or "
        "delete the lock if no such run is alive"
    )


def remove_leftovers(directory: Path, final_name: str | None = None) -> int:
    """Remove what dead writers left in ``directory``; return how many entries.

    Staging directories of dead owners are deleted; an ``.old`` directory whose swap did not
    finish is put back when its destination is missing (the old results were complete), else
    deleted. Leftovers of earlier versions (no owner in the name) are removed too: the caller
    holds the destination's lock, so no live writer of this version owns them.

    Parameters
    ----------
    directory : Path
        Where the destinations are.
    final_name : str or None
        Only the leftovers of this destination (all destinations when None).
    """
    count = 0
    for entry in directory.iterdir() if directory.is_dir() else ():
        match = LEFTOVER.fullmatch(entry.name)
        if match is None or (final_name is not None and match["final"] != final_name):
            continue
        token = match["token"] or match["old_token"]
        owner = Owner.from_token(token) if token else None
        if owner is not None and not owner.is_dead():
            continue
        final = directory / match["final"]
        is_old = match["old_token"] is not None or match["legacy_pid"] is not None
        if is_old and not final.exists():
            os.replace(entry, final)
            logger.warning("restored %s from an interrupted replacement", final)
        else:
            shutil.rmtree(entry, ignore_errors=True)
            logger.info("removed %s, left by an interrupted run", entry)
        count += 1
    return count


def remove_stale_locks(directory: Path, *, legacy_too: bool = False) -> int:
    """Remove run locks (``.NAME.lock``) in ``directory`` whose writers are dead.

    ``legacy_too`` also removes locks of earlier versions (a bare PID, no start time), for a
    caller that knows no writer of that kind can be alive (a sweep holding its directory).
    """
    count = 0
    for lock in directory.glob(".*.lock"):
        try:
            legacy = lock.read_text(encoding="utf-8").strip().isdigit()
        except (OSError, UnicodeDecodeError):
            legacy = False
        if holder(lock) is None or (legacy_too and legacy):
            lock.unlink(missing_ok=True)
            count += 1
    return count


def check_replaceable(final: Path, *, force: bool) -> None:
    """Refuse, with a true reason, to write over ``final`` unless it may be replaced.

    Raises
    ------
    OutputExistsError
        ``final`` holds files cosim did not write (never replaced), or holds cosim results and
        ``force`` is not given.
    """
    if not final.is_dir():
        return
    found = inspect_directory(final)
    if found.kind == "empty":
        return
    if not found.replaceable:
        hint = (
            " (it looks like cosim results with files added: move those files away first)"
            if (final / "summary.json").is_file() or (final / MARKER).is_file()
            else ""
        )
        raise OutputExistsError(
            f"{final} holds files cosim did not write ({describe_foreign(final, found)}){hint}; "
            "--force replaces only results cosim wrote: choose another --out"
        )
    if not force:
        raise OutputExistsError(
            f"{final} already holds results cosim wrote; choose another --out or pass --force "
            "to replace them"
        )


def make_staging(final: Path) -> Path:
    """An empty staging directory beside ``final``, named after this process, mode per umask."""
    prefix = f".{final.name}.{Owner.current().token()}."
    staging = Path(tempfile.mkdtemp(prefix=prefix, suffix=".staging", dir=final.parent))
    os.chmod(staging, 0o777 & ~current_umask())  # mkdtemp makes 0700; results are for sharing
    return staging


@contextmanager
def staged_directory(
    final: Path, *, force: bool = False, keep_existing: bool = False, owned: bool = False
) -> Iterator[Path]:
    """Yield an empty staging directory; on success it replaces ``final`` in one step.

    While the body runs, a lock file beside ``final`` keeps a second run from writing there.
    On success the published directory holds :data:`~cosim.outputs.ownership.MARKER`, the
    signed list of what cosim wrote.

    Parameters
    ----------
    final : Path
        Where the results go.
    force : bool
        Replace ``final`` if it holds results cosim wrote; otherwise refuse before any work.
        Files cosim did not write are never replaced.
    keep_existing : bool
        For caches, where any complete copy is as good as another: if ``final`` holds results
        when the body ends, or another process is writing it, keep that and drop the new copy.
    owned : bool
        ``final`` is a place only cosim writes (an entry of the model cache, named by its
        key): with ``force`` it is replaced whatever it holds, e.g. to rebuild a corrupt entry.

    Raises
    ------
    OutputExistsError
        ``final`` holds results and neither ``force`` nor ``keep_existing`` is given, holds
        files cosim did not write, or another run is writing to it (raised on entry).
    OutputDirectoryError
        ``final`` has no name, is the current directory, or cannot be created.
    """
    shown = final
    final = destination(final)
    lock: Path | None = None
    staging: Path | None = None
    # Signals are held until the lock and the staging directory exist and the clean-up that
    # removes them is armed: an interrupt in between would leave them behind.
    holding = signals_deferred()
    holding.__enter__()
    held = True
    try:
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            lock = try_lock(final)
        except OSError as exc:
            raise OutputDirectoryError(f"{shown}: cannot write there ({exc.strerror})") from None
        if lock is None and not keep_existing:
            raise OutputExistsError(busy_message(shown, lock_path(final)))
        if lock is not None:
            remove_leftovers(final.parent, final.name)
        if not keep_existing and not (owned and force):
            check_replaceable(final, force=force)
        try:
            staging = make_staging(final)
        except OSError as exc:
            raise OutputDirectoryError(f"{shown}: cannot write there ({exc.strerror})") from None
        held = False
        holding.__exit__(None, None, None)  # a signal held so far is raised here
        yield staging
        if keep_existing and (lock is None or has_results(final)):
            shutil.rmtree(staging, ignore_errors=True)
            return
        atomic_write_text(staging / MARKER, marker_text(staging))
        with signals_deferred():
            publish(staging, final)
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        if lock is not None:
            lock.unlink(missing_ok=True)
        if held:
            holding.__exit__(None, None, None)


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends (they are delivered right after), so an
    interrupt never falls between the two renames of :func:`publish`.

    Python runs signal handlers only in the main thread, so only the main thread can be
    interrupted there; elsewhere the block runs as it is. (Masking the signal would not do:
    the kernel hands a process's signal to any thread that does not mask it.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        caught.append(signum)

    previous = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    held = {signum: old for signum, old in previous.items() if old is not None}
    for signum in held:
        signal.signal(signum, hold)
    try:
        yield
    finally:
        for signum, old in held.items():
            signal.signal(signum, old)
        for number in caught:
            signal.raise_signal(number)  # now handled as it would have been


def publish(staging: Path, final: Path) -> None:
    """Move ``staging`` to ``final``; an existing ``final`` is removed only after the move.

    Between the two renames ``final`` is briefly absent; a crash there leaves the old results
    complete at ``.<name>.<owner>.old`` beside it, which the next writer puts back.
    """
    old: Path | None = None
    if final.exists():
        old = final.with_name(f".{final.name}.{Owner.current().token()}.old")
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
