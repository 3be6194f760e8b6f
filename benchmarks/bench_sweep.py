"""Sweep speed: 2 workers vs 1 on a small grid, Dask overhead per task, the paper grid.

Usage::

    python benchmarks/bench_sweep.py            # speed-up and Dask overhead (~2 min)
    python benchmarks/bench_sweep.py --paper    # also the full paper grid on 2 workers (~4 min)

Prints Markdown tables (pasted into docs/perf/sweep.md). Each measurement runs into a fresh
temporary directory, so nothing is skipped as already finished.
"""

from __future__ import annotations

import argparse
import logging
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.sweep import expand, load_sweep, run_plan  # noqa: E402
from cosim.sweep.executors import (  # noqa: E402
    DaskExecutor,
    Executor,
    PoolExecutor,
    SerialExecutor,
)

SMALL = ROOT / "scenarios" / "sweep_smoke.toml"
PAPER = ROOT / "scenarios" / "paper_tables.toml"
SUBGRID = f"""
[sweep]
name = "paper_subgrid"
base = "{ROOT / "scenarios" / "emergency_stop.toml"}"
seeds = 2
[fixed]
radio.tx_power_dbm = 4.0
[grid]
channel.k_factor = [0, 3]
radio.data_rate_mbps = [18, 27]
"""
"""The paper's runs (180 s, 200 particles) on a 2 x 2 grid x 2 seeds: 8 runs."""


def noop(value: int) -> int:
    """A trivial task: what an executor costs per task, without any work."""
    return value


def timed_sweep(path: Path | str, make: Callable[[], Executor]) -> tuple[float, int]:
    """Wall time (s) of a whole sweep (start-up, runs, tables, figures) and its run count.

    ``path`` is a sweep file, or the text of one.
    """
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        if isinstance(path, str):
            (Path(tmp) / "sweep.toml").write_text(path, encoding="utf-8")
            path = Path(tmp) / "sweep.toml"
        plan = expand(load_sweep(path))
        start = time.perf_counter()
        result = run_plan(plan, Path(tmp) / "out", make())
        return time.perf_counter() - start, result.ran


def per_task_overhead(make: Callable[[], Executor], tasks: int) -> tuple[float, float]:
    """(start-up s, wall s per trivial task) of an executor with warm workers.

    Start-up is the time to the first results of a warm-up batch (two tasks per worker), which
    makes every worker process start; the per-task time is measured after it.
    """
    start = time.perf_counter()
    with make() as executor:
        warm = list(range(2 * executor.workers))
        sum(1 for _ in executor.map_unordered(noop, warm))
        ready = time.perf_counter()
        done = sum(1 for _ in executor.map_unordered(noop, list(range(tasks))))
        end = time.perf_counter()
    if done != tasks:
        raise RuntimeError(f"expected {tasks} results, got {done}")
    return ready - start, (end - ready) / tasks


def side_by_side(sweep: Path | str, repeat: int) -> tuple[float, float, int]:
    """Best-of-``repeat`` wall (s) serial and on a pool of 2, interleaved; and the run count.

    Interleaving and taking the minimum keeps other users' load on the shared machine out of
    the ratio as far as possible.
    """
    serial, pool, runs = [], [], 0
    for _ in range(repeat):
        wall_s, runs = timed_sweep(sweep, SerialExecutor)
        serial.append(wall_s)
        pool.append(timed_sweep(sweep, lambda: PoolExecutor(2))[0])
    return min(serial), min(pool), runs


def main() -> None:
    """Run the measurements and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--paper", action="store_true", help="also time the full paper grid")
    parser.add_argument("--tasks", type=int, default=400, help="trivial tasks per executor")
    parser.add_argument("--repeat", type=int, default=2, help="repeats (best is reported)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger("distributed").setLevel(logging.WARNING)

    print(f"## Speed-up of 2 workers over 1 (side by side, best of {args.repeat})\n")
    print("| sweep | runs | serial wall s | pool (2) wall s | s per run serial | speed-up |")
    print("|---|---|---|---|---|---|")
    for title, sweep in (
        ("paper runs (180 s, 200 particles), 2 K x 2 rates x 2 seeds", SUBGRID),
        ("sweep_smoke.toml (30 s, 40 particles)", SMALL),
    ):
        serial_s, pool_s, runs = side_by_side(sweep, args.repeat)
        print(
            f"| {title} | {runs} | {serial_s:.1f} | {pool_s:.1f} | {serial_s / runs:.2f} | "
            f"{serial_s / pool_s:.2f} |"
        )

    print(f"\n## Executor overhead per task ({args.tasks} trivial tasks, 2 warm workers)\n")
    print("| executor | start-up s | ms per task |")
    print("|---|---|---|")
    for name, make in (
        ("serial", SerialExecutor),
        ("pool (forkserver)", lambda: PoolExecutor(2)),
        ("Dask LocalCluster", lambda: DaskExecutor("local", 2)),
    ):
        startup_s, per_task_s = per_task_overhead(make, args.tasks)
        print(f"| {name} | {startup_s:.2f} | {per_task_s * 1e3:.3f} |")

    pool_s = min(timed_sweep(SMALL, lambda: PoolExecutor(2))[0] for _ in range(args.repeat))
    dask_s = min(
        timed_sweep(SMALL, lambda: DaskExecutor("local", 2))[0] for _ in range(args.repeat)
    )
    print(
        f"\nsweep_smoke.toml (12 runs), whole sweep with 2 workers, best of {args.repeat}: "
        f"pool {pool_s:.1f} s, Dask LocalCluster {dask_s:.1f} s."
    )

    if args.paper:
        serial_s, paper_runs = timed_sweep(PAPER, SerialExecutor)
        paper_s, _ = timed_sweep(PAPER, lambda: PoolExecutor(2))
        print("\n## Paper grid (scenarios/paper_tables.toml), serial and pool of 2, side by side\n")
        print(
            f"{paper_runs} runs: serial {serial_s:.0f} s, pool of 2 {paper_s:.0f} s "
            f"({paper_s / paper_runs:.2f} s per run), speed-up {serial_s / paper_s:.2f}."
        )


if __name__ == "__main__":
    main()
