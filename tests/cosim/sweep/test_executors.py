"""The same sweep gives byte-identical runs and tables serially, on a process pool and on Dask."""

from __future__ import annotations

import json
from pathlib import Path

from sweep_files import summaries

from cosim.sweep import SweepResult, expand, load_sweep, run_plan
from cosim.sweep.executors import DaskExecutor, PoolExecutor


def test_serial_sweep_is_complete_and_aggregated(serial_sweep: SweepResult) -> None:
    out = serial_sweep.out_dir
    plan = serial_sweep.plan
    assert serial_sweep.ran == 8 and serial_sweep.skipped == 0
    assert sorted(summaries(out)) == sorted(r.dir_name for r in plan.runs)
    manifest = json.loads((out / "manifest.json").read_text())
    assert [r["overrides"] for r in manifest["runs"]] == [list(r.overrides) for r in plan.runs]
    for run in plan.runs:
        summary = json.loads((out / "runs" / run.dir_name / "summary.json").read_text())
        assert summary["seed"] == run.seed
        assert summary["data_rate_mbps"] == float(run.config.value("radio.data_rate_mbps"))
        assert {"auc", "acc"} <= set(summary["detection"][0])
    for name in (
        "aggregate.csv",
        "tables.md",
        "table_loss.csv",
        "table_roc_18mbps.csv",
        "roc_curves.png",
        "loss_vs_k.png",
        "auc_vs_k.png",
    ):
        assert (out / name).is_file(), name
    # each configuration aggregates exactly its two seeds
    assert all(s.metrics["packet_loss_ratio"].n == 2 for s in serial_sweep.stats)


def test_pool_and_dask_give_identical_runs(
    serial_sweep: SweepResult, small_sweep_file: Path, tmp_path: Path
) -> None:
    reference = summaries(serial_sweep.out_dir)
    plan = expand(load_sweep(small_sweep_file))
    for name, executor in (("pool", PoolExecutor(2)), ("dask", DaskExecutor("local", 2))):
        result = run_plan(plan, tmp_path / name, executor)
        assert result.ran == 8
        assert summaries(tmp_path / name) == reference, name
        for table in ("aggregate.csv", "table_loss.csv", "table_roc_27mbps.csv"):
            assert (tmp_path / name / table).read_bytes() == (
                serial_sweep.out_dir / table
            ).read_bytes(), (name, table)
