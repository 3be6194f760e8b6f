"""Cost per reception row of the streamed frame log (CSV, Parquet) and of the run's aggregates.

Feeds ``FRAMES`` synthetic frames of ``RECEIVERS`` receivers each (the medium's calls, without
the medium) through one subscriber and reports the best of ``REPEATS`` times per row (the
synthetic rows repeat, so their file sizes mean nothing: docs/outputs.md has sizes from runs).
Run from the repository root: ``PYTHONPATH=. python benchmarks/bench_outputs.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from cosim.net.frames import Frame
from cosim.outputs.aggregates import RunAggregates
from cosim.outputs.frame_log import FRAME_FILE_COLUMNS, RECEPTION_FILE_COLUMNS, FrameLog
from cosim.outputs.table_io import open_writer

FRAMES = 4000
RECEIVERS = 49
REPEATS = 3


def feed(subscriber: FrameLog | RunAggregates) -> float:
    """Seconds to pass every frame and its receivers to ``subscriber`` and finish it."""
    rng = np.random.default_rng(0)
    arrays = (
        np.arange(RECEIVERS, dtype=np.intp),
        rng.uniform(0.0, 1.0, RECEIVERS),
        np.zeros(RECEIVERS, dtype=np.int8),
        rng.uniform(0.0, 900.0, RECEIVERS),
        rng.normal(-80.0, 5.0, RECEIVERS),
        np.full(RECEIVERS, np.inf),
    )
    start = time.perf_counter()
    for i in range(FRAMES):
        frame = Frame(i, i % 50, 74, 6.0, None, i * 1e-3, i * 1e-3, i * 1e-3 + 3e-4, -1)
        subscriber.on_frame(frame)
        subscriber.on_receptions(frame, *arrays)
    subscriber.finish()
    if isinstance(subscriber, RunAggregates):
        subscriber.links([str(i) for i in range(50)])
    return time.perf_counter() - start


def log_cost(fmt: str) -> float:
    """µs per row of a frame log written as ``fmt``."""
    best = float("inf")
    for _ in range(REPEATS):
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            copy = d / "frames.raw" if fmt == "csv" else None
            log = FrameLog(
                False,
                receptions=open_writer(d, "frames", fmt, RECEPTION_FILE_COLUMNS, copy),
                transmissions=open_writer(d, "transmissions", fmt, FRAME_FILE_COLUMNS),
            )
            best = min(best, feed(log))
    return best / (FRAMES * RECEIVERS) * 1e6


def aggregates_cost(exact: bool) -> float:
    """µs per row of the run's aggregates (exact delays, or histograms)."""
    rows = FRAMES * RECEIVERS
    return min(feed(RunAggregates(25.0, exact_delays=exact)) for _ in range(REPEATS)) / rows * 1e6


def main() -> None:
    """Print the table."""
    import pyarrow as pa

    pa.array(["warm", "up"]).dictionary_encode()  # lazy pyarrow modules, outside the timing
    log_cost("parquet")
    print("| what | µs per reception row |")
    print("|---|---|")
    for fmt in ("csv", "parquet"):
        print(f"| frame log, {fmt} | {log_cost(fmt):.2f} |")
    for exact in (True, False):
        name = "exact delays" if exact else "delay histograms"
        print(f"| aggregates, {name} | {aggregates_cost(exact):.2f} |")


if __name__ == "__main__":
    main()
