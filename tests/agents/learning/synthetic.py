"""Synthetic vehicle data for the learning/MJPF tests (not part of the library).

A cart laps a 38 m × 33 m rounded-rectangle track at about 1.7 m/s (slower in the corners),
sampled at 10 Hz (≈800 samples per lap). Observations are [x_m, y_m, steering_rad, power_w] with
small sensor noise; steering follows the (lagged) path curvature through a bicycle model and power
is P = m·v·(a + g·c_rr) + ½ρ·C_dA·v³. The emergency-stop variant brakes hard to 0, waits, then
re-accelerates; braking, stopped and re-accelerating samples are labelled abnormal.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from agents.learning import DBNModel, TrainConfig, train

DT_S = 0.1
TRACK_LENGTH_M = 38.0
TRACK_WIDTH_M = 33.0
CORNER_RADIUS_M = 5.0
CRUISE_SPEED_MPS = 1.7
CORNER_SPEED_MPS = 1.45
WHEELBASE_M = 1.8
MASS_KG = 500.0
ROLLING_COEFF = 0.015
AIR_DENSITY_KGPM3 = 1.2
DRAG_AREA_M2 = 0.8
GRAVITY_MPS2 = 9.81
POSITION_NOISE_M = 0.02
STEERING_NOISE_RAD = 0.003
POWER_NOISE_W = 3.0


@dataclass(frozen=True)
class SyntheticRun:
    """A simulated run: observations (T, 4) [x_m, y_m, steering_rad, power_w], labels (T,)."""

    observations: NDArray[np.float64]
    abnormal: NDArray[np.bool_]
    speed_mps: NDArray[np.float64]
    dt_s: float = DT_S


def _track_segments() -> list[tuple[str, float]]:
    r = CORNER_RADIUS_M
    straight_x = TRACK_LENGTH_M - 2 * r
    straight_y = TRACK_WIDTH_M - 2 * r
    arc = 0.5 * np.pi * r
    return [("s", straight_x), ("c", arc), ("s", straight_y), ("c", arc)] * 2


def perimeter_m() -> float:
    """Length of one lap, m."""
    return float(sum(length for _, length in _track_segments()))


def track_pose(arc_m: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Position (x_m, y_m) and curvature (1/m) at arc lengths along the closed track."""
    r = CORNER_RADIUS_M
    s = np.mod(arc_m, perimeter_m())
    x = np.empty_like(s)
    y = np.empty_like(s)
    kappa = np.zeros_like(s)
    # walk the segments counter-clockwise from (r, 0) heading +x
    px, py, heading = r, 0.0, 0.0
    start = 0.0
    for kind, length in _track_segments():
        m = (s >= start) & (s < start + length)
        u = s[m] - start
        if kind == "s":
            x[m] = px + u * np.cos(heading)
            y[m] = py + u * np.sin(heading)
            px, py = px + length * np.cos(heading), py + length * np.sin(heading)
        else:
            cx, cy = px - r * np.sin(heading), py + r * np.cos(heading)
            ang = heading - 0.5 * np.pi + u / r
            x[m] = cx + r * np.cos(ang)
            y[m] = cy + r * np.sin(ang)
            kappa[m] = 1.0 / r
            heading += 0.5 * np.pi
            px, py = cx + r * np.cos(heading - 0.5 * np.pi), cy + r * np.sin(heading - 0.5 * np.pi)
        start += length
    return x, y, kappa


def simulate_run(
    n_laps: float,
    rng: np.random.Generator,
    stop_at_s: float | None = None,
    brake_mps2: float = 3.0,
    wait_s: float = 4.0,
    reaccel_mps2: float = 0.6,
    start_arc_m: float = 0.0,
) -> SyntheticRun:
    """Simulate ``n_laps`` laps (optionally with an emergency stop at ``stop_at_s``)."""
    n = round(n_laps * perimeter_m() / (0.93 * CRUISE_SPEED_MPS) / DT_S)
    arc = start_arc_m
    speed = CRUISE_SPEED_MPS
    kappa_lag = 0.0
    phase = "cruise"
    wait_left = wait_s
    arcs = np.empty(n)
    speeds = np.empty(n)
    accels = np.empty(n)
    kappas = np.empty(n)
    abnormal = np.zeros(n, dtype=bool)
    for k in range(n):
        t = k * DT_S
        _, _, kappa_now = track_pose(np.array([arc]))
        kappa_lag += (kappa_now[0] - kappa_lag) * DT_S / 0.6
        slow_down = (CRUISE_SPEED_MPS - CORNER_SPEED_MPS) * kappa_lag * CORNER_RADIUS_M
        target = CRUISE_SPEED_MPS - slow_down
        if phase == "cruise" and stop_at_s is not None and t >= stop_at_s:
            phase = "brake"
        if phase == "cruise":
            accel = np.clip((target - speed) / 1.0, -0.5, 0.5)
        elif phase == "brake":
            accel = -min(brake_mps2, speed / DT_S)
            if speed + accel * DT_S <= 1e-9:
                phase = "stopped"
        elif phase == "stopped":
            accel = 0.0
            wait_left -= DT_S
            if wait_left <= 0.0:
                phase = "reaccel"
        else:
            accel = min(reaccel_mps2, (target - speed) / DT_S)
            if speed >= 0.97 * target:
                phase = "done"
        if phase == "done":
            accel = np.clip((target - speed) / 1.0, -0.5, 0.5)
        abnormal[k] = phase in ("brake", "stopped", "reaccel")
        arcs[k], speeds[k], accels[k], kappas[k] = arc, speed, accel, kappa_lag
        speed = max(speed + accel * DT_S, 0.0)
        arc += speed * DT_S
    x, y, _ = track_pose(arcs)
    steering = np.arctan(WHEELBASE_M * kappas)
    power = MASS_KG * speeds * (accels + GRAVITY_MPS2 * ROLLING_COEFF) + (
        0.5 * AIR_DENSITY_KGPM3 * DRAG_AREA_M2 * speeds**3
    )
    obs = np.column_stack([x, y, steering, power])
    noise = rng.standard_normal(obs.shape) * np.array(
        [POSITION_NOISE_M, POSITION_NOISE_M, STEERING_NOISE_RAD, POWER_NOISE_W]
    )
    return SyntheticRun(observations=obs + noise, abnormal=abnormal, speed_mps=speeds)


@dataclass(frozen=True)
class Scenario:
    """The standard data set of the tests: training run, model, held-out normal lap, stop run."""

    training: SyntheticRun
    model: DBNModel
    normal_lap: SyntheticRun
    stop_run: SyntheticRun


@cache
def standard_scenario() -> Scenario:
    """Perimeter monitoring (4 laps) -> model; a held-out lap; a run with an emergency stop.

    Computed once per test process (training takes about a second).
    """
    training = simulate_run(4, np.random.default_rng(100))
    model = train(
        training.observations,
        DT_S,
        TrainConfig(column_names=("x_m", "y_m", "steering_rad", "power_w")),
        np.random.default_rng(101),
    )
    normal_lap = simulate_run(1, np.random.default_rng(102), start_arc_m=17.0)
    stop_run = simulate_run(1.2, np.random.default_rng(103), stop_at_s=40.0)
    return Scenario(training=training, model=model, normal_lap=normal_lap, stop_run=stop_run)
