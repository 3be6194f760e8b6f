"""Fading with memory per directed link: mobile-to-mobile Rayleigh and Rician (v2 stage).

The diffuse part ``g`` of a link's complex gain is a zero-mean circular Gaussian process with
unit power whose autocorrelation is Akki & Haber's (1986) mobile-to-mobile

    R(τ) = E[g(t+τ) g*(t)] = J0(2π f₁ τ) · J0(2π f₂ τ),   f_i = v_i f_c / c,

``f₁``, ``f₂`` the maximum Doppler shifts of the two ends (not their relative speed: two cars
at the same speed still see their scatterers move). ``doppler_hz`` replaces it by Clarke's
``J0(2π f_D τ)``. Frames arrive at irregular times, so each frame's ``g`` is drawn conditionally
on the link's previous one at the actual lag τ:

    g_k = ρ g_{k-1} + √(1 − ρ²) w_k,   ρ = R(τ_k),   w_k ~ CN(0, 1),

which keeps every marginal exactly CN(0, 1) and matches R at lag one; it is first order Markov,
so over two steps it gives R(τ₁)R(τ₂) instead of R(τ₁ + τ₂) (``docs/channel-models.md``
quantifies the difference). The received gain is

    h = √(K/(K+1)) e^{jφ} + √(1/(K+1)) g,   φ = −2π d / λ,   ζ = |h|²,

the line-of-sight phase following the link's path length (its own Doppler −ḋ/λ: constant for
parked vehicles or a platoon at one speed). With ``K = 0`` it is Rayleigh. Since the marginal of
``g`` is CN(0, 1) at every frame, ζ is exactly Exp(1) (Rayleigh) or non-central χ² (Rician)
and E[ζ] = 1 at every frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray
from scipy.special import j0

from channel.fading import K_CONVENTIONS, effective_k_factor, k_factor_problems
from channel.link_state import LinkRows
from channel.params import Problems, derived, param, raise_if_any
from channel.path_loss import SPEED_OF_LIGHT_MPS
from channel.protocols import FloatArray
from channel.stages import LinkBatch

_FIELDS = ("g_re", "g_im", "time_s")


def m2m_autocorrelation(
    tau_s: FloatArray | float,
    f1_hz: FloatArray | float,
    f2_hz: FloatArray | float,
) -> FloatArray:
    """Akki–Haber ``R(τ) = J0(2π f₁ τ) J0(2π f₂ τ)`` (dimensionless), element-wise."""
    t = 2.0 * np.pi * np.asarray(tau_s, dtype=np.float64)
    return np.asarray(j0(t * f1_hz) * j0(t * f2_hz), dtype=np.float64)


def _parts(w: NDArray[np.complex128]) -> FloatArray:
    """Real and imaginary parts of ``w`` as one (2, n) array (a view when ``w`` is contiguous)."""
    if w.flags.c_contiguous and w.ndim == 1:
        return np.asarray(w.view(np.float64).reshape(w.shape[0], 2).T)
    return np.stack((w.real, w.imag))


def _step(links: LinkBatch, rows: LinkRows, doppler_hz: float | None) -> FloatArray:
    """Advance the diffuse gain ``g`` of the links to ``links.time_s``; (re, im), shape (2, n).

    A link never stored (``rows.fresh``, its time NaN) takes ρ = 0: ``g = w``, a fresh CN(0, 1).
    The returned array is a view of ``rows.values``, already stored.
    """
    values = rows.values
    n = values.shape[1]
    if rows.together and n:
        # all links last updated at one time (the transmitter's previous frame): τ is a scalar
        tau = links.time_s - float(values[2, 0])
        if doppler_hz is not None:
            rho = np.full(n, float(j0(2.0 * np.pi * doppler_hz * tau)))
        else:
            scale = 2.0 * np.pi * links.freq_hz / SPEED_OF_LIGHT_MPS * tau
            rho = j0(links.rx_speed_mps * scale)
            rho *= float(j0(scale * links.tx_speed_mps))
    else:
        tau_s = links.time_s - values[2]
        if doppler_hz is not None:
            rho = j0(tau_s * (2.0 * np.pi * doppler_hz))
        else:
            scale = 2.0 * np.pi * links.freq_hz / SPEED_OF_LIGHT_MPS
            rho = j0(tau_s * (scale * links.tx_speed_mps))
            rho *= j0(tau_s * (links.rx_speed_mps * scale))
    if rows.fresh:
        new = np.isnan(values[2])
        rho[new] = 0.0
        values[:2, new] = 0.0
    innovation = rho * rho
    np.subtract(1.0, innovation, out=innovation)
    np.sqrt(innovation, out=innovation)
    g = values[:2]
    g *= rho
    g += innovation * _parts(rows.normals())
    values[2] = links.time_s
    rows.store(values)
    return g


@dataclass(frozen=True)
class CorrelatedRayleighFading:
    """Mobile-to-mobile Rayleigh fading with memory: ζ = |g|², g with R(τ) = J0(2πf₁τ)J0(2πf₂τ)."""

    doppler_hz: float | None = param(
        None,
        "fixed maximum Doppler f_D (Hz, ≥ 0): Clarke's J0(2π f_D τ); None: from the two speeds",
    )
    state_fields: ClassVar[tuple[str, ...]] = _FIELDS

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        d = self.doppler_hz
        if d is not None and not (0.0 <= d < math.inf):
            return [("doppler_hz", f"must be a finite frequency ≥ 0 Hz or None, got {d!r}")]
        return []

    def __post_init__(self) -> None:
        raise_if_any(self.validate())

    def link_power_gain(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """ζ = |g|² per link, shape (n,) (see the module docstring)."""
        g = _step(links, rows, self.doppler_hz)
        power = g * g
        return power[0] + power[1]


@dataclass(frozen=True)
class CorrelatedRicianFading:
    """Mobile-to-mobile Rician fading with memory: a LOS path plus an Akki–Haber diffuse part."""

    k_factor: float = param(3.0, "Rician K factor, LOS to diffuse power (see k_convention)")
    k_convention: str = param(
        "linear", f"how k_factor is read: {', '.join(K_CONVENTIONS)} (K_eff = K, 10^(K/10), K²)"
    )
    doppler_hz: float | None = param(
        None,
        "fixed maximum Doppler f_D (Hz, ≥ 0): Clarke's J0(2π f_D τ); None: from the two speeds",
    )
    state_fields: ClassVar[tuple[str, ...]] = _FIELDS
    _los: float = derived()
    _diffuse: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems = k_factor_problems(self.k_factor, self.k_convention)
        d = self.doppler_hz
        if d is not None and not (0.0 <= d < math.inf):
            problems.append(("doppler_hz", f"must be a finite frequency ≥ 0 Hz or None, got {d!r}"))
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        k = effective_k_factor(self.k_factor, self.k_convention)
        object.__setattr__(self, "_los", math.sqrt(k / (k + 1.0)))
        object.__setattr__(self, "_diffuse", math.sqrt(1.0 / (k + 1.0)))

    def link_power_gain(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """ζ = |√(K/(K+1)) e^{jφ} + √(1/(K+1)) g|² per link, shape (n,)."""
        g = _step(links, rows, self.doppler_hz)
        phase = links.distance_m * (-2.0 * np.pi * links.freq_hz / SPEED_OF_LIGHT_MPS)
        h = np.empty((2, phase.shape[0]))
        np.cos(phase, out=h[0])
        np.sin(phase, out=h[1])
        h *= self._los
        h += self._diffuse * g
        h *= h
        return h[0] + h[1]
