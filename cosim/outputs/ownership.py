"""Which files cosim wrote: a signed list in every directory it publishes, so that ``--force``
replaces only cosim's own results and never a user's files.

Every directory published by :func:`cosim.outputs.atomic.staged_directory` holds
:data:`MARKER`, listing each file with its size and SHA-256 and a signature over that list.
Directories written by earlier versions (no marker) are recognised by their exact file set
(:data:`LEGACY_RUN_FILES`, or a model set's ``manifest.json`` and its ``<vehicle>.npz`` files).
Anything else — a file not listed, a listed file since changed, a directory cosim never
writes — is the user's.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cosim

MARKER = ".cosim-files.json"
"""The list of files cosim wrote into a published directory (itself not listed)."""

FORMAT = 1
SIGNATURE_PREFIX = b"cosim-files-v1\n"

LEGACY_RUN_FILES = frozenset(
    {
        "scenario.toml",
        "samples.csv",
        "frames.csv",
        "transmissions.csv",
        "summary.json",
        "distance.png",
        "delay.png",
        "rx_power.png",
        "awareness.csv",
        "roc.csv",
        "abnormality.png",
        "roc.png",
    }
)
"""Every file ``cosim run`` wrote before directories were marked (0.1.0 and earlier)."""

LEGACY_RUN_REQUIRED = frozenset({"scenario.toml", "summary.json"})


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes (read in 1 MiB blocks)."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def relative_files(directory: Path) -> tuple[list[str], list[str]]:
    """Files (and symlinks) below ``directory`` and its empty directories, as POSIX paths."""
    files: list[str] = []
    empty: list[str] = []
    for root, dirs, names in os.walk(directory):
        here = Path(root)
        rel = here.relative_to(directory)
        files.extend((rel / name).as_posix() for name in names)
        for name in list(dirs):
            if (here / name).is_symlink():  # os.walk lists a link to a directory as a directory
                files.append((rel / name).as_posix())
                dirs.remove(name)
        if not dirs and not names and here != directory:
            empty.append(rel.as_posix())
    return sorted(files), sorted(empty)


def signature(files: dict[str, dict[str, Any]]) -> str:
    """SHA-256 over the canonical list of files (detects a marker edited or copied by hand)."""
    text = json.dumps({"format": FORMAT, "files": files}, sort_keys=True)
    return hashlib.sha256(SIGNATURE_PREFIX + text.encode("utf-8")).hexdigest()


def marker_text(directory: Path) -> str:
    """The marker content for the files now in ``directory`` (deterministic: no times, PIDs)."""
    names, _ = relative_files(directory)
    files = {
        name: {"bytes": (directory / name).stat().st_size, "sha256": file_digest(directory / name)}
        for name in names
        if name != MARKER
    }
    content = {
        "written_by": "cosim",
        "cosim_version": cosim.__version__,
        "format": FORMAT,
        "files": files,
        "signature": signature(files),
    }
    return json.dumps(content, indent=2, sort_keys=True) + "\n"


@dataclass(frozen=True)
class Inspection:
    """What a directory holds, as far as replacing it goes.

    Attributes
    ----------
    kind : str
        ``"empty"``, ``"cosim"`` (marked), ``"legacy"`` (an earlier version's exact file set) or
        ``"foreign"``.
    foreign : list of str
        Entries cosim did not write (relative paths).
    changed : list of str
        Files cosim wrote that have been modified since.
    """

    kind: str
    foreign: list[str] = field(default_factory=list)
    changed: list[str] = field(default_factory=list)

    @property
    def replaceable(self) -> bool:
        """Whether every entry is cosim's, unchanged."""
        return self.kind in ("empty", "cosim", "legacy")


def read_marker(directory: Path) -> dict[str, dict[str, Any]] | None:
    """The files a valid marker lists, or None (no marker, unreadable, or a bad signature)."""
    try:
        content = json.loads((directory / MARKER).read_text(encoding="utf-8"))
        files = content["files"]
        valid = (
            content.get("written_by") == "cosim"
            and isinstance(files, dict)
            and content.get("signature") == signature(files)
        )
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    return files if valid else None


def inspect_directory(directory: Path) -> Inspection:
    """Classify ``directory`` (which exists): may ``--force`` replace it?

    Only a marked directory is walked in depth; any other is judged by its top level (so that
    ``--out ~`` does not walk a home directory): its subdirectories are named, not listed.
    """
    top = sorted(directory.iterdir())
    if not top:
        return Inspection("empty")
    listed = read_marker(directory)
    if listed is not None:
        names, empty = relative_files(directory)
        foreign = sorted(
            [n for n in names if n != MARKER and n not in listed] + [f"{d}/" for d in empty]
        )
        changed = [n for n in names if n in listed and not same_file(directory / n, listed[n])]
        kind = "cosim" if not foreign and not changed else "foreign"
        return Inspection(kind, foreign, changed)
    shown = [f"{p.name}/" if p.is_dir() and not p.is_symlink() else p.name for p in top]
    files = [p.name for p in top if p.is_file() and not p.is_symlink()]
    if len(files) == len(top) and (
        is_legacy_run(directory, files) or is_legacy_models(directory, files)
    ):
        return Inspection("legacy")
    return Inspection("foreign", shown)


def same_file(path: Path, entry: dict[str, Any]) -> bool:
    """Whether ``path`` still has the size and digest the marker lists."""
    try:
        if path.is_symlink() or path.stat().st_size != entry.get("bytes"):
            return False
        return file_digest(path) == entry.get("sha256")
    except OSError:
        return False


def is_legacy_run(directory: Path, names: list[str]) -> bool:
    """A run directory of an earlier version: only its known files, and a real summary."""
    if not set(names) <= LEGACY_RUN_FILES or not LEGACY_RUN_REQUIRED <= set(names):
        return False
    try:
        summary = json.loads((directory / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and {"scenario", "seed", "links"} <= set(summary)


def is_legacy_models(directory: Path, names: list[str]) -> bool:
    """A model set of an earlier version: ``manifest.json`` and exactly its ``<vehicle>.npz``."""
    try:
        manifest = json.loads((directory / "manifest.json").read_text(encoding="utf-8"))
        vehicles = {f"{v}.npz" for v in manifest["vehicles"]}
        if "format_version" not in manifest:
            return False
    except (OSError, ValueError, KeyError, TypeError):
        return False
    return set(names) == {"manifest.json", *vehicles}


def describe_foreign(directory: Path, inspection: Inspection, limit: int = 4) -> str:
    """One clause naming what is the user's, e.g. ``"thesis.tex, notes/ (changed: roc.csv)"``."""
    parts = []
    if inspection.foreign:
        shown = ", ".join(inspection.foreign[:limit])
        more = len(inspection.foreign) - limit
        parts.append(shown + (f" and {more} more" if more > 0 else ""))
    if inspection.changed:
        parts.append("changed since cosim wrote them: " + ", ".join(inspection.changed[:limit]))
    return "; ".join(parts) or str(directory)
