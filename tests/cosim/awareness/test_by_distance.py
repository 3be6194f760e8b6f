"""Detection figures grouped by observer–target distance, on constructed positions and entries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.awareness.by_distance import detection_by_distance, pair_distance_m, summarise


def samples_on_a_line(gaps_m: list[float], n_k: int = 20) -> dict[str, np.ndarray]:
    """Vehicles at fixed x (cumulative gaps), vehicle 0 abnormal at k >= 10 and closer then."""
    xs = np.concatenate([[0.0], np.cumsum(gaps_m)])
    rows = []
    for v, x in enumerate(xs):
        for k in range(n_k):
            abnormal = v == 0 and k >= 10
            rows.append((v, k, x + (5.0 if abnormal else 0.0), 3.0, abnormal))
    v, k, x, y, a = (np.array(c) for c in zip(*rows, strict=True))
    return {"vehicle": v, "k": k, "x_m": x, "y_m": y, "abnormal": a}


def entry(observer: str, observed: str, **figures: object) -> dict[str, object]:
    return {"observer": observer, "observed": observed, **figures}


def test_pair_distance_is_taken_while_the_observed_vehicle_is_abnormal() -> None:
    s = samples_on_a_line([20.0, 30.0])
    assert pair_distance_m(s, 1, 0) == pytest.approx(15.0)  # 20 m, but 15 m while abnormal
    assert pair_distance_m(s, 0, 2) == pytest.approx(47.5)  # 2 never abnormal: all (50, 45)
    assert pair_distance_m(s, 2, 1) == pytest.approx(30.0)
    s["k"][s["vehicle"] == 2] += 100  # no common sample index
    assert math.isnan(pair_distance_m(s, 2, 1))


def test_summarise_counts_and_means() -> None:
    out = summarise(
        [
            entry(
                "a",
                "b",
                auc=0.9,
                detected=True,
                detection_delay_s=0.2,
                evidence_ratio=1.0,
                false_alarms_per_minute=1.0,
                **{"tpr_at_fpr_0.05": 0.8},
            ),
            entry(
                "a",
                "c",
                auc=0.7,
                detected=True,
                detection_delay_s=0.6,
                evidence_ratio=0.5,
                false_alarms_per_minute=3.0,
                **{"tpr_at_fpr_0.05": 0.4},
            ),
            entry(
                "a",
                "d",
                auc=0.5,
                detected=False,
                detection_delay_s=None,
                evidence_ratio=0.0,
                false_alarms_per_minute=0.0,
                **{"tpr_at_fpr_0.05": 0.0},
            ),
            entry("a", "e", auc=None, evidence_ratio=0.3),  # one label class only: not scored
        ]
    )
    assert out["pairs"] == 4 and out["scored_pairs"] == 3 and out["detected"] == 2
    assert out["auc_mean"] == pytest.approx(0.7) and out["auc_min"] == 0.5
    assert out["tpr_at_fpr_0.05_mean"] == pytest.approx(0.4)
    assert out["detection_delay_s_median"] == pytest.approx(0.4)
    assert out["detection_delay_s_mean"] == pytest.approx(0.4)
    assert out["false_alarms_per_minute_mean"] == pytest.approx(4.0 / 3.0)
    assert out["evidence_ratio_mean"] == pytest.approx(1.8 / 4)


def test_bins_group_pairs_by_distance_and_keep_own_views_apart() -> None:
    names = ["v0", "v1", "v2", "v3"]
    s = samples_on_a_line([10.0, 10.0, 40.0])  # x = 0, 10, 20, 60 (v0 at 5 while abnormal)
    metrics = [entry(a, b, auc=0.1 * (i + 1)) for i, (a, b) in enumerate(
        [("v0", "v0"), ("v1", "v0"), ("v2", "v0"), ("v3", "v0"), ("v0", "v3"), ("v3", "v3")]
    )]  # fmt: skip
    out = detection_by_distance(metrics, s, names, bin_m=25.0)
    assert out["own"]["pairs"] == 2 and out["own"]["auc_mean"] == pytest.approx(0.35)
    # v1-v0 at 5 m, v2-v0 at 15 m: bin 0; v3-v0 at 55 m, v0-v3 at 57.5 m (median of 60, 55): bin 2
    assert [(b["from_m"], b["to_m"], b["pairs"]) for b in out["bins"]] == [
        (0.0, 25.0, 2),
        (50.0, 75.0, 2),
    ]
    assert out["bins"][0]["auc_mean"] == pytest.approx(0.25)
    assert out["bins"][1]["auc_mean"] == pytest.approx(0.45)
    assert [p["distance_m"] for p in out["pairs"]] == pytest.approx([5.0, 15.0, 55.0, 57.5])
