"""Lost-sample policies applied live (filter side) against the same policies scored from records."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from awareness_paths import EMERGENCY, SHORT

from cosim.api import load_scenario
from cosim.awareness.evaluation import evaluate_pairs, pair_series, real_rows
from cosim.awareness.gaps import GapFill, flush_all
from cosim.awareness.views import ViewLog, ViewSource
from cosim.run import simulate

# the filter's outputs for samples 0-9 of vehicle 0 in observer 1: (step, θ, time it had it)
# 0 initialises (NaN), 3 and 4 lost (predicted through: NaN), 5 delivered, 6 lost, 7 delivered,
# 8 and 9 lost after the last frame (never stepped: filled when the run ends)
FILTER_ROWS = [
    (0, math.nan, 0.051),
    (1, 0.2, 0.151),
    (2, 0.7, 0.251),
    (3, math.nan, 0.551),
    (4, math.nan, 0.551),
    (5, 0.6, 0.551),
    (6, math.nan, 0.751),
    (7, 0.1, 0.751),
]
LABELS = [False, False, True, True, True, True, False, False, False, False]
# derived by hand from the rows above
BY_HAND = {
    "hold": [0.0, 0.2, 0.7, 0.7, 0.7, 0.6, 0.6, 0.1, 0.1, 0.1],
    "zero": [0.0, 0.2, 0.7, 0.0, 0.0, 0.6, 0.0, 0.1, 0.0, 0.0],
    "drop": [0.2, 0.7, 0.6, 0.1],
}
# when the observer had each sample's score: arrival for delivered ones, the sample time else
KNOWN_BY_HAND = {
    "hold": [0.05, 0.151, 0.251, 0.35, 0.45, 0.551, 0.65, 0.751, 0.85, 0.95],
    "drop": [0.151, 0.251, 0.551, 0.751],
}


def constructed_records(live: str | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """The θ log of FILTER_ROWS (with a live policy's rows if ``live``) and the sample grid."""
    log = ViewLog()
    fill = GapFill(live, log, 1, 0) if live else None
    for step, theta, t in FILTER_ROWS:
        log.rows.append((1, 0, step, t, theta, math.nan, 0, ViewSource.REMOTE_FILTER))
        if fill is not None:
            fill.report(step, theta, t)
    samples = {
        "vehicle": np.zeros(10, dtype=np.int64),
        "k": np.arange(10),
        "time_s": np.arange(10) * 0.1 + 0.05,
        "abnormal": np.asarray(LABELS),
    }
    if fill is not None:
        flush_all({(1, 0): fill}, samples)
    return log.columns(), samples


@pytest.mark.parametrize("policy", ["hold", "zero", "drop"])
def test_each_policy_gives_the_hand_derived_theta_series(policy: str) -> None:
    views, samples = constructed_records(None)
    scored = pair_series(views, samples, 1, 0).with_policy(policy)
    assert scored.score.tolist() == pytest.approx(BY_HAND[policy])
    views_live, _ = constructed_records(policy)
    live = pair_series(views_live, samples, 1, 0).with_policy("drop")
    assert live.score.tolist() == pytest.approx(BY_HAND[policy])
    assert live.label.tolist() == scored.label.tolist()
    if policy in KNOWN_BY_HAND:
        assert scored.known_s.tolist() == pytest.approx(KNOWN_BY_HAND[policy])
        assert live.known_s.tolist() == pytest.approx(KNOWN_BY_HAND[policy])
    filled = int(np.count_nonzero(views_live["source"] == ViewSource.GAP_FILLED))
    assert filled == {"hold": 6, "zero": 6, "drop": 0}[policy]  # samples 0, 3, 4, 6, 8, 9
    # the evidence ratio counts the filter's own θ only, whatever the live policy reported
    assert pair_series(real_rows(views_live), samples, 1, 0).evidence.sum() == 4


def test_gap_fill_refuses_a_scoring_only_name() -> None:
    with pytest.raises(ValueError, match="live lost-sample policy"):
        GapFill("zero_observation", ViewLog(), 1, 0)


# A lossy shortened emergency stop: 3 dBm, K = 0 at 27 Mbps loses ~30 % of the leader's frames.
LOSSY = (*SHORT, "radio.tx_power_dbm=3", "channel.k_factor=0", "radio.data_rate_mbps=27")
COMPARED = (
    "auc",
    "acc",
    "balanced_accuracy",
    "tpr_at_fpr_0.05",
    "detection_delay_s",
    "detected",
    "false_alarms",
    "false_alarms_per_minute",
    "mean_theta_normal",
    "mean_theta_abnormal",
    "samples",
    "evidence_ratio",
)


@pytest.fixture(scope="module")
def scored_from_records(model_dir: Path) -> Any:
    done = simulate(load_scenario(EMERGENCY, [*LOSSY, f"awareness.model_dir={model_dir}"]))
    assert done.bank is not None
    return done


def follower_of_leader(metrics: list[dict[str, Any]]) -> dict[str, Any]:
    (m,) = [m for m in metrics if (m["observer"], m["observed"]) == ("follower", "leader")]
    return m


@pytest.mark.parametrize("policy", ["hold", "drop", "zero"])
def test_records_scoring_equals_a_run_applying_the_policy_live(
    model_dir: Path, scored_from_records: Any, policy: str
) -> None:
    bank = scored_from_records.bank
    records = follower_of_leader(bank.evaluate()[0])
    assert 0.15 < 1.0 - records["evidence_ratio"] < 0.5  # the link really loses frames
    rescored, _ = evaluate_pairs(
        bank.views.columns(),
        scored_from_records.sim.samples.columns(),
        scored_from_records.sim.names,
        bank.thresholds,
        consecutive=3,
        policy=policy,
    )
    want = follower_of_leader(rescored)
    overrides = [*LOSSY, f"awareness.model_dir={model_dir}", "awareness.lost_samples_live=true"]
    done = simulate(load_scenario(EMERGENCY, [*overrides, f"awareness.lost_samples={policy}"]))
    assert done.bank is not None
    live = follower_of_leader(done.bank.evaluate()[0])
    for key in COMPARED:
        assert live[key] == pytest.approx(want[key], rel=0, abs=1e-12), key
    side = records["lost_sample_policies"][policy]
    assert live["lost_sample_policies"] == {policy: side}
    # the same radio and filters: the live rows are the records' rows plus the policy's
    real = real_rows(done.bank.views.columns())
    for name, column in bank.views.columns().items():
        np.testing.assert_array_equal(real[name], column, err_msg=name)
