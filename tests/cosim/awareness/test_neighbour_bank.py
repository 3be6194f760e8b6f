"""The neighbour-limited bank in a run: same numbers as the all-pairs bank where it must be.

A six-vehicle road platoon (the shipped highway platoon, shortened) with an emergency stop of
the leader, run twice on the same seed: once with every vehicle filtering every vehicle, once
with filters only for neighbours heard within 40 m (about two positions each way at the
platoon's ~19 m spacing, so links at the edge come and go with the fading and filters are
retired and re-created).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from awareness_paths import SCENARIOS

from cosim.api import load_scenario, train
from cosim.awareness.by_distance import detection_by_distance
from cosim.engine.completed import CompletedRun
from cosim.run import simulate

PLATOON = SCENARIOS / "highway_platoon.toml"
TRAINING = SCENARIOS / "highway_platoon_training.toml"
SIX = ("mobility.followers=5",)
SHORT = (
    *SIX,
    "scenario.duration_s=30",
    "mobility.pedestrian.time_s=12",
    "awareness.n_particles=60",
)


@pytest.fixture(scope="module")
def platoon_models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("platoon-models") / "six"
    train(load_scenario(TRAINING, [*SIX, "scenario.duration_s=60"]), out)
    return out


def run(models: Path, *overrides: str) -> CompletedRun:
    return simulate(load_scenario(PLATOON, [*SHORT, f"awareness.model_dir={models}", *overrides]))


@pytest.fixture(scope="module")
def both(platoon_models: Path) -> tuple[CompletedRun, CompletedRun]:
    everyone = run(platoon_models, "awareness.neighbours=all")
    near = run(
        platoon_models,
        "awareness.neighbours=radius",
        "awareness.neighbour_radius_m=40",
        "awareness.neighbour_timeout_s=0.3",
    )
    return everyone, near


def pair_rows(done: CompletedRun, i: int, j: int) -> dict[str, np.ndarray]:
    assert done.bank is not None
    v = done.bank.views.columns()
    rows = (v["observer"] == i) & (v["observed"] == j)
    return {
        key: v[key][rows] for key in ("step", "time_s", "theta", "word", "discrete_abnormality")
    }


def first_delivery_s(done: CompletedRun, sender: int, receiver: int) -> float:
    rec = done.sim.log.receptions()
    got = (rec["sender"] == sender) & (rec["receiver"] == receiver) & np.isfinite(rec["rx_time_s"])
    return float(rec["rx_time_s"][got].min())


def test_same_radio_in_both_runs(both: tuple[CompletedRun, CompletedRun]) -> None:
    a, b = (done.sim.log.receptions() for done in both)
    assert np.array_equal(a["rx_time_s"], b["rx_time_s"], equal_nan=True)


def test_filters_created_at_first_hearing_and_never_retired_equal_all_pairs(
    both: tuple[CompletedRun, CompletedRun],
) -> None:
    everyone, near = both
    assert near.bank is not None
    log = near.bank.filter_log
    generations: dict[tuple[int, int], list[list[object]]] = {}
    for row in log:
        generations.setdefault((int(row[0]), int(row[1])), []).append(row)
    kept = [
        pair
        for pair, rows in generations.items()
        if len(rows) == 1
        and rows[0][4] is None
        and rows[0][3] == first_delivery_s(near, pair[1], pair[0])
    ]
    churned = [pair for pair, rows in generations.items() if len(rows) > 1]
    assert len(kept) >= 4 and churned  # both kinds are exercised
    for i, j in kept:
        mine, theirs = pair_rows(near, i, j), pair_rows(everyone, i, j)
        assert mine["step"].size > 100
        for key in mine:  # bit for bit: same draws, same inputs
            assert np.array_equal(mine[key], theirs[key], equal_nan=True), (i, j, key)
    for i in range(6):  # own filters are untouched by the neighbour rule
        mine, theirs = pair_rows(near, i, i), pair_rows(everyone, i, i)
        assert np.array_equal(mine["theta"], theirs["theta"], equal_nan=True)


def test_far_pairs_have_no_filter_and_recreated_filters_draw_a_new_stream(
    both: tuple[CompletedRun, CompletedRun],
) -> None:
    everyone, near = both
    assert near.bank is not None and everyone.bank is not None
    pairs = {(int(r[0]), int(r[1])) for r in near.bank.filter_log}
    # five positions apart (~95 m): heard at 27 Mbps now and then, never within 40 m
    assert (0, 5) not in pairs and (5, 0) not in pairs
    assert pair_rows(everyone, 5, 0)["theta"].size > 0
    counts = near.bank.filter_counts
    assert counts["created"] == 6 + len(near.bank.filter_log)
    assert counts["retired"] == sum(1 for r in near.bank.filter_log if r[4] is not None)
    assert counts["peak_live"] < everyone.bank.filter_counts["peak_live"] == 36
    # a re-created filter restarts from the observation it was created on: its first θ-less
    # step (initialisation) is at a step the earlier generation had already passed
    for row in near.bank.filter_log:
        if int(row[2]) >= 1:
            i, j = int(row[0]), int(row[1])
            rows = pair_rows(near, i, j)
            at = rows["time_s"] == row[3]
            assert at.any() and np.isnan(rows["theta"][at][-1])
            break
    else:
        pytest.fail("no filter was re-created")


def test_evaluated_pairs_are_the_filtered_ones(both: tuple[CompletedRun, CompletedRun]) -> None:
    _, near = both
    assert near.bank is not None
    metrics, _ = near.bank.evaluate()
    names = near.sim.names
    got = {(names.index(m["observer"]), names.index(m["observed"])) for m in metrics}
    logged = {(int(r[0]), int(r[1])) for r in near.bank.filter_log}
    assert got == logged | {(i, i) for i in range(6)}


def test_detection_by_distance_groups_the_filtered_pairs(
    both: tuple[CompletedRun, CompletedRun],
) -> None:
    _, near = both
    assert near.bank is not None
    metrics, _ = near.bank.evaluate()
    out = detection_by_distance(metrics, near.sim.samples.columns(), near.sim.names)
    assert out["own"]["pairs"] == 6
    assert sum(b["pairs"] for b in out["bins"]) == len(metrics) - 6 == len(out["pairs"])
    # a filter only for a neighbour within 40 m: every filtered pair came that close (true
    # positions at the same sample index; the frames' positions are 0.1 s and 2 cm apart)
    s = near.sim.samples.columns()
    names = list(near.sim.names)
    for pair in out["pairs"]:
        a, b = (s["vehicle"] == names.index(pair[key]) for key in ("observer", "observed"))
        gap_m = np.hypot(s["x_m"][a] - s["x_m"][b], s["y_m"][a] - s["y_m"][b])
        assert gap_m.min() < 41.0
    near_bin, far_bin = out["bins"][0], out["bins"][-1]
    assert near_bin["from_m"] < far_bin["from_m"]
    assert near_bin["evidence_ratio_mean"] > far_bin["evidence_ratio_mean"]
