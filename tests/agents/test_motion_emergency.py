"""Emergency stop: pedestrian in front of the leader, IDM follower reacting on its own."""

from __future__ import annotations

import numpy as np
import pytest

from agents.pedestrian import PedestrianEvent
from agents.vehicle import VehicleConfigError
from agents.worlds import TrackWorld, TrackWorldConfig, emergency_stop_config

DT_S = 0.02
CRUISE_MPS = 1.7
PED_TIME_S, PED_AHEAD_M, PED_DURATION_S = 85.0, 8.0, 6.0


@pytest.fixture(scope="module")
def run() -> dict[str, np.ndarray]:
    world = TrackWorld(emergency_stop_config(PED_TIME_S, PED_AHEAD_M, PED_DURATION_S))
    rows = []
    for _ in range(int(125.0 / DT_S)):
        world.step(DT_S)
        s = world.states()
        rows.append(
            (
                world.time_s,
                *s.speed_mps,
                *s.accel_mps2,
                *s.abnormal,
                world.bumper_gaps_m()[0],
                world.pedestrian_distance_m(),
                float(world.leader_braking),
                *s.arc_m,
            )
        )
    r = np.array(rows)
    return {
        "t": r[:, 0],
        "v": r[:, 1:3],
        "a": r[:, 3:5],
        "abnormal": r[:, 5:7] > 0.5,
        "gap": r[:, 7],
        "ped": r[:, 8],
        "braking": r[:, 9] > 0.5,
        "arc": r[:, 10:12],
        "onsets": np.array(world.brake_onsets_s),
        "lap_m": np.array(world.track.length_m),
    }


def test_leader_stops_before_pedestrian_and_resumes(run: dict[str, np.ndarray]) -> None:
    t, v, ped = run["t"], run["v"][:, 0], run["ped"]
    assert run["onsets"].size == 1
    onset = float(run["onsets"][0])
    assert PED_TIME_S <= onset < PED_TIME_S + 2 * DT_S  # 8 m ahead is within sensing range
    on_path = np.isfinite(ped)
    assert ped[on_path].min() > 0.0
    # stopping distance from the onset: v²/(2·a_e) = 0.48 m, plus up to one step of travel
    # (explicit Euler moves with the speed at the start of each step)
    arc = run["arc"][:, 0]
    i0 = int(np.argmin(np.abs(t - onset)))
    stopped = (t > onset + 1.0) & (t < PED_TIME_S + PED_DURATION_S)
    i1 = int(np.argmax(stopped))
    travelled = (arc[i1] - arc[i0]) % float(run["lap_m"])
    assert travelled == pytest.approx(CRUISE_MPS**2 / (2 * 3.0), abs=CRUISE_MPS * DT_S + 1e-6)
    assert PED_AHEAD_M - travelled == pytest.approx(ped[i1], abs=0.05)
    assert np.all(v[stopped] == 0.0)
    # resumes once the pedestrian has crossed, back to cruise
    after = t > PED_TIME_S + PED_DURATION_S + 2 * DT_S
    assert v[after][0] > 0.0
    assert v[t > PED_TIME_S + PED_DURATION_S + 8.0].min() > 0.99 * CRUISE_MPS


def test_follower_never_collides_stops_and_resumes(run: dict[str, np.ndarray]) -> None:
    t, v = run["t"], run["v"][:, 1]
    assert run["gap"].min() > 2.0  # m bumper to bumper (measured 2.65)
    assert v[(t > PED_TIME_S + 4.0) & (t < PED_TIME_S + PED_DURATION_S)].max() < 0.05
    assert v.min() == 0.0
    assert v[t > PED_TIME_S + PED_DURATION_S + 12.0].min() > 0.97 * CRUISE_MPS


