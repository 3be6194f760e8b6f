"""Write one run's results: resolved scenario, summary.json, the small tables and the plots.

The logs (frames, transmissions, samples) are streamed into the staging directory while the run
goes (:mod:`cosim.outputs.run_outputs`); here they are finished, and everything computed from
the aggregates is written: ``summary.json``, ``distance_bins.csv``, ``cbr.csv`` and the figures.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import tomli_w

from cosim.awareness.by_distance import detection_by_distance
from cosim.net.cbr import cbr_columns, cbr_summary
from cosim.outputs.aggregates import RunAggregates
from cosim.outputs.atomic import atomic_write_text
from cosim.outputs.awareness_plots import plot_roc, plot_theta
from cosim.outputs.distance_stats import distance_table
from cosim.outputs.motion_log import MOTION_FILE
from cosim.outputs.one_report import (
    ONE_REPORT_COLUMNS,
    REPORT_FILE,
    delivered_latencies_s,
    report_text,
)
from cosim.outputs.plots import plot_communication
from cosim.outputs.scale_plots import plot_scale
from cosim.outputs.tables import write_csv

if TYPE_CHECKING:
    from cosim.engine.completed import CompletedRun
    from cosim.outputs.run_outputs import RunOutputs

logger = logging.getLogger(__name__)


def drop_none(table: Any) -> Any:
    """Remove ``None`` values (TOML has no null) from nested tables."""
    if isinstance(table, Mapping):
        return {k: drop_none(v) for k, v in table.items() if v is not None}
    if isinstance(table, list):
        return [drop_none(v) for v in table]
    return table


def build_summary(done: CompletedRun, aggregates: RunAggregates | None = None) -> dict[str, Any]:
    """The run's ``summary.json`` content (deterministic: no wall-clock values).

    ``aggregates`` are those computed while the run went; without, they are computed from the
    simulation's in-memory frame log.
    """
    sim = done.sim
    scenario = sim.scenario
    if aggregates is None:
        aggregates = RunAggregates.of_table(sim.log.receptions(), scenario.outputs.distance_bin_m)
    per_vehicle = sim.samples.counts().tolist()
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "seed": scenario.scenario.seed,
        "duration_s": scenario.scenario.duration_s,
        "vehicles": list(sim.names),
        "data_rate_mbps": scenario.radio.data_rate_mbps,
        "frame_bytes": scenario.traffic.frame_bytes,
        "sensitivity_dbm": sim.sensitivity_dbm,
        "samples_per_vehicle": dict(zip(sim.names, per_vehicle, strict=True)),
        "stations": [
            {
                "name": name,
                "queued": st.counters.queued,
                "dropped_queue_full": st.counters.dropped,
                "transmitted": st.counters.transmitted,
            }
            for name, st in zip(sim.names, sim.stations, strict=True)
        ],
        "links": aggregates.links(sim.names),
    }
    if not aggregates.exact_delays:
        summary["delay_percentiles"] = {"method": "histogram", "bin_s": aggregates.delay_bin_s}
    busy = sim.channel_busy()
    if busy is not None:
        ratios, busy_time_s = busy
        summary["channel_busy_ratio"] = cbr_summary(ratios, sim.names)
        elapsed_s = max(sim.env.now, 1e-12)
        summary["carrier_sense_busy"] = {
            name: {"busy_s": float(t), "fraction": float(t) / elapsed_s}
            for name, t in zip(sim.names, busy_time_s.tolist(), strict=True)
        }
    if done.bank is not None:
        metrics, _ = done.bank.evaluate()
        summary["detection"] = metrics
        summary["detection_by_distance"] = detection_by_distance(
            metrics, sim.samples.columns(), sim.names
        )
        aw = scenario.awareness
        summary["awareness"] = {
            "share": aw.share,
            "n_particles": aw.n_particles,
            "observe": list(aw.observe),
            "frames_by_content": dict(done.bank.sent_kinds),
            "threshold_rule": aw.threshold,
            "thresholds": dict(zip(sim.names, done.bank.thresholds or (), strict=True)),
            "detection_samples": aw.detection_samples,
            "evaluation_samples": aw.evaluation_samples,
            "lost_samples": aw.lost_samples,
            "lost_samples_live": aw.lost_samples_live,
            "neighbours": {
                "mode": aw.neighbours,
                "radius_m": aw.neighbour_radius_m,
                "count": aw.neighbour_count,
                "timeout_s": aw.neighbour_timeout_s,
                "filters": dict(done.bank.filter_counts),
            },
            "filter": {
                "jump_probability": aw.jump_probability,
                "aggregate": aw.aggregate,
                "obs_noise_scale": aw.obs_noise_scale,
                "obs_noise_std": list(aw.obs_noise_std),
                "position_noise": aw.position_noise,
                "noise_window": aw.noise_window,
                "state_nodes": aw.state_nodes,
                "derivative_nodes": aw.derivative_nodes,
            },
        }
    return summary


def dumps_json(data: Any) -> str:
    """Canonical JSON text (sorted keys, fixed indentation, trailing newline)."""
    return json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_run(
    done: CompletedRun,
    out_dir: Path,
    summary: Mapping[str, Any],
    outputs: RunOutputs,
    *,
    plots: bool = True,
) -> None:
    """Finish the streamed logs in ``out_dir`` (a staging directory) and write the rest.

    The per-link figures need the whole frame log in memory: they are drawn for small runs
    only (``outputs.large_run_vehicles``) and when the log was kept.
    """
    sim = done.sim
    outputs.finish()
    atomic_write_text(out_dir / "scenario.toml", tomli_w.dumps(drop_none(sim.scenario.to_table())))
    atomic_write_text(out_dir / "summary.json", dumps_json(summary))
    write_world_outputs(done, out_dir, frames_kept=outputs.frames_format != "none")
    distances = distance_table(outputs.aggregates)
    write_csv(out_dir / "distance_bins.csv", distances)
    busy = sim.channel_busy()
    ratios = None if busy is None else busy[0]
    if ratios is not None:
        write_csv(out_dir / "cbr.csv", with_names(cbr_columns(ratios), sim.names, "station"))
    if plots:
        if not outputs.large and outputs.frames_format != "none":
            plot_communication(
                sim.log.receptions(), sim.names, sim.sensitivity_dbm, sim.mean_rx_power_dbm, out_dir
            )
        plot_scale(distances, ratios, out_dir)
    if done.bank is not None:
        write_awareness(done, out_dir, plots=plots)
    outputs.discard_spill()
    logger.info("wrote results to %s", out_dir)


def write_world_outputs(done: CompletedRun, out_dir: Path, *, frames_kept: bool = True) -> None:
    """``one_report.txt`` (when the frame log was kept) and, when recorded, ``motion.csv``."""
    sim = done.sim
    if done.motion is not None:
        done.motion.write(out_dir / MOTION_FILE)
    if not frames_kept:
        return
    frames = sim.log.frames()
    history = done.population
    present = (
        history.count_at(frames["created_s"])
        if history is not None
        else np.full(frames["created_s"].size, len(sim.names), dtype=np.int64)
    )
    latencies: list[np.ndarray] = [np.empty(0)]
    for block in sim.log.iter_receptions(ONE_REPORT_COLUMNS):
        receiver_present = None
        if history is not None:
            arrived = np.where(np.isnan(block["rx_time_s"]), block["created_s"], block["rx_time_s"])
            receiver_present = history.present(arrived, block["receiver"])
        latencies.append(delivered_latencies_s(block, receiver_present))
    text = report_text(
        sim.scenario.name,
        sim.scenario.scenario.duration_s,
        frames,
        present,
        np.concatenate(latencies),
    )
    atomic_write_text(out_dir / REPORT_FILE, text)


def write_awareness(done: CompletedRun, out_dir: Path, *, plots: bool = True) -> None:
    """θ series, ROC points and (with ``plots``) the abnormality figures."""
    sim, bank = done.sim, done.bank
    if bank is None:
        return
    views = bank.views.columns()
    write_csv(out_dir / "awareness.csv", views)
    _, curves = bank.evaluate()
    roc_rows: dict[str, list[Any]] = {
        "observer": [],
        "observed": [],
        "threshold": [],
        "fpr": [],
        "tpr": [],
    }
    for (i, j), (_series, curve) in sorted(curves.items()):
        if curve is None:
            continue
        roc_rows["observer"].extend([sim.names[i]] * curve.fpr.size)
        roc_rows["observed"].extend([sim.names[j]] * curve.fpr.size)
        roc_rows["threshold"].extend(curve.thresholds.tolist())
        roc_rows["fpr"].extend(curve.fpr.tolist())
        roc_rows["tpr"].extend(curve.tpr.tolist())
    write_csv(
        out_dir / "roc.csv",
        {
            k: np.asarray(v, dtype=object if k in ("observer", "observed") else float)
            for k, v in roc_rows.items()
        },
    )
    if plots:
        plot_theta(curves, sim.names, bank.thresholds or (), out_dir)
        plot_roc(curves, sim.names, out_dir)


def with_names(columns: Mapping[str, Any], names: tuple[str, ...], key: str) -> dict[str, Any]:
    """Columns with a ``name`` column after the index column ``key``."""
    out: dict[str, Any] = {}
    for col, values in columns.items():
        out[col] = values
        if col == key:
            out["name"] = np.asarray([names[int(i)] for i in values], dtype=object)
    return out
