"""Who is writing: a process identity (host, PID, start time) that tells a live writer from a
dead one.

A writer's lock and its staging directories carry its :class:`Owner`. A later run may delete
what a dead owner left, and must not touch what a live one is writing. PIDs get reused, so the
process start time is part of the identity; results may sit on a file system shared by several
hosts (Dask workers), where only owners of this host can be judged.
"""

from __future__ import annotations

import json
import os
import re
import socket
from dataclasses import dataclass

HOST_UNSAFE = re.compile(r"[^A-Za-z0-9-]")
TOKEN = re.compile(r"(?P<host>[A-Za-z0-9-]+)~(?P<pid>\d+)~(?P<start>\d+)")
"""An owner in a file name: ``<host>~<pid>~<start ticks>`` (no dots, so names parse back)."""
TOKEN_TEXT = r"[A-Za-z0-9-]+~\d+~\d+"
""":data:`TOKEN` without its groups, to embed in other patterns."""


def this_host() -> str:
    """This machine's host name, reduced to letters, digits and ``-`` (file-name safe)."""
    return HOST_UNSAFE.sub("-", socket.gethostname()) or "localhost"


def process_start(pid: int) -> int | None:
    """Start time of process ``pid`` in clock ticks since boot; None if it is gone or a zombie.

    ``0`` means the process exists but its start time cannot be read on this system.
    """
    if pid <= 0:
        return None
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as handle:
            stat = handle.read()
    except FileNotFoundError:
        return None
    except OSError:
        return _start_without_proc(pid)
    # the command name is in parentheses and may itself contain spaces or parentheses
    fields = stat[stat.rfind(")") + 2 :].split()
    if not fields or fields[0] in ("Z", "X"):  # a zombie has finished: it writes nothing more
        return None
    return int(fields[19])


def _start_without_proc(pid: int) -> int | None:
    """Liveness where ``/proc`` is missing: ``os.kill(pid, 0)``, start time unknown (0)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return 0
    return 0


@dataclass(frozen=True)
class Owner:
    """A process that writes results.

    Attributes
    ----------
    host : str
        File-name-safe host name (:func:`this_host`).
    pid : int
    start : int
        Start time in clock ticks since boot (0 if unknown, e.g. a lock of an earlier version).
    """

    host: str
    pid: int
    start: int

    @classmethod
    def current(cls) -> Owner:
        """This process."""
        pid = os.getpid()
        return cls(this_host(), pid, process_start(pid) or 0)

    def token(self) -> str:
        """The owner as it appears in a staging directory's name."""
        return f"{self.host}~{self.pid}~{self.start}"

    @classmethod
    def from_token(cls, text: str) -> Owner | None:
        """Parse :meth:`token` (None if ``text`` is not one)."""
        match = TOKEN.fullmatch(text)
        if match is None:
            return None
        return cls(match["host"], int(match["pid"]), int(match["start"]))

    def to_json(self) -> str:
        """Lock-file content."""
        return json.dumps({"host": self.host, "pid": self.pid, "start": self.start}) + "\n"

    @classmethod
    def from_lock_text(cls, text: str) -> Owner | None:
        """Parse a lock file: this version's JSON, or an earlier version's bare PID (this host).

        None if the text is neither (e.g. empty: a lock being written).
        """
        text = text.strip()
        if text.isdigit():
            return cls(this_host(), int(text), 0)
        try:
            data = json.loads(text)
            return cls(str(data["host"]), int(data["pid"]), int(data["start"]))
        except (ValueError, KeyError, TypeError):
            return None

    def is_dead(self) -> bool:
        """True only when certain: same host, and no such process, a zombie, or a reused PID.

        An owner on another host is never judged dead (its PIDs mean nothing here).
        """
        if self.host != this_host():
            return False
        start = process_start(self.pid)
        if start is None:
            return True
        return bool(self.start and start and start != self.start)
