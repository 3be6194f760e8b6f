"""Vehicles of a log that come and go: present in the radio exactly over their rows' span."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.worlds.trace_csv import write_trace_csv
from cosim.config.scenario import Scenario, validate_table
from cosim.engine.kernel import Simulation
from cosim.net.frames import Frame

DT = 0.02


def write_log(path: Path, vehicles: dict[str, tuple[float, float, float]]) -> None:
    """Each vehicle drives along x at 1 m/s from x0, lane y, between its (start, end) times."""
    times, names, xs, ys = [], [], [], []
    for name, (start, end, y) in vehicles.items():
        t = np.arange(start, end + 1e-9, 0.5)
        times.append(t)
        names += [name] * t.size
        xs.append(10.0 + (t - start))
        ys.append(np.full(t.size, y))
    write_trace_csv(
        path, np.concatenate(times), names, {"x_m": np.concatenate(xs), "y_m": np.concatenate(ys)}
    )


def scenario(tmp_path: Path, log: str, ideal: bool = False) -> Scenario:
    table = {
        "scenario": {"seed": 9, "duration_s": 10.0},
        "radio": {"ideal": ideal},
        "mobility": {"kind": "trace", "trace": {"path": log}},
    }
    return validate_table(table, "test", base_dir=tmp_path)


def test_a_vehicle_sends_and_receives_only_while_it_exists(tmp_path: Path) -> None:
    write_log(tmp_path / "log.csv", {"a": (0, 10, 0), "late": (3, 6, 4), "b": (0, 10, 8)})
    sim = Simulation(scenario(tmp_path, "log.csv"))
    got: list[tuple[int, float]] = []

    def on_delivery(frame: Frame, receiver: int, rx_time_s: float) -> None:
        got.append((receiver, rx_time_s))

    sim.subscribe_deliveries(on_delivery)
    changes: list[tuple[tuple[int, ...], tuple[int, ...], float]] = []
    sim.subscribe_population(
        lambda active, entered, left, now: changes.append((entered, left, now))
    )
    sim.run()
    late = sim.names.index("late")
    assert [(came, went) for came, went, _ in changes] == [((late,), ()), ((), (late,))]
    # enters at the first motion step at or after 3 s, leaves at the first one after 6 s
    assert abs(changes[0][2] - 3.0) < 1e-9
    assert abs(changes[1][2] - (6.0 + DT)) < 1e-9
    frames = sim.log.frames()
    created = frames["created_s"][frames["sender"] == late]
    assert created.size > 25  # ~10 Hz for 3 s
    assert created.min() >= 3.0 and created.max() <= 6.0 + DT
    rx = np.array([t for r, t in got if r == late])
    assert rx.size > 50 and rx.min() >= 3.0 and rx.max() <= 6.0 + DT
    samples = sim.samples.columns()
    t_late = samples["time_s"][samples["vehicle"] == late]
    assert t_late.min() >= 3.0 and t_late.max() <= 6.0 + DT


def test_frames_between_vehicles_that_stayed_do_not_change(tmp_path: Path) -> None:
    # "far" is 5 km away (below the medium's cut-off): it cannot interact with a and b. It is
    # present over [2, 5] s in one run and [6, 9] s in the other: the frames between a and b
    # (sampling phases, sensor noise, backoff, fading: streams keyed by id) must not move.
    # (The station count stays 3: the medium's fading rows have one column per station.)
    write_log(tmp_path / "with.csv", {"far": (2, 5, 5000), "a": (0, 10, 0), "b": (0, 10, 8)})
    write_log(tmp_path / "without.csv", {"far": (6, 9, 5000), "a": (0, 10, 0), "b": (0, 10, 8)})
    runs = []
    for log in ("with.csv", "without.csv"):
        sim = Simulation(scenario(tmp_path, log))
        sim.run()
        rx = sim.log.receptions()
        names = np.array(sim.names)
        keep = (names[rx["sender"]] != "far") & (names[rx["receiver"]] != "far")
        runs.append(
            {
                "sender": names[rx["sender"][keep]],
                "receiver": names[rx["receiver"][keep]],
                **{
                    k: rx[k][keep]
                    for k in ("created_s", "tx_start_s", "rx_time_s", "cause", "rx_power_dbm")
                },
            }
        )
    with_far, without = runs
    assert with_far["sender"].size == 200  # 10 Hz × 10 s × 2 links
    for key in with_far:
        assert np.array_equal(
            with_far[key], without[key], equal_nan=with_far[key].dtype.kind == "f"
        ), key
