"""Sensor channels a recorded log lacks, derived from its positions (and speeds) over time.

For one vehicle sampled at irregular times ``t_k``:

- **smoothing** (optional): x and y are replaced by a Gaussian-kernel average over time with
  standard deviation ``smoothing_s`` (weights ``exp(−(t_k − t_j)² / 2σ²)``, truncated at 4σ).
  It only feeds the derivatives; the radio keeps the recorded positions.
- **velocity** ``(ẋ, ẏ)`` and **acceleration** ``(ẍ, ÿ)``: :func:`numpy.gradient` on the
  irregular time axis (second-order central differences inside, first-order at the ends).
- **speed** ``v = |(ẋ, ẏ)|``; **heading** ``atan2(ẏ, ẋ)``, held from the last moving sample
  while ``v`` is below ``STANDSTILL_MPS`` (back-filled before the first).
- **longitudinal acceleration** ``dv/dt`` (gradient of the speed series, recorded or derived).
- **curvature** ``κ = (ẋ·ÿ − ẏ·ẍ) / v³`` (signed, left positive; 0 at standstill) and the
  **steering angle** of highway-env's kinematic bicycle model (:mod:`agents.motion`), whose
  heading rate is ``v·sin β / (L/2)`` with ``β = atan(tan δ / 2)``: hence
  ``β = asin(κ·L/2)`` and ``δ = atan(2·tan β)``, ``L`` the wheelbase (``|κ·L/2|`` clipped at 1).
- **rotor power** from speed and acceleration with :func:`agents.sensing.rotor_power_w_array`,
  the formula the sensors use for simulated vehicles.
"""

from __future__ import annotations

import numpy as np

from agents.vehicle import FloatArray

STANDSTILL_MPS = 1e-3
"""Below this speed (m/s) the heading is held and the curvature is 0."""


def smooth_series(times_s: FloatArray, values: FloatArray, sigma_s: float) -> FloatArray:
    """Gaussian-kernel average of ``values`` (T,) over irregular ``times_s`` (T,), σ in s.

    ``sigma_s = 0`` returns a copy. The kernel is truncated at 4σ.
    """
    t = np.asarray(times_s, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if sigma_s <= 0.0 or t.size < 2:
        return v.copy()
    half = 4.0 * sigma_s + 1e-9  # a grid point at exactly 4σ is kept on both sides
    lo = np.searchsorted(t, t - half, side="left")
    hi = np.searchsorted(t, t + half, side="right")
    out = np.empty_like(v)
    for k in range(t.size):
        window = slice(int(lo[k]), int(hi[k]))
        w = np.exp(-0.5 * ((t[window] - t[k]) / sigma_s) ** 2)
        out[k] = float(np.dot(w, v[window]) / w.sum())
    return out


def _gradient(values: FloatArray, times_s: FloatArray) -> FloatArray:
    if values.size < 2:
        return np.zeros_like(values)
    if values.size >= 3:
        return np.asarray(np.gradient(values, times_s, edge_order=2), dtype=np.float64)
    return np.asarray(np.gradient(values, times_s, edge_order=1), dtype=np.float64)


def hold_heading(heading_rad: FloatArray, moving: np.ndarray) -> FloatArray:
    """``heading_rad`` with the samples where ``~moving`` replaced by the last moving one."""
    out = np.asarray(heading_rad, dtype=np.float64).copy()
    idx = np.flatnonzero(moving)
    if idx.size == 0:
        return np.zeros_like(out)
    last = np.maximum.accumulate(np.where(moving, np.arange(out.size), -1))
    last = np.where(last < 0, idx[0], last)
    return out[last]


def steering_from_curvature_rad(curvature_per_m: FloatArray, wheelbase_m: float) -> FloatArray:
    """Steering angle δ (rad) of the kinematic bicycle model that drives curvature κ (1/m)."""
    s = np.clip(np.asarray(curvature_per_m, dtype=np.float64) * wheelbase_m / 2.0, -1.0, 1.0)
    beta = np.arcsin(s)
    return np.asarray(np.arctan(2.0 * np.tan(beta)), dtype=np.float64)


def derive_kinematics(
    times_s: FloatArray,
    x_m: FloatArray,
    y_m: FloatArray,
    wheelbase_m: float,
    smoothing_s: float = 0.0,
    speed_mps: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Speed, heading, acceleration, curvature and steering of one vehicle's positions.

    Parameters
    ----------
    times_s : ndarray, shape (T,)
        Strictly increasing sample times (s).
    x_m, y_m : ndarray, shape (T,)
        Positions (m).
    wheelbase_m : float
        Bicycle-model wheelbase L (m).
    smoothing_s : float
        Gaussian smoothing σ of the positions before differentiating (s); 0 = none.
    speed_mps : ndarray, shape (T,), optional
        Recorded speed; when given, the acceleration is its derivative.

    Returns
    -------
    dict of str to ndarray (T,)
        ``speed_mps``, ``heading_rad``, ``accel_mps2``, ``curvature_per_m``, ``steering_rad``.
    """
    t = np.asarray(times_s, dtype=np.float64)
    xs = smooth_series(t, x_m, smoothing_s)
    ys = smooth_series(t, y_m, smoothing_s)
    vx, vy = _gradient(xs, t), _gradient(ys, t)
    ax, ay = _gradient(vx, t), _gradient(vy, t)
    speed = np.hypot(vx, vy)
    moving = speed > STANDSTILL_MPS
    heading = hold_heading(np.arctan2(vy, vx), moving)
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(
            moving, (vx * ay - vy * ax) / np.maximum(speed, STANDSTILL_MPS) ** 3, 0.0
        )
    v = speed if speed_mps is None else np.asarray(speed_mps, dtype=np.float64)
    return {
        "speed_mps": speed,
        "heading_rad": heading,
        "accel_mps2": _gradient(v, t),
        "curvature_per_m": curvature,
        "steering_rad": steering_from_curvature_rad(curvature, wheelbase_m),
    }
