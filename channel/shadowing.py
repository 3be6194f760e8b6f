"""Shadowing, the stage between path loss and fading (v2): a dB offset per vehicle pair.

Log-normal shadowing is a Gaussian ``S`` in dB, zero mean (as Sepulcre et al. 2022 use it with
WINNER+ B1, σ = 3 dB), spatially correlated after Gudmundson (1991):

    ρ = exp(−Δd / d_corr),   Δd = |Δp_tx| + |Δp_rx|,

``Δp`` the displacement of each end since the pair's last update, so that a link decorrelates
by how far its two ends have moved (a parked pair keeps its value; two cars driving side by
side still decorrelate). Each update draws ``S_k = ρ S_{k-1} + σ √(1 − ρ²) n_k``, ``n_k ~ N(0,1)``,
which keeps every marginal exactly N(0, σ²). One value per unordered pair: both directions of
a pair see the same shadowing (reciprocity). Links that share one vehicle (a→b and a→c) are
independent: there is no site-to-site cross-correlation. Shadowing is exempt from the fading
stage's E[ζ] = 1: its linear mean is ``exp((σ ln 10 / 10)² / 2)`` (1.27 at σ = 3 dB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from channel.link_state import LinkRows
from channel.params import Problems, param, raise_if_any, require_positive
from channel.protocols import FloatArray
from channel.stages import LinkBatch

_SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class NoShadowing:
    """No shadowing: 0 dB on every link."""

    state_fields: ClassVar[tuple[str, ...]] = ()

    def validate(self) -> Problems:
        """No parameters, so never a problem."""
        return []

    def link_shadow_db(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """Zeros, shape (n,)."""
        return np.zeros(links.size)


@dataclass(frozen=True)
class LogNormalShadowing:
    """Log-normal shadowing, zero mean in dB, Gudmundson-correlated over the ends' displacement."""

    sigma_db: float = param(3.0, "standard deviation σ of the shadowing (dB, > 0)")
    decorrelation_distance_m: float = param(
        25.0, "Gudmundson decorrelation distance d_corr (m, > 0): ρ = exp(−Δd/d_corr)"
    )
    state_fields: ClassVar[tuple[str, ...]] = ("s_db", "x_lo_m", "y_lo_m", "x_hi_m", "y_hi_m")
    """The value and the positions of both ends (lower key first) at the last update."""

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        require_positive(problems, "sigma_db", self.sigma_db)
        require_positive(problems, "decorrelation_distance_m", self.decorrelation_distance_m)
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())

    def link_shadow_db(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """Shadowing S (dB) per link, shape (n,) (see the module docstring)."""
        values = rows.values
        n01 = rows.normals().real * _SQRT2
        tx_lo = links.rx_keys > links.tx_key
        rx_pos = links.rx_position_m
        tx_pos = links.tx_position_m
        lo_x = np.where(tx_lo, tx_pos[0], rx_pos[:, 0])
        lo_y = np.where(tx_lo, tx_pos[1], rx_pos[:, 1])
        hi_x = np.where(tx_lo, rx_pos[:, 0], tx_pos[0])
        hi_y = np.where(tx_lo, rx_pos[:, 1], tx_pos[1])
        moved = np.hypot(lo_x - values[1], lo_y - values[2])
        moved += np.hypot(hi_x - values[3], hi_y - values[4])
        new = np.isnan(values[0])
        moved[new] = np.inf
        rho = np.exp(moved * (-1.0 / self.decorrelation_distance_m))
        s = np.where(new, 0.0, values[0]) * rho
        s += (self.sigma_db * np.sqrt(1.0 - rho * rho)) * n01
        rows.store(np.stack((s, lo_x, lo_y, hi_x, hi_y)))
        return s
