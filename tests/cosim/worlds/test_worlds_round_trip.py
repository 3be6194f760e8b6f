"""A track run's true motion, exported at the motion step and replayed, gives the same run.

The replay (``kind = "trace"`` from ``motion.csv``, or ``kind = "one"`` from the ONE export)
has the same vehicle ids, so every random stream (keyed by id) is the same; positions at every
motion step are the recorded doubles, so the frame log is identical bit for bit. With every
sensor column present the samples, and hence the awareness results, are identical too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cosim.config.scenario import Scenario, load_scenario, validate_table
from cosim.engine.kernel import Simulation
from cosim.export import export_one_movement
from cosim.outputs.motion_log import MotionRecorder
from cosim.run import simulate

ROOT = Path(__file__).resolve().parents[3]


def same_columns(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=a[key].dtype.kind == "f"), key


def scenario(tmp_path: Path, mobility: dict[str, Any]) -> Scenario:
    table = {
        "scenario": {"seed": 3, "duration_s": 12.0},
        "channel": {"fading": "rician", "k_factor": 3.0},
        "mobility": mobility,
    }
    return validate_table(table, "test", base_dir=tmp_path)


def record(tmp_path: Path) -> Simulation:
    sim = Simulation(scenario(tmp_path, {"kind": "track", "followers": 2}))
    recorder = MotionRecorder(sim)
    sim.run()
    recorder.write(tmp_path / "motion.csv")
    return sim


def test_trace_replay_gives_an_identical_frame_log_and_samples(tmp_path: Path) -> None:
    original = record(tmp_path)
    replay = Simulation(scenario(tmp_path, {"kind": "trace", "trace": {"path": "motion.csv"}}))
    replay.run()
    assert replay.names == original.names
    assert len(original.log.frames()["frame_id"]) > 300
    same_columns(original.log.frames(), replay.log.frames())
    same_columns(original.log.receptions(), replay.log.receptions())
    a, b = original.samples.columns(), replay.samples.columns()
    # arc_m is the lap position on the track, distance travelled on a replay: all else equal
    same_columns(
        {k: v for k, v in a.items() if k != "arc_m"}, {k: v for k, v in b.items() if k != "arc_m"}
    )


def test_one_replay_of_the_export_gives_an_identical_frame_log(tmp_path: Path) -> None:
    original = record(tmp_path)
    export_one_movement(tmp_path)
    replay = Simulation(
        scenario(
            tmp_path,
            {"kind": "one", "one": {"path": "movement_one.txt", "normalize": False}},
        )
    )
    replay.run()
    same_columns(original.log.frames(), replay.log.frames())
    same_columns(original.log.receptions(), replay.log.receptions())
    # positions only: steering and power are derived, so the observations' x, y agree
    a, b = original.samples.columns(), replay.samples.columns()
    np.testing.assert_array_equal(a["obs_x_m"], b["obs_x_m"])


def test_awareness_results_are_identical_on_the_replay(tmp_path: Path, model_cache: str) -> None:
    common = [
        "scenario.duration_s=25",
        "mobility.pedestrian.time_s=10",
        "awareness.n_particles=40",
        model_cache,
    ]
    path = ROOT / "scenarios" / "emergency_stop.toml"
    original = simulate(load_scenario(path, [*common, "mobility.record_motion=true"]))
    assert original.motion is not None and original.bank is not None
    original.motion.write(tmp_path / "motion.csv")
    replayed = simulate(
        load_scenario(
            path,
            [*common, 'mobility.kind="trace"', f'mobility.trace.path="{tmp_path / "motion.csv"}"'],
        )
    )
    assert replayed.bank is not None
    same_columns(original.bank.views.columns(), replayed.bank.views.columns())
    assert original.bank.evaluate()[0] == replayed.bank.evaluate()[0]
    assert original.sim.samples.columns()["abnormal"].any()  # the stop is in the window
