"""Executors: run independent tasks serially, on a local process pool, or on Dask distributed.

Each executor is a context manager whose :meth:`map_unordered` yields ``(index, outcome)`` as
tasks finish, in completion order; ``outcome`` is the task's return value or the exception it
raised (so one failing run does not stop the others). Leaving the context on an error cancels
the tasks not started and waits for the ones in flight, which publish their results atomically
or not at all. Leaving it on SIGINT or SIGTERM (``KeyboardInterrupt``) also stops the workers:
each unwinds the run it is in (deleting its staging directory) and exits, so no worker goes on
with queued runs after the sweep has stopped.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import re
import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from types import FrameType, TracebackType
from typing import Any, Protocol, TypeVar

from cosim.errors import CosimError, Interrupted

logger = logging.getLogger(__name__)

T = TypeVar("T")
R = TypeVar("R")
Outcome = tuple[int, Any]


DASK_ADDRESS = re.compile(r"(tcp|tls|ucx|inproc)://[^\s/:]+(:\d+)?")
"""A Dask scheduler address: scheme://host[:port]."""


class ExecutorError(CosimError):
    """An executor could not be started (e.g. Dask is not installed or unreachable)."""


class Executor(Protocol):
    """What :func:`cosim.sweep.execute.execute_plan` needs from an executor."""

    name: str
    workers: int

    def __enter__(self) -> Executor: ...

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None: ...

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T]
    ) -> Iterator[tuple[int, R | Exception]]: ...


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class SerialExecutor:
    """Run tasks one after the other in this process (``--workers 1``)."""

    name = "serial"
    workers = 1

    def __enter__(self) -> SerialExecutor:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        return None

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T]
    ) -> Iterator[tuple[int, R | Exception]]:
        """Yield ``(i, fn(items[i]))`` in order (or the exception it raised)."""
        for i, item in enumerate(items):
            try:
                yield i, fn(item)
            except Exception as exc:  # reported per task; KeyboardInterrupt still stops us
                yield i, exc


WORKER_STOP_S = 10.0
"""How long a stopped pool worker may take to unwind its run before it is killed (s)."""


