"""A composed channel: path loss → fading → reception, one vectorised call per frame."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from channel.errors import ChannelParameterError, UnknownModelError
from channel.fading import NoFading
from channel.protocols import FadingModel, FloatArray, PathLossModel, Reception, ReceptionModel
from channel.registry import build


class Channel:
    """The three stages of a radio channel, used by the MAC/PHY for every transmitted frame.

    Parameters
    ----------
    path_loss : PathLossModel
    fading : FadingModel
    reception : ReceptionModel
    """

    __slots__ = ("_unit_fading", "fading", "path_loss", "reception")

    def __init__(
        self, path_loss: PathLossModel, fading: FadingModel, reception: ReceptionModel
    ) -> None:
        self.path_loss = path_loss
        self.fading = fading
        self.reception = reception
        self._unit_fading = isinstance(fading, NoFading)

    @classmethod
    def from_names(
        cls,
        path_loss: str = "friis",
        fading: str = "none",
        reception: str = "threshold",
        *,
        path_loss_params: Mapping[str, object] | None = None,
        fading_params: Mapping[str, object] | None = None,
        reception_params: Mapping[str, object] | None = None,
    ) -> Channel:
        """Build the three stages through :func:`channel.registry.build`.

        Raises
        ------
        ChannelParameterError
            Every problem of the three stages together, keys prefixed with the stage
            (``"fading.k_factor"``); an :class:`~channel.errors.UnknownModelError` if every
            problem is an unknown model.
        """
        problems: list[tuple[str, str]] = []
        models: list[object] = []
        unknown_only = True
        for stage, name, params in (
            ("path_loss", path_loss, path_loss_params),
            ("fading", fading, fading_params),
            ("reception", reception, reception_params),
        ):
            try:
                models.append(build(stage, name, params or {}))
            except ChannelParameterError as exc:
                unknown_only &= isinstance(exc, UnknownModelError)
                problems.extend(
                    (key if key == stage else f"{stage}.{key}", msg) for key, msg in exc.problems
                )
        if problems:
            raise (UnknownModelError if unknown_only else ChannelParameterError)(problems)
        pl, fa, re = models
        return cls(pl, fa, re)  # type: ignore[arg-type]

    def rx_power_dbm(
        self,
        tx_power_dbm: float | FloatArray,
        distance_m: FloatArray,
        freq_hz: float,
        rng: np.random.Generator,
    ) -> FloatArray:
        """Received power of one frame at ``n`` receivers (dBm), fading drawn from ``rng``.

        Parameters
        ----------
        tx_power_dbm : float or ndarray, shape (n,)
            Transmit power (dBm).
        distance_m : ndarray, shape (n,)
            Transmitter–receiver distances (m), > 0.
        freq_hz : float
            Carrier frequency (Hz).
        rng : numpy.random.Generator
            Stream for the fading draws (``n`` links' worth).

        Returns
        -------
        ndarray, shape (n,)
            ``P_t + G_path(d) + 10 log10 ζ`` (dBm).
        """
        power = self.path_loss.gain_db(distance_m, freq_hz)
        power += tx_power_dbm
        if not self._unit_fading:
            zeta = self.fading.power_gain(rng, power.shape[0])
            fade_db = np.log10(zeta, out=zeta) if zeta.dtype == np.float64 else np.log10(zeta)
            fade_db *= 10.0
            power += fade_db
        return power

    def decide(
        self,
        rx_power_dbm: FloatArray,
        interference_mw: FloatArray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        """The reception model's decision; see :meth:`channel.protocols.ReceptionModel.decide`."""
        return self.reception.decide(rx_power_dbm, interference_mw, rate_mbps, frame_bytes, rng)

    def __repr__(self) -> str:
        return f"Channel({self.path_loss!r}, {self.fading!r}, {self.reception!r})"