def test_no_negative_speed_and_bounded_braking(run: dict[str, np.ndarray]) -> None:
    assert run["v"].min() >= 0.0
    a = run["a"]
    assert a.min() >= -3.0 - 1e-12
    assert a[:, 0].min() == pytest.approx(-3.0)  # the leader's emergency brake
    # normal driving stays within the comfort limits (well below the emergency brake)
    normal = ~run["abnormal"].any(axis=1)
    assert a[normal].min() >= -1.5 - 1e-12 and a.max() <= 1.0 + 1e-12


def test_labels_cover_the_manoeuvre(run: dict[str, np.ndarray]) -> None:
    t, v, ab = run["t"], run["v"], run["abnormal"]
    onset = float(run["onsets"][0])
    slow = v < 0.9 * CRUISE_MPS
    for k in range(2):
        labelled = t[ab[:, k]]
        assert labelled.size > 0
        assert not ab[t <= onset, k].any()
        # one contiguous interval
        assert np.all(np.diff(np.flatnonzero(ab[:, k])) == 1)
        # every slow instant after the onset is labelled abnormal
        assert np.all(ab[slow[:, k] & (t > onset), k])
        # and the label ends at the first instant back at 90 % of cruise
        end = int(np.flatnonzero(ab[:, k])[-1]) + 1
        assert v[end, k] >= 0.9 * CRUISE_MPS and v[end - 1, k] < 0.9 * CRUISE_MPS
    # the leader's interval starts with its brake onset; it includes the whole wait
    assert t[ab[:, 0]][0] == pytest.approx(onset + DT_S)
    assert np.all(ab[run["braking"], 0][1:])
    assert t[ab[:, 0]][-1] > PED_TIME_S + PED_DURATION_S
    # the follower's starts later (when it has slowed below 90 %) and ends later
    assert t[ab[:, 1]][0] > t[ab[:, 0]][0] and t[ab[:, 1]][-1] > t[ab[:, 0]][-1]


def test_pedestrian_too_close_is_rejected() -> None:
    with pytest.raises(VehicleConfigError, match="pedestrians"):
        TrackWorldConfig(pedestrians=(PedestrianEvent(10.0, distance_ahead_m=0.7),))


def test_pedestrian_beyond_sensing_range_is_detected_later() -> None:
    config = TrackWorldConfig(pedestrians=(PedestrianEvent(5.0, 25.0, 20.0),), sensing_range_m=10.0)
    world = TrackWorld(config)
    for _ in range(int(20.0 / DT_S)):
        world.step(DT_S)
    onset = world.brake_onsets_s[0]
    # detection when the front bumper is 10 m from the pedestrian: (25 − 10) m at 1.7 m/s later
    assert onset == pytest.approx(5.0 + 15.0 / CRUISE_MPS, abs=2 * DT_S)
    assert world.carts[0].speed == 0.0
    assert 9.0 < world.pedestrian_distance_m() < 10.0


def test_stop_wave_through_a_ten_vehicle_platoon() -> None:
    world = TrackWorld(
        TrackWorldConfig(n_vehicles=10, pedestrians=(PedestrianEvent(20.0, 8.0, 6.0),))
    )
    dt = 0.05
    labels, speeds, min_gap = [], [], np.inf
    for _ in range(int(70.0 / dt)):
        world.step(dt)
        s = world.states()
        labels.append(s.abnormal.copy())
        speeds.append(s.speed_mps.copy())
        min_gap = min(min_gap, float(world.bumper_gaps_m().min()))
    ab, v = np.array(labels), np.array(speeds)
    assert min_gap > 2.0
    assert np.all(v.min(axis=0) == 0.0)  # every vehicle stops
    assert np.all(v[-1] > 0.97 * CRUISE_MPS)  # and resumes
    starts = [int(np.flatnonzero(ab[:, k])[0]) for k in range(10)]
    assert all(np.all(np.diff(np.flatnonzero(ab[:, k])) == 1) for k in range(10))
    assert starts == sorted(starts)  # the wave travels backwards through the platoon
    assert not ab[-1].any()
