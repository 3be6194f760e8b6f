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
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def has_results(directory: Path) -> bool:
    """True when ``directory`` exists and is not empty."""
    return directory.is_dir() and any(directory.iterdir())


@contextmanager
def staged_directory(final: Path, *, force: bool = False) -> Iterator[Path]:
    """Yield an empty staging directory; on success it replaces ``final`` in one step.

    Parameters
    ----------
    final : Path
        Where the results go.
    force : bool
        Replace ``final`` if it already holds results; otherwise refuse before any work.

    Raises
    ------
    OutputExistsError
        ``final`` holds results and ``force`` is false (raised on entry, before any work).
    """
    if final.exists() and not final.is_dir():
        raise OutputExistsError(f"{final} exists and is not a directory")
    if has_results(final) and not force:
        raise OutputExistsError(
            f"{final} already holds results; choose another --out or pass --force to replace them"
        )
    final.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".staging", dir=final.parent))
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    old: Path | None = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        os.replace(final, old)
    os.replace(staging, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