def worker_signals() -> None:
    """Pool worker initializer: SIGINT and SIGTERM end the worker, unwinding a run first."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_worker_signal)


def on_worker_signal(signum: int, frame: FrameType | None) -> None:
    """Raise :class:`Interrupted` inside a task (so its ``finally`` clauses run), else exit.

    Whether a task is running is read from the interrupted stack (a frame of :func:`guarded`),
    not from a flag, so the handler keeps no state of its own. Further signals are ignored
    from then on: on a terminal's Ctrl-C the worker gets SIGINT from the terminal and SIGTERM
    from the stopping pool, and the second must not cut the first's clean-up short.
    """
    for held in (signal.SIGINT, signal.SIGTERM):
        # a Python no-op, not SIG_IGN: a signal already pending would be reported as "ignored
        # due to race condition" if its handler were no longer a function
        signal.signal(held, ignore_signal)
    while frame is not None:
        if frame.f_code is guarded.__code__:
            raise Interrupted(signum)
        frame = frame.f_back
    os._exit(128 + signum)


def ignore_signal(signum: int, frame: FrameType | None) -> None:
    """A signal handler that does nothing."""


def guarded(fn: Callable[[T], R], item: T) -> R:
    """Run one task in a pool worker; after an interrupt has unwound it, end the worker.

    Without this the pool's worker loop would report the interrupt as the task's error and
    take the next queued task.
    """
    try:
        return fn(item)
    except Interrupted as exc:
        os._exit(128 + exc.signum)


class PoolExecutor:
    """A local process pool (``concurrent.futures``) with the ``forkserver`` start method.

    ``forkserver`` children start from a clean interpreter (no copied SimPy or matplotlib
    state, no inherited threads), yet start faster than ``spawn``.

    Parameters
    ----------
    workers : int
        Worker processes (≥ 1).
    """

    name = "pool"

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ExecutorError(f"expected ≥ 1 worker, got {workers}")
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> PoolExecutor:
        method = (
            "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
        )
        self._pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context(method),
            initializer=worker_signals,
        )
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._pool is None:
            return
        if isinstance(exc, KeyboardInterrupt):
            self.stop_workers()
        # Otherwise runs in flight finish (and publish whole); those not started are dropped.
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None

    def stop_workers(self) -> None:
        """SIGTERM every worker, wait for them to unwind their runs, kill any that hang."""
        # ProcessPoolExecutor has no public way to stop its workers; its pid → process map is
        # the one handle on them (stable since Python 3.2).
        handles = list((getattr(self._pool, "_processes", None) or {}).values())
        for process in handles:
            if process.is_alive():
                process.terminate()
        for process in handles:
            process.join(WORKER_STOP_S)
            if process.is_alive():
                logger.warning(
                    "worker %s did not stop in %.0f s: killed", process.pid, WORKER_STOP_S
                )
                process.kill()
                process.join()

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T]
    ) -> Iterator[tuple[int, R | Exception]]:
        """Submit every item; yield ``(i, result or exception)`` as they complete."""
        if self._pool is None:
            raise ExecutorError("use the executor as a context manager (with ... as executor)")
        futures: dict[Future[R], int] = {
            self._pool.submit(guarded, fn, item): i for i, item in enumerate(items)
        }
        for future in as_completed(futures):
            error = future.exception()
            yield futures[future], (error if isinstance(error, Exception) else future.result())


class DaskExecutor:
    """Dask distributed: a running scheduler (``tcp://host:8786``) or a ``LocalCluster``.

    Parameters
    ----------
    address : str
        Scheduler address, or ``"local"`` to start a ``LocalCluster`` of ``workers`` processes
        (one thread each). Remote workers must import ``cosim`` and see the same file system.
    workers : int
        Worker processes of a local cluster (ignored for a remote scheduler).
    connect_timeout_s : float
        How long to try reaching a remote scheduler (s).
    """

    name = "dask"

    def __init__(self, address: str, workers: int, connect_timeout_s: float = 10.0) -> None:
        self.address = address
        self.workers = workers
        self.connect_timeout_s = connect_timeout_s
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> DaskExecutor:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError(
                'Dask is not installed: pip install "dask[distributed]" (cosim[distributed])'
            ) from None
        verbose = logging.getLogger("cosim").getEffectiveLevel() <= logging.INFO
        if not verbose:  # set here: importing distributed resets its loggers to INFO
            # its warnings and errors are about its own housekeeping (a slow worker killed on
            # close, keys "forgotten" while an interrupted sweep cancels its futures); a run that
            # fails reaches cosim through its future and is reported there
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
        try:
            if self.address == "local":
                self._cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",  # a free port: 8787 may be taken
                    # the workers' own logs (e.g. a heartbeat failing while the cluster closes
                    # on Ctrl-C); a task's error comes back through its future either way
                    silence_logs=logging.WARNING if verbose else logging.CRITICAL,
                )
                self._client = Client(self._cluster)
            else:
                self._client = Client(self.address, timeout=f"{self.connect_timeout_s}s")
                self.workers = len(self._client.scheduler_info().get("workers", {})) or 1
        except (OSError, ValueError) as exc:
            self.close()
            raise ExecutorError(f"cannot reach the Dask scheduler {self.address}: {exc}") from None
        logger.info("Dask client %s with %d workers", self._client, self.workers)
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def close(self) -> None:
        """Close the client and the local cluster (if we started one)."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def map_unordered(
        self, fn: Callable[[T], R], items: Sequence[T]
    ) -> Iterator[tuple[int, R | Exception]]:
        """Submit every item as its own task; yield ``(i, result or exception)`` as they finish."""
        from distributed import as_completed as dask_completed

        if self._client is None:
            raise ExecutorError("use the executor as a context manager (with ... as executor)")
        futures = self._client.map(fn, list(items), pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in dask_completed(futures):
                try:
                    outcome: R | Exception = future.result()
                except Exception as exc:  # a task's error, or a cancelled or lost future
                    outcome = exc
                yield index[future.key], outcome
        finally:
            self._client.cancel(futures)


def make_executor(workers: int | None = None, dask_address: str | None = None) -> Executor:
    """The executor the CLI options ask for.

    Parameters
    ----------
    workers : int or None
        ``1`` → serial; ``N`` → a pool of N processes (or N Dask local workers); ``None`` → all
        cores.
    dask_address : str or None
        ``"tcp://host:8786"`` or ``"local"`` for Dask; ``None`` for the local pool.
    """
    count = default_workers() if workers is None else workers
    if count < 1:
        raise ExecutorError(f"--workers: expected ≥ 1, got {count}")
    if dask_address is not None:
        if dask_address != "local" and not DASK_ADDRESS.fullmatch(dask_address):
            raise ExecutorError(
                f"--dask: expected 'local' or a scheduler address such as tcp://host:8786, "
                f"got {dask_address!r}"
            )
        return DaskExecutor(dask_address, count)
    if count == 1:
        return SerialExecutor()
    return PoolExecutor(count)
