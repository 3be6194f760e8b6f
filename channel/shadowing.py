"""Shadowing, the stage between path loss and fading (v2): a dB offset per vehicle pair.

Log-normal shadowing is a Gaussian ``S`` in dB, zero mean (as Sepulcre et al. 2022 use it with
WINNER+ B1, σ = 3 dB), spatially correlated after Gudmundson (1991):

    ρ = exp(−Δd / d_corr),   Δd = |Δp_tx| + |Δp_rx|,

``|Δp|`` the distance each end has travelled since the pair's last update (the sum of its
displacements over the motion steps in between: for straight motion exactly the displacement),
so that a link decorrelates by how far its two ends have moved (a parked pair keeps its value;
two cars driving side by side still decorrelate). Because both odometers only grow, Δd is the
growth of their sum, which is what the state keeps (one number per pair, the same whichever
end transmits). Each update draws ``S_k = ρ S_{k-1} + σ √(1 − ρ²) n_k``, ``n_k ~ N(0,1)``,
which keeps every marginal exactly N(0, σ²). One value per unordered pair: both directions of
a pair see the same shadowing (reciprocity). Links that share one vehicle (a→b and a→c) are
independent: there is no site-to-site cross-correlation. Shadowing is exempt from the fading
stage's E[ζ] = 1: its linear mean is ``exp((σ ln 10 / 10)² / 2)`` (1.27 at σ = 3 dB).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from channel.link_state import LinkRows
from channel.params import Problems, param, raise_if_any, require_positive
from channel.protocols import FloatArray
from channel.stages import LinkBatch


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
    state_fields: ClassVar[tuple[str, ...]] = ("s_db", "travelled_sum_m")
    """The value and the sum of both ends' travelled distances at the last update."""
    frozen_when_still: ClassVar[bool] = True
    """A pair whose ends have not moved since its last update keeps its value exactly (ρ = 1):
    the caller may reuse a row while nobody moves (:class:`cosim.net.link_stages.LinkStages`)."""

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
        travelled = links.rx_travelled_m + links.tx_travelled_m
        s = values[0]
        rho = travelled - values[1]
        if rows.fresh:
            new = np.isnan(s)
            rho[new] = np.inf
            s[new] = 0.0
        rho *= -1.0 / self.decorrelation_distance_m
        np.exp(rho, out=rho)
        s *= rho
        np.multiply(rho, rho, out=rho)
        np.subtract(1.0, rho, out=rho)
        np.sqrt(rho, out=rho)
        rho *= rows.real_normals()
        rho *= self.sigma_db
        s += rho
        values[1] = travelled
        rows.store(values)
        return s.copy()  # values may be the state itself
