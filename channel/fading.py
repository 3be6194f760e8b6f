"""Small-scale fading models: a linear power gain ζ per frame and link, E[ζ] = 1.

Each call draws ``size`` independent gains from the caller's :class:`numpy.random.Generator`;
the models hold no random state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from channel.params import Problems, derived, param, raise_if_any
from channel.protocols import FloatArray

K_CONVENTIONS: tuple[str, ...] = ("linear", "db", "amplitude")
"""How a Rician ``k_factor`` is read: a linear power ratio, dB, or an amplitude ratio."""


def effective_k_factor(k_factor: float, convention: str) -> float:
    """The linear power ratio ``K_eff`` (LOS to diffuse power) meant by ``k_factor``.

    ``"linear"``: ``K_eff = K``; ``"db"``: ``K_eff = 10^(K/10)``; ``"amplitude"`` (the ratio of
    the LOS amplitude to the diffuse RMS amplitude): ``K_eff = K²``. Every convention keeps
    the fading power at unit mean; only the split between LOS and diffuse power changes.
    """
    if convention == "db":
        return 10.0 ** (k_factor / 10.0)
    if convention == "amplitude":
        return k_factor * k_factor
    return k_factor


def k_factor_problems(k_factor: float, convention: str) -> Problems:
    """Problems with a ``(k_factor, k_convention)`` pair, as ``(key, message)``."""
    if convention not in K_CONVENTIONS:
        return [("k_convention", f"must be one of {', '.join(K_CONVENTIONS)}, got {convention!r}")]
    if convention == "db":
        if not (-math.inf < k_factor < math.inf):
            return [("k_factor", f"must be a finite number of dB, got {k_factor!r}")]
    elif not (0.0 <= k_factor < math.inf):
        return [("k_factor", f"must be a finite {convention} ratio ≥ 0, got {k_factor!r}")]
    return []


@dataclass(frozen=True)
class NoFading:
    """No small-scale fading: ζ = 1 for every link (the received power is the path-loss mean)."""

    def validate(self) -> Problems:
        """No parameters, so never a problem."""
        return []

    def power_gain(self, rng: np.random.Generator, size: int) -> FloatArray:
        """``size`` ones (the generator is not advanced)."""
        return np.ones(size, dtype=np.float64)


@dataclass(frozen=True)
class RayleighFading:
    """Rayleigh fading (no line of sight): ζ ~ Exponential(1)."""

    def validate(self) -> Problems:
        """No parameters, so never a problem."""
        return []

    def power_gain(self, rng: np.random.Generator, size: int) -> FloatArray:
        """``size`` draws of ζ ~ Exp(1), shape (size,)."""
        return rng.standard_exponential(size)


@dataclass(frozen=True)
class RicianFading:
    """Rician fading, exact: ``h = √(K/(K+1)) + √(1/(K+1)) (x + i y)/√2``, ``ζ = |h|²``.

    ``x, y`` are independent standard normals, so ``E[ζ] = 1`` and
    ``E[ζ²] = (2 + 4K + K²)/(K+1)²``. ``K = 0`` is Rayleigh. ``K`` here is the linear
    ``K_eff`` of ``k_factor`` read in ``k_convention`` (:func:`effective_k_factor`).
    """

    k_factor: float = param(
        3.0, "Rician K factor, line-of-sight to scattered power (see k_convention)"
    )
    k_convention: str = param(
        "linear", f"how k_factor is read: {', '.join(K_CONVENTIONS)} (K_eff = K, 10^(K/10), K²)"
    )
    _los_over_sigma: float = derived()
    _sigma2: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        return k_factor_problems(self.k_factor, self.k_convention)

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        # h = σ (x + √K/(K+1)/σ + i y) with σ² = 1/(2(K+1)): shift x, then scale |·|² once.
        k = effective_k_factor(self.k_factor, self.k_convention)
        sigma2 = 0.5 / (k + 1.0)
        los = math.sqrt(k / (k + 1.0))
        object.__setattr__(self, "_los_over_sigma", los / math.sqrt(sigma2))
        object.__setattr__(self, "_sigma2", sigma2)

    def power_gain(self, rng: np.random.Generator, size: int) -> FloatArray:
        """``size`` draws of ζ = |h|², shape (size,); uses ``2 size`` standard normals.

        Row 0 of the normals is the in-phase part ``x``, row 1 the quadrature part ``y``.
        """
        z = rng.standard_normal((2, size))
        x, y = z
        x += self._los_over_sigma
        np.square(z, out=z)
        x += y
        x *= self._sigma2
        return x


@dataclass(frozen=True)
class NakagamiFading:
    """Nakagami-m fading on the power: ζ ~ Gamma(shape m, scale 1/m), ``E[ζ²] = 1 + 1/m``.

    ``m = 1`` is Rayleigh. No clipping of constructive fades (Veins clips ζ at 1, which biases
    the mean power).
    """

    m: float = param(1.0, "Nakagami shape m (dimensionless, ≥ 0.5)")
    _scale: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        if not (0.5 <= self.m < float("inf")):
            return [("m", f"must be a finite shape ≥ 0.5, got {self.m!r}")]
        return []

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        object.__setattr__(self, "_scale", 1.0 / self.m)

    def power_gain(self, rng: np.random.Generator, size: int) -> FloatArray:
        """``size`` draws of ζ ~ Gamma(m, 1/m), shape (size,)."""
        return rng.gamma(self.m, self._scale, size)
