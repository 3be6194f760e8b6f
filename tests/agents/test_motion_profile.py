"""Speed-profile follower on the straight road: the distance sweeps past 100 m and back."""

from __future__ import annotations

import numpy as np
import pytest

from agents.controllers import SpeedProfile
from agents.worlds import TrackWorld, TrackWorldConfig

DT_S = 0.05
LEADER_MPS = 3.0
PROFILE = (
    (0.0, 3.0),
    (10.0, 3.0),
    (15.0, 1.0),
    (60.0, 1.0),
    (65.0, 5.0),
    (110.0, 5.0),
    (115.0, 3.0),
)


@pytest.fixture(scope="module")
def sweep() -> dict[str, np.ndarray]:
    config = TrackWorldConfig(
        geometry="straight",
        cruise_speed_mps=LEADER_MPS,
        initial_gap_m=10.0,
        follower_speed_profile=PROFILE,
    )
    world = TrackWorld(config)
    rows = []
    for _ in range(int(130.0 / DT_S)):
        world.step(DT_S)
        p = world.positions_m()
        rows.append(
            (
                world.time_s,
                float(np.hypot(*(p[0] - p[1]))),
                world.bumper_gaps_m()[0],
                world.carts[1].speed,
            )
        )
    r = np.array(rows)
    return {"t": r[:, 0], "distance": r[:, 1], "gap": r[:, 2], "v": r[:, 3]}


def test_distance_sweeps_beyond_100_m_and_back(sweep: dict[str, np.ndarray]) -> None:
    t, d = sweep["t"], sweep["distance"]
    assert d[0] < 20.0
    peak = int(np.argmax(d))
    assert d[peak] > 100.0
    # closed form: from 12.5 m (centres), ∫(v_leader − v_profile) dt = 5 + 90 + 2.5 m up to
    # t = 62.5 s, when the accelerating follower passes the leader's speed
    assert d[peak] == pytest.approx(12.5 + 97.5, abs=0.5)
    assert t[peak] == pytest.approx(62.5, abs=1.0)
    assert d[-1] < 20.0
    assert sweep["gap"].min() > 0.0


def test_follower_tracks_profile_when_far(sweep: dict[str, np.ndarray]) -> None:
    profile = SpeedProfile(PROFILE)
    expected = np.array([profile.speed_at(float(t)) for t in sweep["t"]])
    far = sweep["gap"] > 30.0
    np.testing.assert_allclose(sweep["v"][far], expected[far], atol=0.05)


def test_safety_cap_prevents_driving_into_leader() -> None:
    # the profile asks for 5 m/s forever behind a 3 m/s leader: the IDM cap must hold it back
    config = TrackWorldConfig(
        geometry="straight",
        cruise_speed_mps=LEADER_MPS,
        initial_gap_m=30.0,
        follower_speed_profile=((0.0, 5.0),),
    )
    world = TrackWorld(config)
    gaps = []
    for _ in range(int(120.0 / DT_S)):
        world.step(DT_S)
        gaps.append(world.bumper_gaps_m()[0])
    assert min(gaps) > 3.0  # never below the IDM jam distance
    assert world.carts[1].speed == pytest.approx(LEADER_MPS, abs=0.05)
