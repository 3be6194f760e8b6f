"""The channel stages that need time, vehicle ids and kinematics, as the medium calls them.

:class:`LinkStages` gives the medium its per-frame row of gains (shadowing and/or fading with
memory, v2 stages of :mod:`channel.stages`) and the post-reception losses (Gilbert–Elliott) of
each frame, with the stages' per-link state and counter-based draws keyed by the vehicles' ids.
Every output is checked where it is called (:mod:`channel.guard`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from channel.errors import ChannelStageError
from channel.fading import NoFading
from channel.gilbert_elliott import NoPostReception, PostReceptionModel
from channel.guard import call, checked, model_name, shaped
from channel.link_state import LinkState, vehicle_keys
from channel.shadowing import NoShadowing
from channel.stages import LinkBatch, ShadowingModel, is_link_fading
from cosim.net.frames import IndexArray
from cosim.net.links import FadingDraws, PositionsShapeError

FloatArray = NDArray[np.float64]

SHADOWING_STREAM = 1
"""Stream number of the shadowing stage's draws (``LinkState.stream``)."""
FADING_STREAM = 2
"""Stream number of a stateful fading stage's draws."""
POST_RECEPTION_STREAM = 3
"""Stream number of the post-reception stage's draws."""
_LN10_OVER_10 = math.log(10.0) / 10.0


