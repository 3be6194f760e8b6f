"""A user plug-in fading model: Weibull fading, loadable as ``"weibull_fading:WeibullFading"``.

Weibull fading fits measured vehicle-to-vehicle channels whose fades are deeper than Rayleigh
(shape β < 2) or shallower (β > 2). If the envelope ``|h|`` is Weibull with shape β, the power
``ζ = |h|²`` is Weibull with shape β/2; normalising the scale to ``E[ζ] = 1`` gives

    ζ = W / Γ(1 + 2/β),   W ~ Weibull(shape β/2, scale 1),

with ``E[ζ²] = Γ(1 + 4/β) / Γ(1 + 2/β)²`` and outage ``P(ζ < g) = 1 − exp(−(g Γ(1 + 2/β))^(β/2))``.
β = 2 is Rayleigh. To use it, put this directory on ``sys.path`` (or ship the file in your own
package) and name it in a scenario's ``[channel]`` table, its parameters flat beside it::

    [channel]
    path_loss = "friis"
    fading = "weibull_fading:WeibullFading"
    shape = 1.6
    reception = "threshold"

(``tests/cosim/test_example_docstrings.py`` checks that this table is accepted.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from channel.errors import ChannelParameterError


@dataclass(frozen=True)
class WeibullFading:
    """Weibull fading on the envelope with shape β, power normalised to E[ζ] = 1."""

    # Each parameter: a default, its unit or range in the name/description (metadata "doc").
    shape: float = field(
        default=2.0, metadata={"doc": "envelope Weibull shape β (dimensionless, > 0; 2 = Rayleigh)"}
    )
    # Constants derived once here, not per frame: not parameters (init=False).
    _power_shape: float = field(init=False, repr=False, compare=False)
    _scale: float = field(init=False, repr=False, compare=False)

    def validate(self) -> list[tuple[str, str]]:
        """Every problem with the parameters, as ``(key, message)`` pairs."""
        if not (0.0 < self.shape < float("inf")):
            return [("shape", f"must be a finite number > 0, got {self.shape!r}")]
        return []

    def __post_init__(self) -> None:
        problems = self.validate()
        if problems:
            raise ChannelParameterError(problems)
        object.__setattr__(self, "_power_shape", self.shape / 2.0)
        object.__setattr__(self, "_scale", 1.0 / math.gamma(1.0 + 2.0 / self.shape))

    def power_gain(self, rng: np.random.Generator, size: int) -> NDArray[np.float64]:
        """``size`` independent power gains ζ (linear, mean 1) drawn from the caller's ``rng``."""
        gains = rng.weibull(self._power_shape, size)
        gains *= self._scale
        return gains
