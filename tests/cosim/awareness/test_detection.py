"""Detection quality of the bank of filters on the emergency stop, and its trend with K."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from awareness_paths import EMERGENCY, SHORT

from cosim.api import load_scenario
from cosim.run import simulate


def metrics_of(scenario_overrides: list[str]) -> dict[tuple[str, str], dict[str, object]]:
    done = simulate(load_scenario(EMERGENCY, scenario_overrides))
    assert done.bank is not None
    metrics, _ = done.bank.evaluate()
    return {(str(m["observer"]), str(m["observed"])): m for m in metrics}


def test_default_emergency_stop_is_detected_by_both_vehicles(model_dir: Path) -> None:
    """A floor a broken filter fails: seed 1, no loss, the calibrated defaults.

    Measured with these models: the follower's view of the leader AUC 0.999, TPR 1.0 at
    FPR ≤ 0.05, balanced accuracy 0.99, delay 0.2 s (3 samples), 0.35 false alarms per minute,
    mean normal θ 0.16; the follower's own model AUC 0.96.
    """
    m = metrics_of([f"awareness.model_dir={model_dir}", "radio.ideal=true"])
    seen_leader = m[("follower", "leader")]
    own_follower = m[("follower", "follower")]
    assert float(seen_leader["auc"]) >= 0.98
    assert float(seen_leader["tpr_at_fpr_0.05"]) >= 0.95
    assert float(seen_leader["balanced_accuracy"]) >= 0.95
    assert float(seen_leader["acc"]) > float(seen_leader["acc_never_fire"])
    assert float(seen_leader["mean_theta_normal"]) <= 0.2
    assert seen_leader["detected"]
    # three samples in a row from the onset: two sample periods (0.2 s, up to the sampling
    # instants' jitter), and well before the stop ends
    assert 0.19 <= float(seen_leader["detection_delay_s"]) < 1.0
    assert float(seen_leader["false_alarms_per_minute"]) < 1.0
    # the paper's rule: twice the mean θ of the held-out normal run (about 0.2 by calibration)
    assert 0.25 < float(seen_leader["threshold"]) < 0.4
    # the follower's own model registers its own slow-down
    assert float(own_follower["auc"]) >= 0.9
    assert float(own_follower["mean_theta_abnormal"]) > float(own_follower["mean_theta_normal"])


def test_auc_does_not_increase_as_k_decreases(model_dir: Path) -> None:
    """Mean AUC of the follower's view of the leader over 3 seeds, at a ~10 dB link margin."""
    k_factors = (3.0, 2.6, 1.8, 0.0)
    auc = np.empty((len(k_factors), 3))
    for a, k in enumerate(k_factors):
        for b, seed in enumerate((1, 2, 3)):
            m = metrics_of(
                [
                    *SHORT,
                    f"awareness.model_dir={model_dir}",
                    "radio.tx_power_dbm=3",
                    f"channel.k_factor={k}",
                    f"scenario.seed={seed}",
                ]
            )
            auc[a, b] = float(m[("follower", "leader")]["auc"])
    mean = auc.mean(axis=1)
    noise = auc.std(axis=1, ddof=1) / np.sqrt(auc.shape[1])
    for hi, lo in zip(range(len(k_factors) - 1), range(1, len(k_factors)), strict=True):
        # AUC is near 1 at these K (0.997-0.999), where seed noise underestimates itself
        tolerance = 2 * np.hypot(noise[hi], noise[lo]) + 5e-3
        assert mean[lo] <= mean[hi] + tolerance, (k_factors[lo], mean)
    # measured 0.997-0.999 at every K: the calibrated filter holds its last θ through the losses
    # of this ~10 dB margin without losing the ranking, so Rayleigh is no longer clearly worse
    # (the old defaults gave 0.87 -> 0.83); the trend test above is what remains


DOUBLED_NOISE = (
    "sensing.position_noise_m=0.04",
    "sensing.steering_noise_rad=0.004",
    "sensing.power_noise_w=20.0",
)
"""Twice the training run's sensor noise (benchmarks/bench_detection.py's ``noise`` family)."""


def test_noise_adaptation_keeps_the_normal_level_when_the_sensors_are_twice_as_noisy(
    model_dir: Path,
) -> None:
    """The threshold comes from a held-out run with the training noise; without adaptation
    the noisier normal samples exceed it (measured: normal θ 0.29, ACC 0.66 against 0.87 for
    a detector that never fires, 20 false alarms per minute); with the default window the
    filter widens R by the measured noise ratio (normal θ 0.15, ACC 0.97, 2.3 per minute)."""
    base = [f"awareness.model_dir={model_dir}", "radio.ideal=true", *SHORT, *DOUBLED_NOISE]
    on = metrics_of(base)[("follower", "leader")]
    assert float(on["mean_theta_normal"]) <= 0.18
    assert float(on["acc"]) >= float(on["acc_never_fire"]) + 0.08
    assert float(on["false_alarms_per_minute"]) < 4.0
    assert float(on["auc"]) >= 0.98
    off = metrics_of([*base, "awareness.noise_window=0"])[("follower", "leader")]
    assert float(off["mean_theta_normal"]) > 0.25
    assert float(off["acc"]) < float(off["acc_never_fire"])
