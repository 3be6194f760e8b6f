"""Version 2 of the channel stages: calls that carry time, link identities and kinematics.

The version-1 Protocols of :mod:`channel.protocols` stay as they are: a v1 fading model draws
``size`` independent gains from the caller's ``Generator`` and knows nothing else. Version 2
adds what a channel with memory needs — the time of the frame, which vehicles the links join
(integer keys of their ids, so state follows a vehicle, not an array slot), their speeds (for
Doppler) and positions (for spatially correlated shadowing) — and a :class:`LinkState` with
per-link memory and counter-based draws:

1. path loss: :class:`~channel.protocols.PathLossModel` (v1; a function of distance only);
2. shadowing: :class:`ShadowingModel` (v2 only; dB, zero mean, *not* bound by E[ζ] = 1);
3. fading: :class:`~channel.protocols.FadingModel` (v1) or :class:`LinkFadingModel` (v2);
   :class:`StatelessFading` adapts a v1 model to the v2 call, unchanged;
4. reception: :class:`~channel.protocols.ReceptionModel`.

A model tells its version by its method: ``power_gain(rng, size)`` (v1) or
``link_power_gain(links, rows)`` (v2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from channel.link_state import LinkRows, LinkState
from channel.protocols import FadingModel, FloatArray

KeyArray = NDArray[np.int64]


class LinkBatch(NamedTuple):
    """The directed links ``tx → rx_i`` of one frame, as a v2 stage sees them.

    Immutable (a named tuple: one is built per frame and per stage call, and a frozen
    dataclass costs about five times as much to build; treat the arrays as read-only too).

    Attributes
    ----------
    time_s : float
        Time of the frame (s).
    tx_key : int
        Key of the transmitting vehicle (:func:`channel.link_state.vehicle_key` of its id).
    rx_keys : ndarray of int64, shape (n,)
        Keys of the receivers.
    distance_m : ndarray, shape (n,)
        Transmitter–receiver distances (m).
    tx_speed_mps : float
        Speed of the transmitter (m/s, ≥ 0).
    rx_speed_mps : ndarray, shape (n,)
        Speeds of the receivers (m/s, ≥ 0).
    tx_position_m : ndarray, shape (2,)
        Position of the transmitter (m).
    rx_position_m : ndarray, shape (n, 2)
        Positions of the receivers (m).
    freq_hz : float
        Carrier frequency (Hz).
    tx_travelled_m : float
        Distance the transmitter has travelled since it appeared (m, non-decreasing; the sum
        of its displacements between motion steps).
    rx_travelled_m : ndarray, shape (n,)
        The same for the receivers (m).
    """

    time_s: float
    tx_key: int
    rx_keys: KeyArray
    distance_m: FloatArray
    tx_speed_mps: float
    rx_speed_mps: FloatArray
    tx_position_m: FloatArray
    rx_position_m: FloatArray
    freq_hz: float
    tx_travelled_m: float
    rx_travelled_m: FloatArray

    @property
    def size(self) -> int:
        """Number of links n."""
        return int(self.rx_keys.shape[0])


@runtime_checkable
class LinkFadingModel(Protocol):
    """Small-scale fading with memory (v2): ζ ≥ 0 per link with E[ζ] = 1 over time.

    ``state_fields`` names the float fields kept per directed link; the caller creates one
    :class:`LinkState` with them per run and passes this call's rows.
    """

    state_fields: ClassVar[tuple[str, ...]]

    def link_power_gain(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """Power gains ζ (linear) of the links of this frame, shape (n,)."""
        ...


@runtime_checkable
class ShadowingModel(Protocol):
    """Large-scale shadowing (v2): a dB offset per link added to the path gain.

    Shadowing is exempt from the fading stage's E[ζ] = 1: a log-normal term of zero mean in
    dB has linear mean ``exp((σ ln10/10)²/2) > 1``. The caller keeps its state per unordered
    pair (``reciprocal = True``: both directions of a pair see the same value).
    """

    state_fields: ClassVar[tuple[str, ...]]

    def link_shadow_db(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """Shadowing (dB) of the links of this frame, shape (n,)."""
        ...


@dataclass(frozen=True)
class StatelessFading:
    """Adapter: a v1 :class:`~channel.protocols.FadingModel` seen through the v2 call.

    Each call draws ``n`` independent gains from ``rng`` exactly as the v1 model would; time,
    identities and kinematics are ignored.

    Parameters
    ----------
    model : FadingModel
        The v1 model, unchanged.
    rng : numpy.random.Generator
        Its stream.
    """

    model: FadingModel
    rng: np.random.Generator
    state_fields: ClassVar[tuple[str, ...]] = ()

    def link_power_gain(self, links: LinkBatch, rows: LinkRows) -> FloatArray:
        """``model.power_gain(rng, n)``."""
        return np.asarray(self.model.power_gain(self.rng, links.size), dtype=np.float64)


def is_link_fading(model: object) -> bool:
    """Whether ``model`` is a v2 fading model (has ``link_power_gain``)."""
    return callable(getattr(model, "link_power_gain", None))


def as_link_fading(model: object, rng: np.random.Generator) -> LinkFadingModel:
    """``model`` if it is v2, else the v1 model wrapped in :class:`StatelessFading`."""
    if is_link_fading(model):
        return model  # type: ignore[return-value]
    return StatelessFading(model, rng)  # type: ignore[arg-type]


def new_state(model: LinkFadingModel | ShadowingModel, seed: int, stream: int) -> LinkState:
    """A fresh :class:`LinkState` for ``model`` (reciprocal for a shadowing model)."""
    return LinkState(
        model.state_fields,
        seed,
        stream,
        reciprocal=callable(getattr(model, "link_shadow_db", None)),
    )
