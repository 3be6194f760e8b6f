"""The awareness bank's hooks the gym uses: members (background stations) and share_rule."""

from __future__ import annotations

import numpy as np

from cosim.awareness.bank import AwarenessBank, ShareDecision
from cosim.awareness.models import ModelSet
from cosim.engine.kernel import Simulation
from cosim.engine.worlds import build_world
from cosim.gym.scenario import load_gym_scenario
from cosim.gym.world import WithParked


def test_members_filter_only_themselves_and_others_beacon(
    short: list[str], models: ModelSet
) -> None:
    scenario = load_gym_scenario("emergency_stop", short).scenario
    world = WithParked(build_world(scenario), np.array([[60.0, 0.0], [65.0, 0.0], [70.0, 0.0]]))
    bank = AwarenessBank(models, members=2)
    sim = Simulation(scenario, world=world, content_policy=bank)
    sim.run(until_s=3.0)
    frames = sim.log.frames()
    parked = frames["sender"] >= 2
    assert set(frames["sender"][parked].tolist()) == {2, 3, 4}
    assert set(frames["size_bytes"][parked].tolist()) == {scenario.traffic.frame_bytes}
    views = bank.views.columns()
    assert set(views["observer"].tolist()) == {0, 1} == set(views["observed"].tolist())
    metrics, _ = bank.evaluate()
    assert [(m["observer"], m["observed"]) for m in metrics] == [
        ("leader", "leader"),
        ("leader", "follower"),
        ("follower", "leader"),
        ("follower", "follower"),
    ]


def test_share_rule_none_leaves_the_scenario_rule(short: list[str], models: ModelSet) -> None:
    scenario = load_gym_scenario("emergency_stop", short).scenario
    calls: list[int] = []

    def rule(vehicle: int, sample: object, own: object) -> ShareDecision | None:
        calls.append(vehicle)
        return ShareDecision("skip") if vehicle == 1 else None

    bank = AwarenessBank(models, share_rule=rule)
    sim = Simulation(scenario, content_policy=bank)
    sim.run(until_s=2.0)
    senders = sim.log.frames()["sender"]
    assert set(senders.tolist()) == {0}  # the follower skips everything
    assert bank.sent_kinds["skip"] == calls.count(1) == 20
    assert bank.sent_kinds["observations"] == calls.count(0) == 20
