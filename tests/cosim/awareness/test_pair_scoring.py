"""Scoring a pair on the observed vehicle's grid, detection delay, and the link estimator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score

from cosim.awareness.evaluation import evaluate_pairs, hold_last, pair_series
from cosim.awareness.views import LinkEstimator


def loop_hold_last(values: list[float], initial: float) -> list[float]:
    out, last = [], initial
    for v in values:
        last = v if np.isfinite(v) else last
        out.append(last)
    return out


def test_hold_last_equals_a_loop() -> None:
    rng = np.random.default_rng(3)
    values = rng.random(500)
    values[rng.random(500) < 0.4] = np.nan
    values[:5] = np.nan
    assert hold_last(values, 0.0).tolist() == loop_hold_last(values.tolist(), 0.0)


def grid(k: int, labels: list[bool]) -> dict[str, np.ndarray]:
    return {
        "vehicle": np.zeros(k, dtype=np.int64),
        "k": np.arange(k),
        "time_s": np.arange(k) * 0.1 + 0.05,
        "abnormal": np.asarray(labels),
    }


def views(rows: list[tuple[int, int, int, float, float]]) -> dict[str, np.ndarray]:
    obs, obd, step, t, theta = zip(*rows, strict=True)
    return {
        "observer": np.asarray(obs),
        "observed": np.asarray(obd),
        "step": np.asarray(step),
        "time_s": np.asarray(t),
        "theta": np.asarray(theta),
    }


def test_lost_samples_hold_the_observers_last_theta() -> None:
    samples = grid(6, [False, False, True, True, False, False])
    # observer 1 got samples 1, 2 (late) and 4; 0 initialised (NaN), 3 and 5 were lost
    v = views(
        [
            (1, 0, 0, 0.06, np.nan),
            (1, 0, 1, 0.16, 0.2),
            (1, 0, 2, 0.31, 0.9),
            (1, 0, 4, 0.46, 0.1),
            (0, 0, 3, 0.35, 0.7),
        ]
    )
    series = pair_series(v, samples, observer=1, observed=0)
    assert series.score.tolist() == [0.0, 0.2, 0.9, 0.9, 0.1, 0.1]
    assert series.evidence.tolist() == [False, True, True, False, True, False]
    assert series.label.tolist() == [False, False, True, True, False, False]
    # onset at sample 2 (0.25 s); its θ 0.9 was computed at 0.31 s, when the observer knew it
    assert series.known_s.tolist() == pytest.approx([0.05, 0.16, 0.31, 0.35, 0.46, 0.55])
    metrics, _ = evaluate_pairs(v, samples, ["a", "b"], [0.4, 0.4], consecutive=1)
    seen = next(m for m in metrics if (m["observer"], m["observed"]) == ("b", "a"))
    assert seen["detection_delay_s"] == pytest.approx(0.06)
    metrics, _ = evaluate_pairs(v, samples, ["a", "b"], [0.4, 0.4], consecutive=3)
    seen = next(m for m in metrics if (m["observer"], m["observed"]) == ("b", "a"))
    assert seen["detection_delay_s"] is None and not seen["detected"]  # label ends first


def test_pair_metrics_match_sklearn() -> None:
    rng = np.random.default_rng(5)
    k = 400
    labels = np.zeros(k, dtype=bool)
    labels[150:200] = True
    theta = np.clip(rng.normal(0.3, 0.1, k) + 0.4 * labels, 0, 1)
    samples = {
        "vehicle": np.zeros(k, dtype=np.int64),
        "k": np.arange(k),
        "time_s": np.arange(k) * 0.1,
        "abnormal": labels,
    }
    v = views([(0, 0, i, i * 0.1, float(theta[i])) for i in range(k)])
    metrics, curves = evaluate_pairs(v, samples, ["leader"], [0.4])
    assert metrics[0]["auc"] == pytest.approx(roc_auc_score(labels, theta), abs=1e-12)
    assert metrics[0]["acc"] == pytest.approx(np.mean((theta >= 0.4) == labels))
    assert metrics[0]["abnormal_from_s"] == pytest.approx(15.0)
    assert metrics[0]["threshold"] == 0.4
    assert curves[(0, 0)][1] is not None


def test_link_estimator_counts_what_never_arrived() -> None:
    est = LinkEstimator(n_vehicles=3, window=10)
    for k in range(20):
        if k % 4:  # one in four lost from vehicle 1
            est.hear(1, k, (3.0 * k, 0.0))
    assert est.loss_ratio(1, 20) == pytest.approx(0.2)  # indices 10..19 minus 12 and 16
    assert est.loss_ratio(2, 20) == 1.0  # never heard: a dead link, not a perfect one
    assert est.worst_loss_ratio(0, 20) == 1.0
    assert est.loss_ratio(1, 30) == 1.0  # vehicle 1 fell silent after its sample 19
    assert est.farthest_m(0, (0.0, 0.0)) == pytest.approx(57.0)
    assert LinkEstimator(2, 10).worst_loss_ratio(0, 0) == 0.0


def test_lost_sample_policies_on_a_constructed_delivery_pattern() -> None:
    samples = grid(8, [False, False, False, True, True, True, False, False])
    # delivered: 1, 2, 4, 6 (0 initialises with NaN; 3, 5 and 7 lost)
    v = views(
        [
            (1, 0, 0, 0.06, np.nan),
            (1, 0, 1, 0.16, 0.1),
            (1, 0, 2, 0.26, 0.2),
            (1, 0, 4, 0.46, 0.8),
            (1, 0, 6, 0.66, 0.3),
        ]
    )
    held = pair_series(v, samples, observer=1, observed=0)
    assert held.with_policy("hold").score.tolist() == [0.0, 0.1, 0.2, 0.2, 0.8, 0.8, 0.3, 0.3]
    assert held.with_policy("zero").score.tolist() == [0.0, 0.1, 0.2, 0.0, 0.8, 0.0, 0.3, 0.0]
    dropped = held.with_policy("drop")
    assert dropped.score.tolist() == [0.1, 0.2, 0.8, 0.3]
    assert dropped.label.tolist() == [False, False, True, False]
    with pytest.raises(ValueError, match="policy"):
        held.with_policy("guess")
    metrics, _ = evaluate_pairs(v, samples, ["a", "b"], [0.5, 0.5], policy="zero")
    seen = next(m for m in metrics if (m["observer"], m["observed"]) == ("b", "a"))
    side = seen["lost_sample_policies"]
    assert seen["auc"] == side["zero"]["auc"]  # the main figures follow the chosen policy
    # hold: abnormal {0.2, 0.8, 0.8} vs normal {0, 0.1, 0.2, 0.3, 0.3}
    assert side["hold"]["auc"] == pytest.approx(roc_auc_score(samples["abnormal"], held.score))
    assert side["drop"]["auc"] == pytest.approx(1.0)
    assert side["zero"]["acc"] == pytest.approx(6 / 8)


def test_zero_observation_feed_processes_each_lost_sample_as_zeros(model_dir: Path) -> None:
    from agents.mjpf import MJPF
    from cosim.awareness.bank import step_through_gap
    from cosim.awareness.models import load_models

    model = load_models(model_dir).models[0]
    obs = np.array([[3.6, 0.0, 0.0, 130.0], [3.8, 0.0, 0.0, 128.0], [4.1, 0.0, 0.0, 131.0]])
    fed = MJPF(model, 50, np.random.default_rng(4))
    by_hand = MJPF(model, 50, np.random.default_rng(4))
    fed.step(obs[0])
    by_hand.step(obs[0])
    got = step_through_gap(fed, 4, obs[2], zero_fill=True)  # samples 1-3 lost, 4 delivered
    want = [by_hand.step(np.zeros(4)) for _ in range(3)] + [by_hand.step(obs[2])]
    assert [r.step for r in got] == [1, 2, 3, 4]
    assert all(r.observed for r in got)  # the zeros were used as observations
    assert [r.theta for r in got] == [r.theta for r in want]
    assert got[0].theta > 0.99  # an all-zero observation is far from anything learned
    held = MJPF(model, 50, np.random.default_rng(4))
    held.step(obs[0])
    skipped = step_through_gap(held, 4, obs[2], zero_fill=False)
    assert [r.observed for r in skipped] == [False, False, False, True]
