"""Progress of a sweep: a tqdm bar (runs done / total, ETA) on a terminal, a log line otherwise.

The log lines go to ``cosim.progress.sweep``, which the ``cosim`` command shows without ``-v``
(see :mod:`cosim.progress`): one line per finished run, with the remaining time estimated.
"""

from __future__ import annotations

import logging
import sys
import time
from types import TracebackType
from typing import Any

from cosim.progress import duration_text

logger = logging.getLogger("cosim.progress.sweep")


class SweepProgress:
    """Count finished runs; show a bar when ``bar`` is true, else log each one with an ETA.

    Parameters
    ----------
    total : int
        Runs to do in this invocation (finished runs skipped are not counted).
    bar : bool
        Draw a tqdm bar on stderr.
    """

    def __init__(self, total: int, *, bar: bool) -> None:
        self.total = total
        self.done = 0
        self._start = time.perf_counter()
        self._bar: Any = None
        if bar:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="run", file=sys.stderr, desc="sweep")

    def __enter__(self) -> SweepProgress:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._bar is not None:
            self._bar.close()

    def eta_s(self) -> float:
        """Remaining wall time at the mean pace so far (s); NaN before the first run."""
        if self.done == 0:
            return float("nan")
        elapsed_s = time.perf_counter() - self._start
        return elapsed_s / self.done * (self.total - self.done)

    def advance(self, name: str, ok: bool) -> None:
        """One run finished (``ok``) or failed."""
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix_str(name[:40], refresh=False)
        else:
            eta_s = self.eta_s()
            logger.info(
                "run %d/%d %s: %s (%s)",
                self.done,
                self.total,
                name,
                "done" if ok else "FAILED",
                "all done" if self.done == self.total else f"about {duration_text(eta_s)} left",
            )
