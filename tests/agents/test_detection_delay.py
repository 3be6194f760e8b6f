"""Detection delay, alarms and the metrics beside AUC, on constructed θ series."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score
from sklearn.metrics import roc_curve as sk_roc_curve

from agents.evaluation import (
    EvaluationError,
    alarm_indices,
    alarm_state,
    balanced_accuracy,
    confusion,
    detect,
    detection_metrics,
    evaluation_window,
    roc_curve,
    tpr_at_fpr,
)

DT = 0.1


def series(n: int, onset: int, end: int) -> tuple[np.ndarray, np.ndarray]:
    """Times (k + 0.5) · 0.1 s and labels True on [onset, end)."""
    t = (np.arange(n) + 0.5) * DT
    label = np.zeros(n, dtype=bool)
    label[onset:end] = True
    return t, label


def test_detection_at_the_m_th_consecutive_sample_after_onset() -> None:
    t, label = series(100, 40, 60)
    theta = np.full(100, 0.1)
    theta[42:60] = 0.9  # crosses 2 samples after onset
    found = detect(t, theta, label, 0.4, consecutive=3)
    # samples 42, 43, 44 above: the third is 44, onset is 40 -> 4 samples = 0.4 s
    assert found.delay_s == pytest.approx(0.4)
    assert found.detected_at_s == pytest.approx(t[44])
    assert found.false_alarms == 0
    assert detect(t, theta, label, 0.4, consecutive=1).delay_s == pytest.approx(0.2)


def test_samples_above_threshold_before_onset_do_not_count_towards_detection() -> None:
    t, label = series(100, 40, 60)
    theta = np.full(100, 0.1)
    theta[35:60] = 0.9  # a run that starts 5 samples early (a false alarm) and goes on
    found = detect(t, theta, label, 0.4, consecutive=3)
    assert found.delay_s == pytest.approx(0.2)  # 40, 41, 42 -> index 42
    assert found.false_alarms == 1 and found.false_alarms_before_onset == 1


def test_not_detected_when_the_m_th_sample_falls_after_the_label() -> None:
    t, label = series(100, 40, 60)
    theta = np.full(100, 0.1)
    theta[58:70] = 0.9  # third consecutive sample at 60, already normal
    found = detect(t, theta, label, 0.4, consecutive=3)
    assert found.delay_s is None and found.detected_at_s is None
    assert found.false_alarms == 1  # the alarm at 60 is raised in normal driving
    assert found.false_alarms_before_onset == 0
    assert detect(t, theta, label, 0.4, consecutive=2).delay_s == pytest.approx(1.9)


def test_short_runs_raise_no_alarm_and_false_alarms_per_minute() -> None:
    t, label = series(1200, 1000, 1100)
    theta = np.full(1200, 0.1)
    for start in (100, 300, 500):  # three 3-sample runs in normal driving
        theta[start : start + 3] = 0.8
    theta[700:702] = 0.8  # a 2-sample run: no alarm with m = 3
    found = detect(t, theta, label, 0.5, consecutive=3)
    assert found.false_alarms == 3 and found.false_alarms_before_onset == 3
    assert found.delay_s is None
    normal_minutes = 1100 * DT / 60.0
    assert found.normal_minutes == pytest.approx(normal_minutes)
    assert found.false_alarms_per_minute == pytest.approx(3 / normal_minutes)
    np.testing.assert_array_equal(alarm_indices(theta, 0.5, 3), [102, 302, 502])
    np.testing.assert_array_equal(alarm_indices(theta, 0.5, 2), [101, 301, 501, 701])


def test_detection_time_is_when_the_observer_knew_the_score() -> None:
    t, label = series(50, 10, 30)
    theta = np.where(label, 0.9, 0.1)
    known = t + 0.05  # every score arrived 50 ms after its sample
    found = detect(t, theta, label, 0.4, consecutive=1, known_s=known)
    assert found.delay_s == pytest.approx(0.05)


def test_metrics_beside_auc_against_scikit_learn() -> None:
    rng = np.random.default_rng(5)
    t, label = series(2000, 1500, 1600)
    theta = np.clip(rng.normal(0.2, 0.08, 2000) + 0.4 * label, 0.0, 1.0)
    m = detection_metrics(t, theta, label, 0.4, consecutive=3)
    pred = theta >= 0.4
    assert m["balanced_accuracy"] == pytest.approx(balanced_accuracy_score(label, pred))
    assert m["acc"] == pytest.approx(float(np.mean(pred == label)))
    assert m["acc_never_fire"] == pytest.approx(0.95)
    assert m["abnormal_fraction"] == pytest.approx(0.05)
    fpr, tpr, _ = sk_roc_curve(label, theta)
    assert m["tpr_at_fpr_0.05"] == pytest.approx(float(tpr[fpr <= 0.05].max()))
    assert balanced_accuracy(confusion(theta, label, 0.4)) == m["balanced_accuracy"]
    assert tpr_at_fpr(roc_curve(theta, label), 1.0) == 1.0


def test_evaluation_window_is_centred_on_the_abnormal_interval() -> None:
    _, label = series(1000, 600, 700)
    part = evaluation_window(label, 200)
    assert (part.start, part.stop) == (549, 749)
    assert evaluation_window(label, 0) == slice(0, 1000)
    _, late = series(1000, 950, 1000)
    assert evaluation_window(late, 200) == slice(800, 1000)  # clipped at the end


def alarm_state_loop(scores: np.ndarray, threshold: float, m: int) -> np.ndarray:
    """Reference: walk the series, counting the run of samples at or above the threshold."""
    state = np.zeros(scores.size, dtype=bool)
    run = 0
    for k, value in enumerate(scores):
        run = run + 1 if value >= threshold else 0
        state[k] = run >= m
    return state


def test_alarm_state_is_on_from_the_raising_sample_to_the_end_of_its_run() -> None:
    t, label = series(40, 20, 30)
    theta = np.full(40, 0.1)
    theta[3:5] = 0.8  # 2 samples: no alarm with m = 3
    theta[8:12] = 0.8  # false alarm raised at 10, held through 11
    theta[20:29] = 0.9  # detected at 22, held through 28; the label ends at 29
    theta[30:33] = 0.5  # exactly at the threshold counts: alarm at 32, after the label
    state = alarm_state(theta, 0.5, 3)
    np.testing.assert_array_equal(np.flatnonzero(state), [10, 11, *range(22, 29), 32])
    np.testing.assert_array_equal(np.flatnonzero(np.diff(state.astype(int)) == 1) + 1, [10, 22, 32])
    np.testing.assert_array_equal(alarm_indices(theta, 0.5, 3), [10, 22, 32])
    m = detection_metrics(t, theta, label, 0.5, consecutive=3)
    # errors: 2 false-alarm samples, 2 misses before the alarm (20, 21), 1 miss at 29, 1 at 32
    assert m["acc_alarm_state"] == pytest.approx(1.0 - 6 / 40)
    assert m["acc"] == pytest.approx(1.0 - (2 + 4 + 1 + 3) / 40)
    assert m["false_alarms"] == 2 and m["detection_delay_s"] == pytest.approx(0.2)
    # m = 1 is the per-sample rule
    np.testing.assert_array_equal(alarm_state(theta, 0.5, 1), theta >= 0.5)
    with pytest.raises(EvaluationError):
        alarm_state(theta, 0.5, 0)


def test_alarm_state_equals_a_loop_on_random_series() -> None:
    rng = np.random.default_rng(11)
    for m in (1, 2, 3, 5):
        scores = rng.random(500)
        np.testing.assert_array_equal(alarm_state(scores, 0.4, m), alarm_state_loop(scores, 0.4, m))
