"""Train on a simulated 4-lap run, filter a held-out lap and an emergency stop (paper's setting)."""

from __future__ import annotations

import logging

import numpy as np
from sklearn.metrics import roc_auc_score

from agents.evaluation import accuracy, auc
from agents.mjpf import DEFAULT_N_PARTICLES, run
from tests.agents.learning.synthetic import standard_scenario

logger = logging.getLogger(__name__)

N_PARTICLES = DEFAULT_N_PARTICLES
THRESHOLD = 0.4  # the paper's operating threshold


def test_normal_lap_has_low_abnormality() -> None:
    sc = standard_scenario()
    r = run(sc.model, sc.normal_lap.observations, N_PARTICLES, np.random.default_rng(1))
    theta = r.theta[1:]
    mean = float(np.mean(theta))
    logger.info("held-out normal lap: mean θ %.3f, 95th pct %.3f", mean, np.percentile(theta, 95))
    # measured 0.168 (the paper saw ≈ 0.2); 1.1 % of samples above the paper's threshold
    assert mean < 0.2
    assert np.mean(theta > THRESHOLD) < 0.03
    # the filter follows the vehicle: position error small against the 38 m track
    err_m = np.hypot(*(r.updated_state[1:, :2] - sc.normal_lap.observations[1:, :2]).T)
    assert np.median(err_m) < 0.3


def test_emergency_stop_is_detected() -> None:
    sc = standard_scenario()
    r = run(sc.model, sc.stop_run.observations, N_PARTICLES, np.random.default_rng(2))
    theta = r.theta[1:]
    labels = sc.stop_run.abnormal[1:]
    assert labels.sum() > 50
    inside = theta[labels]
    # θ rises above the threshold inside the abnormal interval, and most of it is flagged
    assert inside.max() > THRESHOLD
    assert np.mean(inside > THRESHOLD) > 0.9  # measured 1.00
    first = np.flatnonzero(labels)[0]
    assert np.any(theta[first : first + 10] > THRESHOLD)  # within a second of braking
    area = auc(theta, labels)
    assert abs(area - roc_auc_score(labels, theta)) < 1e-12
    logger.info("stop run: AUC %.3f, ACC@0.4 %.3f", area, accuracy(theta, labels, THRESHOLD))
    # measured AUC 0.992 with the calibrated defaults (0.954 before the position floor fix);
    # ACC 0.83: with ε = 0 the filter does not re-lock at once after the restart, and the
    # seconds of high θ after the label ends are false alarms
    assert area >= 0.97
    assert accuracy(theta, labels, THRESHOLD) > 0.8
