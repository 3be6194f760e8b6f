"""The SUMO world against SUMO's own FCD output, run by the ``sumo`` binary in a subprocess.

Same network (built once by netconvert), routes, step and seed: at every step the vehicles
cosim has are exactly those in SUMO's FCD output, at the positions FCD gives converted from the
front bumper to the centre, and with the navigational angle converted to cosim's heading.
"""

from __future__ import annotations

import math
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from agents.worlds.sumo_world import (
    INSTALL_HINT,
    SumoError,
    SumoWorld,
    SumoWorldConfig,
    build_network,
    sumo_binary,
)

NODES = """<nodes><node id="a" x="0" y="0"/><node id="b" x="400" y="300"/></nodes>"""
# a diagonal road (heading atan2(3, 4)) so that both conversions are exercised
EDGES = """<edges><edge id="ab" from="a" to="b" numLanes="2" speed="30"/></edges>"""
ROUTES = """<routes>
  <vType id="car" length="5.0" sigma="0.5" accel="2.6" decel="4.5"/>
  <vType id="truck" length="12.0" sigma="0.5" maxSpeed="20"/>
  <route id="r" edges="ab"/>
  <flow id="f" type="car" route="r" begin="0" end="40" period="2.5" departSpeed="random"
        departLane="random"/>
  <vehicle id="late" type="truck" route="r" depart="9.0" departSpeed="max"/>
</routes>"""
LENGTHS = {"car": 5.0, "truck": 12.0}
STEP_S = 0.1


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    paths = {"nodes": tmp_path / "n.nod.xml", "edges": tmp_path / "e.edg.xml"}
    paths["nodes"].write_text(NODES)
    paths["edges"].write_text(EDGES)
    paths["routes"] = tmp_path / "r.rou.xml"
    paths["routes"].write_text(ROUTES)
    paths["net"] = tmp_path / "net.net.xml"
    build_network(paths["nodes"], paths["edges"], paths["net"])
    return paths


def fcd(files: dict[str, Path], tmp_path: Path, seed: int, end_s: float) -> dict[float, dict]:
    out = tmp_path / "fcd.xml"
    command = [sumo_binary("sumo"), "-n", str(files["net"]), "-r", str(files["routes"])]
    command += ["--step-length", str(STEP_S), "--seed", str(seed), "--end", str(end_s)]
    command += ["--fcd-output", str(out), "--precision", "6", "--no-step-log", "true"]
    subprocess.run(command, check=True, capture_output=True)
    steps: dict[float, dict] = {}
    for step in ET.parse(out).getroot().iter("timestep"):
        steps[round(float(step.get("time", "0")), 6)] = {
            v.get("id"): v.attrib for v in step.iter("vehicle")
        }
    return steps


def converted(attrib: dict[str, str]) -> tuple[float, float, float]:
    heading = math.pi / 2 - math.radians(float(attrib["angle"]))
    half = LENGTHS[attrib["type"]] / 2
    x = float(attrib["x"]) - half * math.cos(heading)
    y = float(attrib["y"]) - half * math.sin(heading)
    return x, y, math.atan2(math.sin(heading), math.cos(heading))


def test_positions_and_presence_equal_sumo_fcd_at_every_step(
    files: dict[str, Path], tmp_path: Path
) -> None:
    seed = 1234
    reference = fcd(files, tmp_path, seed, 30.0)
    world = SumoWorld(
        SumoWorldConfig(
            route_file=files["routes"], net_file=files["net"], seed=seed, max_vehicles=12
        )
    )
    try:
        checked = 0
        ids_seen: set[str] = set()
        for k in range(300):
            if k:
                world.step(STEP_S)
            now = round(k * STEP_S, 6)
            present = world.vehicle_ids()
            expected = reference.get(now, {})
            assert set(present) == set(expected), now
            assert int(world.active().sum()) == len(expected)
            states = world.states()
            for vid, slot in present.items():
                x, y, h = converted(expected[vid])
                # FCD prints 6 decimals: 5e-7 m rounding on each of x, y
                assert states.x_m[slot] == pytest.approx(x, abs=2e-6), (now, vid)
                assert states.y_m[slot] == pytest.approx(y, abs=2e-6), (now, vid)
                assert math.remainder(states.heading_rad[slot] - h, 2 * math.pi) == pytest.approx(
                    0.0, abs=1e-6
                )
                assert states.speed_mps[slot] == pytest.approx(
                    float(expected[vid]["speed"]), abs=1e-6
                )
                checked += 1
            ids_seen |= set(present)
        assert checked > 500
        assert "late" in ids_seen
        # the truck enters at 9 s; on the 500 m road the first cars leave after ~20 s
        first = min(t for t, v in reference.items() if "late" in v)
        assert first == pytest.approx(9.0)
        left = {vid for vid in reference[10.0] if vid not in reference[29.9]}
        assert left and not left & set(world.vehicle_ids())
    finally:
        world.close()


