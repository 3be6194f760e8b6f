"""Detection delay, alarms and the metrics beside AUC, on constructed θ series."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score
from sklearn.metrics import roc_curve as sk_roc_curve

from agents.evaluation import (
    alarm_indices,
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
