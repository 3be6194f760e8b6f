"""Gilbert–Elliott losses: a post-reception stage with a two-state Markov chain per directed link.

Each directed link carries a chain over {good, bad}, stepped once per frame of its transmitter:
first the state moves (good → bad with probability ``p = 1/mean_good_frames``, bad → good
with ``q = 1/mean_bad_frames``, so sojourns are geometric with those means), then a frame the
reception model decoded is lost with the state's probability (``loss_good``, ``loss_bad``). A
new link starts in the stationary distribution ``π_B = p/(p+q)``. The stage combines with
either reception model: it only removes frames that were decoded.

Closed forms (``docs/channel-models.md`` derives them): the mean loss ratio added on top of
reception is ``π_G e_G + π_B e_B``; the length L of a run of consecutive losses has

    P(L = k) = π D₀ (P D₁)^k P D₀ 1 / (π D₀ P D₁ 1),   k ≥ 1,

with ``P`` the transition matrix, ``D₁ = diag(e_G, e_B)``, ``D₀ = I − D₁``; for ``e_G = 0``,
``e_B = 1`` it is geometric with mean ``mean_bad_frames``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from channel.link_state import LinkRows
from channel.params import Problems, param, raise_if_any
from channel.stages import LinkBatch

BoolArray = NDArray[np.bool_]


@runtime_checkable
class PostReceptionModel(Protocol):
    """A loss process applied after the reception decision (v2: time, ids, per-link state)."""

    state_fields: ClassVar[tuple[str, ...]]

    def link_losses(self, links: LinkBatch, rows: LinkRows) -> BoolArray:
        """True where this stage loses the frame (applied only where it was decoded), (n,)."""
        ...


@dataclass(frozen=True)
class NoPostReception:
    """No losses after reception."""

    state_fields: ClassVar[tuple[str, ...]] = ()

    def validate(self) -> Problems:
        """No parameters, so never a problem."""
        return []

    def link_losses(self, links: LinkBatch, rows: LinkRows) -> BoolArray:
        """All False, shape (n,)."""
        return np.zeros(links.size, dtype=bool)


def _probability(problems: Problems, key: str, value: float) -> None:
    if not (0.0 <= value <= 1.0):
        problems.append((key, f"must be a probability in [0, 1], got {value!r}"))


@dataclass(frozen=True)
class GilbertElliott:
    """Gilbert–Elliott bursty losses per directed link: good/bad Markov chain, per-state loss."""

    mean_good_frames: float = param(50.0, "mean sojourn in the good state (frames, ≥ 1)")
    mean_bad_frames: float = param(5.0, "mean sojourn in the bad state (frames, ≥ 1)")
    loss_good: float = param(0.0, "loss probability in the good state e_G (probability, 0..1)")
    loss_bad: float = param(1.0, "loss probability in the bad state e_B (probability, 0..1)")
    state_fields: ClassVar[tuple[str, ...]] = ("bad",)

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        for key, value in (
            ("mean_good_frames", self.mean_good_frames),
            ("mean_bad_frames", self.mean_bad_frames),
        ):
            if not (1.0 <= value < math.inf):
                problems.append((key, f"must be a finite number of frames ≥ 1, got {value!r}"))
        _probability(problems, "loss_good", self.loss_good)
        _probability(problems, "loss_bad", self.loss_bad)
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())

    @property
    def p_good_to_bad(self) -> float:
        """``p = 1 / mean_good_frames``."""
        return 1.0 / self.mean_good_frames

    @property
    def p_bad_to_good(self) -> float:
        """``q = 1 / mean_bad_frames``."""
        return 1.0 / self.mean_bad_frames

    @property
    def stationary_bad(self) -> float:
        """``π_B = p / (p + q)``."""
        p, q = self.p_good_to_bad, self.p_bad_to_good
        return p / (p + q)

    def mean_loss(self) -> float:
        """Stationary loss probability ``π_G e_G + π_B e_B``."""
        b = self.stationary_bad
        return (1.0 - b) * self.loss_good + b * self.loss_bad

    def run_length_pmf(self, k_max: int) -> NDArray[np.float64]:
        """``P(L = k)`` for ``k = 1 .. k_max`` of a run of consecutive losses (module docstring)."""
        p, q = self.p_good_to_bad, self.p_bad_to_good
        trans = np.array([[1.0 - p, p], [q, 1.0 - q]])
        lose = np.diag([self.loss_good, self.loss_bad])
        keep = np.eye(2) - lose
        pi = np.array([1.0 - self.stationary_bad, self.stationary_bad])
        start = pi @ keep @ trans @ lose
        end = trans @ keep @ np.ones(2)
        norm = start.sum()
        out = np.empty(k_max)
        row = start
        step = trans @ lose
        for k in range(k_max):
            out[k] = row @ end / norm
            row = row @ step
        return out

    def link_losses(self, links: LinkBatch, rows: LinkRows) -> BoolArray:
        """Step each link's chain once and draw its loss; True where lost, shape (n,)."""
        w = rows.normals()
        # |w|² ~ Exp(1), so exp(−|w|²) ~ U(0, 1); the phase of w is an independent uniform
        u_move = np.exp(-(w.real * w.real + w.imag * w.imag))
        u_loss = np.angle(w) / (2.0 * np.pi) + 0.5
        was = rows.values[0]
        new = np.isnan(was)
        bad = np.where(
            new,
            u_move < self.stationary_bad,
            np.where(was > 0.5, u_move >= self.p_bad_to_good, u_move < self.p_good_to_bad),
        )
        lost = u_loss < np.where(bad, self.loss_bad, self.loss_good)
        rows.store(bad[None, :].astype(np.float64))
        return lost