class LinkStages:
    """Per-frame gain rows of the v2 stages: shadowing and/or fading with memory.

    The ``k``-th frame of sender ``s`` gets one gain for every station (the sender's own entry is
    meaningless): ``ζ · 10^(S/10)`` and ``10 log10 ζ + S`` with ``S`` the shadowing (dB) and ζ the
    fading. A stateless fading model is still drawn by :class:`FadingDraws` from ``rngs``, so
    turning shadowing on does not change the fading draws. State and draws of the v2 stages are
    keyed by the vehicles' ids (:func:`channel.link_state.vehicle_keys`), seeded from ``seed``.
    The medium selects candidate receivers by mean power *before* shadowing; with the default
    cut-off 25 dB under the most sensitive rate, a σ = 3 dB shadowing would need an 8σ excursion
    to lift an excluded station to decodable power.

    Parameters
    ----------
    fading : FadingModel or LinkFadingModel
        The fading stage (v1 or v2).
    shadowing : ShadowingModel
        The shadowing stage.
    rngs : sequence of numpy.random.Generator, length N
        One stream per sender, for a v1 fading model.
    vehicle_ids : sequence of str, length N
        Stable ids of the stations' vehicles.
    clock : callable () -> float
        Current time (s).
    freq_hz : float
        Carrier frequency (Hz).
    seed : int
        Root of the counter-based draws of the v2 stages.
    """

    def __init__(
        self,
        fading: Any,
        shadowing: ShadowingModel,
        rngs: Sequence[np.random.Generator],
        vehicle_ids: Sequence[str],
        clock: Callable[[], float],
        freq_hz: float,
        seed: int,
        post_reception: PostReceptionModel | None = None,
    ) -> None:
        n = len(vehicle_ids)
        self._n = n
        self._keys = vehicle_keys(vehicle_ids)
        self._clock = clock
        self._freq_hz = float(freq_hz)
        self._shadowing: tuple[ShadowingModel, LinkState] | None = None
        if not isinstance(shadowing, NoShadowing):
            state = LinkState(shadowing.state_fields, seed, SHADOWING_STREAM, reciprocal=True)
            self._shadowing = (shadowing, state)
        self._stateless: FadingDraws | None = None
        self._fading: tuple[Any, LinkState] | None = None
        if is_link_fading(fading):
            self._fading = (fading, LinkState(fading.state_fields, seed, FADING_STREAM))
        else:
            self._stateless = FadingDraws(fading, list(rngs), n)
        self._post: tuple[PostReceptionModel, LinkState] | None = None
        if post_reception is not None and not isinstance(post_reception, NoPostReception):
            state = LinkState(post_reception.state_fields, seed, POST_RECEPTION_STREAM)
            self._post = (post_reception, state)
        self._positions_m = np.zeros((n, 2))
        self._xy_m = (np.zeros(n), np.zeros(n))
        self._speeds_mps = np.zeros(n)
        self._travelled_m = np.zeros(n)
        """Distance each vehicle has travelled (m): the sum of its displacements per motion step."""
        self._seen_motion = False
        self._distances: list[FloatArray | None] = [None] * n
        self._epoch = 0
        """Counts the motion ticks where some vehicle moved (and id changes)."""
        self._unity_fading = self._stateless is not None and isinstance(fading, NoFading)
        """No fading (ζ = 1): a row is the shadowing alone."""
        self._still = bool(getattr(shadowing, "frozen_when_still", False))
        self._frozen: list[tuple[int, IndexArray | None, FloatArray, FloatArray] | None] = [
            None
        ] * n
        """Per sender: (epoch, receivers, shadowing dB, linear) of its last row, reused while
        nobody moves when the shadowing model says a still pair keeps its value."""

    def set_vehicle_ids(self, vehicle_ids: Sequence[str]) -> None:
        """Take the stations' current vehicle ids (a slot reused by a new vehicle gets a new key,
        so the newcomer inherits no state and no draws)."""
        keys = vehicle_keys(vehicle_ids)
        if keys.shape != self._keys.shape:
            raise PositionsShapeError(f"expected {self._n} vehicle ids, got {keys.shape[0]}")
        if not np.array_equal(keys, self._keys):
            self._keys = keys
            self._epoch += 1

    def on_motion(self, positions_m: FloatArray, speeds_mps: FloatArray) -> None:
        """Take the vehicles' positions (N, 2) (m) and speeds (N,) (m/s) after a motion tick."""
        pos = np.asarray(positions_m, dtype=np.float64)
        speed = np.asarray(speeds_mps, dtype=np.float64)
        if pos.shape != (self._n, 2) or speed.shape != (self._n,):
            raise PositionsShapeError(
                f"expected positions ({self._n}, 2) and speeds ({self._n},), got {pos.shape} "
                f"and {speed.shape}"
            )
        if self._seen_motion:
            step = pos - self._positions_m
            step_m = np.sqrt(np.einsum("ij,ij->i", step, step))
            if np.count_nonzero(step_m):
                self._travelled_m = self._travelled_m + step_m
                self._epoch += 1
        else:
            self._epoch += 1
        self._seen_motion = True
        self._positions_m = pos.copy()
        self._xy_m = (pos[:, 0].copy(), pos[:, 1].copy())
        self._speeds_mps = speed.copy()
        self._distances = [None] * self._n

    def batch(self, sender: int, receivers: IndexArray | None = None) -> LinkBatch:
        """The links of ``sender`` to every station, or to ``receivers`` (sorted indices), now."""
        pos = self._positions_m
        x, y = self._xy_m
        if receivers is None:
            dist = self._distances[sender]
            if dist is None:
                dist = np.hypot(x - x[sender], y - y[sender])
                self._distances[sender] = dist
            rx_keys, rx_pos = self._keys, pos
            rx_speed, rx_travelled = self._speeds_mps, self._travelled_m
        else:
            dist = np.hypot(x[receivers] - x[sender], y[receivers] - y[sender])
            rx_keys, rx_pos = self._keys[receivers], pos[receivers]
            rx_speed, rx_travelled = self._speeds_mps[receivers], self._travelled_m[receivers]
        return LinkBatch(
            time_s=float(self._clock()),
            tx_key=int(self._keys[sender]),
            rx_keys=rx_keys,
            distance_m=dist,
            tx_speed_mps=float(self._speeds_mps[sender]),
            rx_speed_mps=rx_speed,
            tx_position_m=pos[sender],
            rx_position_m=rx_pos,
            freq_hz=self._freq_hz,
            tx_travelled_m=float(self._travelled_m[sender]),
            rx_travelled_m=rx_travelled,
        )

    def next_row(
        self, sender: int, receivers: IndexArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Gains (linear) and dB of the next frame of ``sender``: shape (N,) each, or (n,) for
        the stations ``receivers`` (sorted indices) only.

        Every stage output is checked (:mod:`channel.guard`). With fading with memory and
        shadowing, the good path takes two reductions for both: ``min ζ > 0`` (no NaN, no
        negative, finite dB) and a finite sum of the dB row (no ±inf in either); anything else
        runs the full per-stage checks, which name the stage at fault.

        Evaluating a subset gives the same values on it as a whole row when the stages' draws
        are counter-based (addressed by link and by the transmitter's frame number, not by
        position in the row) and a link's state does not change while nobody moves: parked
        vehicles, or any v1 fading (drawn for every station either way). A moving pair skipped
        for some frames is updated at its next evaluation from the distance travelled since
        (Gudmundson's ρ multiplies over steps): the same law, not the same draws. A shadowing
        model with ``frozen_when_still`` has its row (read-only) reused while nobody moved.
        """
        n = self._n if receivers is None else receivers.shape[0]
        shadow = self._shadowing
        if self._stateless is not None:
            zeta, fade_db = self._stateless.next_row(sender, receivers)
            if shadow is None:
                return zeta, fade_db
            frozen = self._frozen[sender] if self._still else None
            if frozen is not None and frozen[0] == self._epoch and frozen[1] is receivers:
                _, _, shadow_db, shadow_lin = frozen
            else:
                shadow_db = self._shadow_db(self.batch(sender, receivers), shadow)
                if not math.isfinite(np.add.reduce(shadow_db)):
                    checked("shadowing", shadow[0], shadow_db, n)
                shadow_lin = shadow_db * _LN10_OVER_10
                np.exp(shadow_lin, out=shadow_lin)
                shadow_db.flags.writeable = False  # the same row may be handed out again
                shadow_lin.flags.writeable = False
                if self._still:
                    self._frozen[sender] = (self._epoch, receivers, shadow_db, shadow_lin)
            if self._unity_fading:
                return shadow_lin, shadow_db
            total_db = fade_db + shadow_db  # the pre-drawn row stays as it is
        else:
            links = self.batch(sender, receivers)
            fading, state = self._fading  # type: ignore[misc]
            rows = state.rows(links.tx_key, links.rx_keys)
            out = call("fading", fading, fading.link_power_gain, links, rows)
            zeta = shaped("fading", fading, out, n)
            if n and np.minimum.reduce(zeta) > 0.0:
                total_db = np.log10(zeta)
            else:
                zeta = checked("fading", fading, zeta, n, non_negative=True)
                with np.errstate(divide="ignore"):
                    total_db = np.log10(zeta)
            total_db *= 10.0
            if shadow is None:
                if not math.isfinite(np.add.reduce(total_db)):
                    checked("fading", fading, zeta, n)  # +inf gains; −inf dB of ζ = 0 is fine
                return zeta, total_db
            shadow_db = self._shadow_db(links, shadow)
            total_db += shadow_db
        if not math.isfinite(np.add.reduce(total_db)):
            if self._fading is not None:
                checked("fading", self._fading[0], zeta, n, non_negative=True)
            checked("shadowing", shadow[0], shadow_db, n)
        # ζ·10^(S/10) as 10^(dB/10): one exponential; ζ = 0 gives −inf dB and 0 again
        gain = total_db * _LN10_OVER_10
        np.exp(gain, out=gain)
        return gain, total_db

    def _shadow_db(self, links: LinkBatch, shadow: tuple[ShadowingModel, LinkState]) -> FloatArray:
        model, state = shadow
        rows = state.rows(links.tx_key, links.rx_keys)
        out = call("shadowing", model, model.link_shadow_db, links, rows)
        return shaped("shadowing", model, out, links.size)

    @property
    def whole_rows_cheaper(self) -> bool:
        """True with fading with memory: its state rows are views and a sender's links share
        one lag only when the whole row is asked for."""
        return self._stateless is None

    @property
    def has_post_reception(self) -> bool:
        """Whether a post-reception stage (e.g. Gilbert–Elliott) is on."""
        return self._post is not None

    def post_reception_losses(self, sender: int, receivers: IndexArray) -> NDArray[np.bool_]:
        """Step the post-reception stage of the links ``sender → receivers``; True where lost.

        Called once per frame, at its end, for its candidate receivers (sorted indices).
        """
        if self._post is None:
            return np.zeros(receivers.shape[0], dtype=bool)
        model, state = self._post
        full = self.batch(sender)
        links = LinkBatch(
            time_s=full.time_s,
            tx_key=full.tx_key,
            rx_keys=self._keys[receivers],
            distance_m=full.distance_m[receivers],
            tx_speed_mps=full.tx_speed_mps,
            rx_speed_mps=self._speeds_mps[receivers],
            tx_position_m=full.tx_position_m,
            rx_position_m=self._positions_m[receivers],
            freq_hz=self._freq_hz,
            tx_travelled_m=full.tx_travelled_m,
            rx_travelled_m=self._travelled_m[receivers],
        )
        rows = state.rows(links.tx_key, links.rx_keys)
        lost = call("post_reception", model, model.link_losses, links, rows)
        arr = np.asarray(lost)
        if arr.shape != (receivers.shape[0],) or arr.dtype != np.bool_:
            raise ChannelStageError(
                "post_reception",
                model_name(model),
                f"returned shape {arr.shape} and dtype {arr.dtype}, expected "
                f"({receivers.shape[0]},) of bool",
            )
        return arr


def needs_link_stages(fading: object, shadowing: object, post_reception: object = None) -> bool:
    """Whether a run needs :class:`LinkStages`: v2 fading, shadowing or a post-reception stage."""
    return (
        is_link_fading(fading)
        or not isinstance(shadowing, NoShadowing)
        or not (post_reception is None or isinstance(post_reception, NoPostReception))
    )
