"""Telling the user what a long step is doing: a bar on a terminal, a log line otherwise.

Messages go to the ``cosim.progress`` logger (and its children); the ``cosim`` command shows
them at INFO without ``-v``, so a run that is not on a terminal (CI, a pipe, a log file) still
says what it is doing. Bars are drawn only on a terminal and only in the main process (a pool
worker's bar would garble the parent's).
"""

from __future__ import annotations

import logging
import multiprocessing
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

logger = logging.getLogger("cosim.progress")

REFRESH_S = 0.5
"""Wall time between two updates of a bar (s)."""


def bars_wanted() -> bool:
    """True on a terminal in the main process."""
    return sys.stderr.isatty() and multiprocessing.parent_process() is None


def duration_text(seconds: float) -> str:
    """``"45 s"``, ``"3.2 min"`` or ``"1.5 h"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


@contextmanager
def activity(description: str, *, bar: bool | None = None) -> Iterator[None]:
    """Announce a step of unknown length: an elapsed-time bar on a terminal, else log lines.

    Parameters
    ----------
    description : str
        What is happening, e.g. ``"training the awareness models from perimeter_monitoring.toml"``.
    bar : bool, optional
        Draw the bar; default :func:`bars_wanted`.
    """
    start = time.perf_counter()
    if not (bars_wanted() if bar is None else bar):
        logger.info("%s ...", description)
        yield
        logger.info("%s: done in %s", description, duration_text(time.perf_counter() - start))
        return
    from tqdm import tqdm

    stop = threading.Event()
    with tqdm(total=None, desc=description, file=sys.stderr, bar_format="{desc}: {elapsed}") as tq:

        def tick() -> None:
            while not stop.wait(REFRESH_S):
                tq.refresh()

        ticker = threading.Thread(target=tick, daemon=True)
        ticker.start()
        try:
            yield
        finally:
            stop.set()
            ticker.join()


def run_in_chunks(
    advance_to: Callable[[float], None],
    start_s: float,
    end_s: float,
    report: Callable[[float, float], None],
    *,
    refresh_s: float = REFRESH_S,
) -> None:
    """Advance a simulation to ``end_s`` in chunks of about ``refresh_s`` of wall time each.

    The chunk length in simulated time adapts to the pace measured on the previous chunk
    (at most ×4 per chunk, so a sudden slow phase is caught quickly).

    Parameters
    ----------
    advance_to : callable
        Runs the simulation until the given simulated time (s), strictly after the current one.
    start_s, end_s : float
        Current and final simulated time (s).
    report : callable
        Called after each chunk with the simulated time reached (s) and the wall time since the
        start (s).
    refresh_s : float
        Target wall time per chunk (s).
    """
    began = time.perf_counter()
    now_s = start_s
    step_s = max((end_s - start_s) / 10_000, 1e-9)
    while now_s < end_s:
        target_s = min(end_s, now_s + step_s)
        if end_s - target_s < 1e-9 * max(1.0, end_s):
            target_s = end_s
        chunk_start = time.perf_counter()
        advance_to(target_s)
        spent_s = time.perf_counter() - chunk_start
        now_s = target_s
        report(now_s, time.perf_counter() - began)
        factor = refresh_s / spent_s if spent_s > 0 else 4.0
        step_s *= min(4.0, max(0.25, factor))


class RunLog:
    """Progress of one run off a terminal: an early estimate of its length, then every quarter.

    Log lines on ``cosim.progress.run`` (shown by the ``cosim`` command without ``-v``).

    Parameters
    ----------
    name : str
        The scenario's name.
    duration_s : float
        Simulated seconds of the run.
    estimate_after_s : float
        Wall time after which the estimate is logged once (s), if the run looks long.
    long_s : float
        Only a run estimated to take more wall time than this (s) logs anything.
    """

    def __init__(
        self, name: str, duration_s: float, *, estimate_after_s: float = 3.0, long_s: float = 30.0
    ) -> None:
        self.name = name
        self.duration_s = duration_s
        self.estimate_after_s = estimate_after_s
        self.long_s = long_s
        self.long: bool | None = None
        self.quarter = 0
        self._log = logging.getLogger("cosim.progress.run")

    def __call__(self, now_s: float, wall_s: float) -> None:
        """Log the estimate once it is known, then each quarter of the run reached."""
        if self.long is None:
            if wall_s < self.estimate_after_s or now_s <= 0:
                return
            total_s = wall_s * self.duration_s / now_s
            self.long = total_s > self.long_s
            if self.long:
                self._log.info(
                    "%s: %g s simulated will take about %s of wall time at the pace so far",
                    self.name,
                    self.duration_s,
                    duration_text(total_s),
                )
        quarter = int(4 * now_s / self.duration_s) if self.duration_s > 0 else 4
        if self.long and quarter > self.quarter:
            self.quarter = quarter
            if quarter < 4:
                self._log.info(
                    "%s: %d %% simulated after %s", self.name, 25 * quarter, duration_text(wall_s)
                )

    def close(self) -> None:
        """Nothing to finish (the run's end is reported by its caller)."""


class RunBar:
    """The progress bar of one run, in simulated seconds, with an early estimate of its length.

    Parameters
    ----------
    name : str
        The scenario's name (the bar's label).
    duration_s : float
        Simulated seconds of the run.
    estimate_after_s : float
        Wall time after which the estimate is printed once (s), if the run looks long.
    long_s : float
        A run estimated to take more wall time than this (s) gets the estimate line.
    """

    def __init__(
        self, name: str, duration_s: float, *, estimate_after_s: float = 3.0, long_s: float = 30.0
    ) -> None:
        from tqdm import tqdm

        self.name = name
        self.duration_s = duration_s
        self.estimate_after_s = estimate_after_s
        self.long_s = long_s
        self.estimated = False
        self._bar: Any = tqdm(
            total=duration_s,
            unit="sim s",
            file=sys.stderr,
            desc=name,
            bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]",
        )

    def __call__(self, now_s: float, wall_s: float) -> None:
        """Show the simulated time ``now_s`` reached after ``wall_s`` of wall time."""
        self._bar.update(now_s - self._bar.n)
        if self.estimated or wall_s < self.estimate_after_s or now_s <= 0:
            return
        self.estimated = True
        total_s = wall_s * self.duration_s / now_s
        if total_s > self.long_s:
            self._bar.write(
                f"{self.name}: {self.duration_s:g} s simulated will take about "
                f"{duration_text(total_s)} of wall time at the pace so far",
                file=sys.stderr,
            )

    def close(self) -> None:
        """Finish the bar."""
        self._bar.close()