def test_slots_are_reused_lowest_first_and_names_follow(files: dict[str, Path]) -> None:
    world = SumoWorld(
        SumoWorldConfig(route_file=files["routes"], net_file=files["net"], seed=3, max_vehicles=12)
    )
    try:
        owners: dict[int, list[str]] = {}
        for _ in range(400):
            world.step(STEP_S)
            for vid, slot in world.vehicle_ids().items():
                names = owners.setdefault(slot, [])
                if not names or names[-1] != vid:
                    names.append(vid)
                assert world.names[slot] == vid
        assert any(len(v) > 1 for v in owners.values())  # some slot was reused
        assert sorted(owners) == list(range(len(owners)))  # lowest free slot first
    finally:
        world.close()


def test_seed_reaches_sumo(files: dict[str, Path]) -> None:
    speeds = []
    for seed in (1, 2):
        world = SumoWorld(
            SumoWorldConfig(
                route_file=files["routes"], net_file=files["net"], seed=seed, max_vehicles=12
            )
        )
        try:
            for _ in range(50):
                world.step(STEP_S)
            speeds.append(world.states().speed_mps.copy())
        finally:
            world.close()
    assert not np.array_equal(speeds[0], speeds[1])


def test_one_simulation_per_process(files: dict[str, Path]) -> None:
    config = SumoWorldConfig(route_file=files["routes"], net_file=files["net"], max_vehicles=12)
    world = SumoWorld(config)
    try:
        with pytest.raises(SumoError, match="one simulation per process"):
            SumoWorld(config)
    finally:
        world.close()
    SumoWorld(config).close()  # free again after close


def test_sumo_failing_to_start_shows_its_own_error(files: dict[str, Path], tmp_path: Path) -> None:
    bad = tmp_path / "bad.rou.xml"
    bad.write_text('<routes><flow id="x" route="nope" begin="0" end="5" number="2"/></routes>')
    with pytest.raises(SumoError) as info:
        SumoWorld(SumoWorldConfig(route_file=bad, net_file=files["net"]))
    assert "SUMO failed to start: The route 'nope' for flow 'x' is not known." in str(
        info.value.problems[0][1]
    )
    SumoWorld(SumoWorldConfig(route_file=files["routes"], net_file=files["net"])).close()


def test_netconvert_failure_is_reported(tmp_path: Path) -> None:
    (tmp_path / "n.xml").write_text("<nodes><node id='a' x='0' y='0'/></nodes>")
    (tmp_path / "e.xml").write_text("<edges><edge id='e' from='a' to='zz'/></edges>")
    with pytest.raises(SumoError, match="netconvert failed"):
        build_network(tmp_path / "n.xml", tmp_path / "e.xml", tmp_path / "o.net.xml")


def test_missing_sumo_gives_the_install_hint(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    from agents.worlds import sumo_world

    monkeypatch.setitem(sys.modules, "libsumo", None)  # import fails as if not installed
    with pytest.raises(SumoError) as info:
        sumo_world.load_libsumo()
    assert (
        info.value.problems[0][1]
        == INSTALL_HINT
        == 'SUMO is not installed: pip install -e ".[sumo]"'
    )
