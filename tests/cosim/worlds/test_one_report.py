"""one_report.txt: ONE's MessageStatsReport keys with single-hop broadcast semantics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from channel.protocols import LossCause
from cosim.api import run
from cosim.config.scenario import validate_table
from cosim.outputs.one_report import OMITTED_KEYS, one_report, parse_report
from cosim.outputs.tables import write_csv  # noqa: F401  (the run writes frames.csv with it)

NONE, LOW, QUEUE = (
    LossCause.NONE.value,
    LossCause.BELOW_SENSITIVITY.value,
    LossCause.QUEUE_FULL.value,
)


def test_hand_computed_report() -> None:
    # three frames: two on the air with 3 vehicles present (2 intended receivers each), one
    # dropped at the queue while 4 were present (3 intended receivers)
    frames = {"cause": np.array([NONE, NONE, QUEUE]), "created_s": np.array([0.0, 1.0, 2.0])}
    receptions = {
        "cause": np.array([NONE, LOW, NONE, NONE]),
        "created_s": np.array([0.0, 0.0, 1.0, 1.0]),
        "rx_time_s": np.array([0.001, np.nan, 1.004, 1.002]),
    }
    report = parse_report(one_report("s", 10.0, frames, receptions, np.array([3, 3, 4])))
    assert report == {
        "sim_time": "10.0000",
        "created": "7",
        "started": "4",
        "relayed": "3",
        "aborted": "1",
        "dropped": "3",
        "delivered": "3",
        "delivery_prob": f"{3 / 7:.4f}",
        "overhead_ratio": "0.0000",
        "latency_avg": f"{(0.001 + 0.004 + 0.002) / 3:.4f}",
        "latency_med": "0.0020",  # ONE's median: sorted[n // 2] of (0.001, 0.002, 0.004)
        "hopcount_avg": "1.0000",
        "hopcount_med": "1",
    }
    assert not set(OMITTED_KEYS) & set(report)


def test_nothing_delivered() -> None:
    frames = {"cause": np.array([NONE]), "created_s": np.array([0.0])}
    receptions = {
        "cause": np.array([LOW]),
        "created_s": np.array([0.0]),
        "rx_time_s": np.array([np.nan]),
    }
    report = parse_report(one_report("s", 1.0, frames, receptions, np.array([2])))
    assert report["latency_avg"] == "NaN" and report["latency_med"] == "NaN"
    assert report["overhead_ratio"] == "NaN" and report["hopcount_med"] == "0"
    assert report["delivery_prob"] == "0.0000"


def test_a_run_writes_it_beside_summary(tmp_path: Path) -> None:
    table = {
        "scenario": {"seed": 2, "duration_s": 5.0},
        "mobility": {"kind": "parked", "parked": {"layout": "line", "count": 4, "length_m": 600.0}},
    }
    result = run(validate_table(table, "t"), tmp_path / "out", plots=False)
    text = (tmp_path / "out" / "one_report.txt").read_text()
    assert text.startswith("Message stats for scenario scenario\n")
    report = parse_report(text)
    links = result.summary["links"]
    sent = sum(st["queued"] + st["dropped_queue_full"] for st in result.summary["stations"])
    assert int(report["created"]) == 3 * sent  # every vehicle present: N − 1 receivers
    assert int(report["delivered"]) == sum(link["frames_received"] for link in links)
    assert 0 < int(report["delivered"]) < int(report["created"])  # 600 m: some links lose
    assert float(report["delivery_prob"]) == pytest.approx(
        int(report["delivered"]) / int(report["created"]), abs=5e-5
    )


def test_delivered_counts_only_receivers_that_exist(tmp_path: Path) -> None:
    from agents.worlds.trace_csv import write_trace_csv
    from cosim.engine.kernel import Simulation
    from cosim.outputs.motion_log import PopulationHistory

    t = np.arange(0.0, 10.0 + 1e-9, 0.5)
    late = t[(t >= 3.0) & (t <= 6.0)]
    write_trace_csv(
        tmp_path / "log.csv",
        np.concatenate([t, late, t]),
        ["a"] * t.size + ["late"] * late.size + ["b"] * t.size,
        {
            "x_m": np.concatenate([t, late, t]),
            "y_m": np.concatenate(
                [np.zeros(t.size), np.full(late.size, 4.0), np.full(t.size, 8.0)]
            ),
        },
    )
    table = {
        "scenario": {"seed": 9, "duration_s": 10.0},
        "mobility": {"kind": "trace", "trace": {"path": "log.csv"}},
    }
    sim = Simulation(validate_table(table, "t", base_dir=tmp_path))
    history = PopulationHistory(sim)
    delivered: list[int] = []
    sim.subscribe_deliveries(lambda frame, receiver, rx_time_s: delivered.append(receiver))
    sim.run()
    frames, rx = sim.log.frames(), sim.log.receptions()
    arrived = np.where(np.isnan(rx["rx_time_s"]), rx["created_s"], rx["rx_time_s"])
    text = one_report(
        "t",
        10.0,
        frames,
        rx,
        history.count_at(frames["created_s"]),
        history.present(arrived, rx["receiver"]),
    )
    report = parse_report(text)
    # what the kernel handed to its delivery subscribers: decoded and the receiver present
    assert int(report["delivered"]) == len(delivered)
    # at 10 Hz: a and b send 100 frames each to 1 receiver, plus 1 more receiver for the 30
    # frames while "late" is there; late sends 30 frames to 2: 2·(100 + 30) + 60 = 320
    assert int(report["created"]) == pytest.approx(320, abs=6)
