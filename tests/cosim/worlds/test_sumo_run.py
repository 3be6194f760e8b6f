"""A co-simulation on SUMO traffic: presence, re-keyed slots, seeds and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.cli import main
from cosim.config.scenario import Scenario, validate_table
from cosim.engine.kernel import Simulation
from cosim.engine.records import Sample
from cosim.engine.seeds import Purpose
from cosim.engine.worlds import close_world, sumo_seed
from cosim.outputs.motion_log import MotionRecorder

NODES = """<nodes><node id="a" x="0" y="0"/><node id="b" x="600" y="0"/></nodes>"""
EDGES = """<edges><edge id="ab" from="a" to="b" numLanes="2" speed="30"/></edges>"""
ROUTES = """<routes>
  <vType id="car" length="5.0" sigma="0.5"/>
  <route id="r" edges="ab"/>
  <flow id="f" type="car" route="r" begin="0" end="40" period="2.0" departSpeed="random"/>
</routes>"""


def scenario(tmp_path: Path, seed: int = 4, **sumo: object) -> Scenario:
    for name, text in (("n.nod.xml", NODES), ("e.edg.xml", EDGES), ("r.rou.xml", ROUTES)):
        (tmp_path / name).write_text(text)
    table = {
        "scenario": {"seed": seed, "duration_s": 35.0},
        "mobility": {
            "kind": "sumo",
            "motion_step_s": 0.1,
            "sumo": {
                "nodes_file": "n.nod.xml",
                "edges_file": "e.edg.xml",
                "route_file": "r.rou.xml",
                "max_vehicles": 16,
                **sumo,
            },
        },
    }
    return validate_table(table, "test", base_dir=tmp_path)


def test_vehicles_send_and_receive_only_while_sumo_has_them(tmp_path: Path) -> None:
    sim = Simulation(scenario(tmp_path))
    owner: list[dict[int, str]] = []  # per motion step: slot → SUMO id
    times: list[float] = []

    def on_tick(now_s: float) -> None:
        times.append(now_s)
        owner.append({slot: vid for vid, slot in sim.world.vehicle_ids().items()})  # type: ignore[attr-defined]

    deliveries: list[tuple[str, int, float]] = []
    on_tick(0.0)  # the state at t = 0, before the first motion step
    sim.subscribe_ticks(on_tick)
    sim.subscribe_deliveries(lambda f, r, t: deliveries.append((str(f.sender), r, t)))
    try:
        sim.run()
    finally:
        close_world(sim.world)
    steps = np.array(times)

    def holder(slot: int, t: float) -> str | None:
        k = int(np.searchsorted(steps, t + 1e-9, side="right")) - 1
        return owner[k].get(slot) if k >= 0 else None

    frames = sim.log.frames()
    assert frames["sender"].size > 1000
    for sender, created in zip(
        frames["sender"].tolist(), frames["created_s"].tolist(), strict=True
    ):
        assert holder(sender, created) is not None, (sender, created)
    assert len(deliveries) > 5000
    for _, receiver, rx_time in deliveries:
        assert holder(receiver, rx_time) is not None, (receiver, rx_time)
    reused = [s for s in range(16) if len({o.get(s) for o in owner} - {None}) > 1]
    assert reused  # vehicles left and others took their slots
    # the medium's active mask: no reception row at all for a slot empty when the frame started
    rx = sim.log.receptions()
    assert rx["receiver"].size > 5000
    for receiver, start in zip(rx["receiver"].tolist(), rx["tx_start_s"].tolist(), strict=True):
        assert holder(receiver, start) is not None, (receiver, start)


def test_a_reused_slot_draws_noise_from_its_new_vehicle_stream(tmp_path: Path) -> None:
    sim = Simulation(scenario(tmp_path))
    firsts: dict[str, tuple[int, float]] = {}

    def on_sample(sample) -> None:  # type: ignore[no-untyped-def]
        vid = sim.world.names[sample.vehicle]
        if vid not in firsts:
            state = sim.world.state_of(sample.vehicle)
            firsts[vid] = (sample.vehicle, float(sample.observation[0] - state.x_m))

    sim.subscribe_samples(on_sample)
    try:
        sim.run(until_s=35.0)
    finally:
        close_world(sim.world)
    slots_seen: dict[int, list[str]] = {}
    for vid, (slot, _) in firsts.items():
        slots_seen.setdefault(slot, []).append(vid)
    second_owners = [vids[1] for vids in slots_seen.values() if len(vids) > 1]
    assert second_owners
    std = sim.scenario.sensing.position_noise_m
    for vid in second_owners:
        z = sim.streams.generator(Purpose.SENSOR, vid).standard_normal(4)
        assert firsts[vid][1] == pytest.approx(std * z[0], abs=1e-12), vid


def test_sumo_seed_comes_from_the_scenario_seed(tmp_path: Path) -> None:
    a, b = scenario(tmp_path, seed=1), scenario(tmp_path, seed=2)
    assert sumo_seed(a) == sumo_seed(scenario(tmp_path, seed=1))
    assert sumo_seed(a) != sumo_seed(b)
    assert 0 <= sumo_seed(a) < 2**31


def test_bad_sumo_input_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario(tmp_path)  # writes the XML files
    path = tmp_path / "s.toml"
    path.write_text(
        '[mobility]\nkind = "sumo"\nmotion_step_s = 0.03\n[mobility.sumo]\n'
        'net_file = "missing.net.xml"\nroute_file = "r.rou.xml"\n'
    )
    assert main(["validate", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [  # every problem, one line each
        f"error: {path}: mobility.sumo.net_file: file not found: {tmp_path / 'missing.net.xml'}",
        f"error: {path}: mobility.motion_step_s: expected a divisor of "
        "mobility.sumo.step_length_s 0.1 s, got 0.03 s",
    ]
    path.write_text(
        '[mobility]\nkind = "sumo"\nmotion_step_s = 0.03\n[mobility.sumo]\n'
        'nodes_file = "n.nod.xml"\nedges_file = "e.edg.xml"\nroute_file = "r.rou.xml"\n'
    )
    assert main(["validate", str(path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"error: {path}: mobility.motion_step_s: expected a divisor")
    (tmp_path / "bad.rou.xml").write_text(
        '<routes><flow id="x" route="no" begin="0" number="2" end="3"/></routes>'
    )
    path.write_text(
        '[mobility]\nkind = "sumo"\nmotion_step_s = 0.1\n[mobility.sumo]\n'
        'nodes_file = "n.nod.xml"\nedges_file = "e.edg.xml"\nroute_file = "bad.rou.xml"\n'
    )
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "SUMO failed to start: The route 'no' for flow 'x' is not known." in line


def test_sumo_not_installed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    scenario(tmp_path)
    path = tmp_path / "s.toml"
    path.write_text(
        '[mobility]\nkind = "sumo"\nmotion_step_s = 0.1\n[mobility.sumo]\n'
        'nodes_file = "n.nod.xml"\nedges_file = "e.edg.xml"\nroute_file = "r.rou.xml"\n'
    )
    monkeypatch.setitem(sys.modules, "libsumo", None)
    assert main(["validate", str(path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f'error: {path}: mobility.kind: SUMO is not installed: pip install -e ".[sumo]"'


def collect_samples(sim: Simulation) -> dict[str, list[tuple[float, ...]]]:
    """Every sample by the id of the vehicle that held its slot then: (time, k, x, y, s, p)."""
    out: dict[str, list[tuple[float, ...]]] = {}

    def on_sample(sample: Sample) -> None:
        vid = sim.world.names[sample.vehicle]
        out.setdefault(vid, []).append((sample.time_s, sample.index, *sample.observation.tolist()))

    sim.subscribe_samples(on_sample)
    return out


def test_same_vehicles_replayed_from_the_sumo_run_sample_identically(tmp_path: Path) -> None:
    """Streams keyed by SUMO id: a vehicle's samples do not depend on the slot it got.

    The SUMO run (16 slots, reused) is recorded at the motion step and replayed as a trace (one
    station per vehicle, in order of appearance): every vehicle's sampling instants, sample
    indices and noisy observations are identical.
    """
    sim = Simulation(scenario(tmp_path))
    recorder = MotionRecorder(sim)
    original = collect_samples(sim)
    try:
        sim.run()
    finally:
        close_world(sim.world)
    recorder.write(tmp_path / "motion.csv")
    table = {
        "scenario": {"seed": 4, "duration_s": 35.0},
        "mobility": {"kind": "trace", "motion_step_s": 0.1, "trace": {"path": "motion.csv"}},
    }
    replay = Simulation(validate_table(table, "replay", base_dir=tmp_path))
    replayed = collect_samples(replay)
    replay.run()
    assert len(replay.names) > 16  # more vehicles than SUMO's slots: slots were reused
    assert original.keys() == replayed.keys()
    assert sum(len(v) for v in original.values()) > 2000
    for vid, rows in original.items():
        assert rows == replayed[vid], vid


def test_entering_vehicles_get_fresh_streams_keyed_by_their_id(tmp_path: Path) -> None:
    sim = Simulation(scenario(tmp_path))
    checked: list[str] = []

    def on_population(
        active: np.ndarray, entered: tuple[int, ...], left: tuple[int, ...], now: float
    ) -> None:
        for i in entered:
            vid = sim.world.names[i]
            station = sim.stations[i]
            fresh = sim.streams.generator(Purpose.MAC_BACKOFF, vid).bit_generator.state
            assert station.rng.bit_generator.state == fresh  # type: ignore[attr-defined]
            noise = sim.streams.generator(Purpose.SENSOR, vid).bit_generator.state
            assert sim.sensors[i].rng.bit_generator.state == noise
            checked.append(vid)

    sim.subscribe_population(on_population)
    try:
        sim.run()
    finally:
        close_world(sim.world)
    assert len(checked) > 16  # more entries than slots: reused slots included
