"""Reception decision models: the paper's threshold rule and SINR with the NIST error model.

Both are vectorised over the receivers of one frame and say, per receiver, why a detected frame
was lost (:class:`~channel.protocols.LossCause` ``PRO`` or ``COL``); preamble detection (``SEN``)
and receiver state (``RXB``, ``HALF_DUPLEX``) are the medium's. :func:`as_reception_model`
adapts version-1 plug-ins (``sync_threshold_dbm``) to the version-2 protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from channel.errors import ChannelParameterError, UnknownModelError
from channel.goubet import eb_n0_db, frame_error_rate
from channel.nist import certain_success_snr, chunk_success_rate, snr_for_per_db
from channel.params import Problems, derived, param, raise_if_any, require_finite, require_positive
from channel.protocols import FloatArray, LossCause, Reception, ReceptionModel, ReceptionModelV1
from channel.rates import RATES
from channel.rates import rate as lookup_rate

BOLTZMANN_J_PER_K = 1.380649e-23

ERROR_MODELS = ("nist", "goubet2015")
"""Frame error models of :class:`SinrReception`."""

_PRO = np.int8(LossCause.PRO)
_COL = np.int8(LossCause.COL)


def thermal_noise_dbm(temperature_k: float, bandwidth_hz: float, noise_figure_db: float) -> float:
    """Receiver noise floor ``N = k T B · NF`` (dBm); 290 K, 10 MHz, 7 dB give −96.98 dBm."""
    return (
        10.0 * math.log10(BOLTZMANN_J_PER_K * temperature_k * bandwidth_hz * 1e3) + noise_figure_db
    )


def _sensitivity_table(override_dbm: float | None) -> dict[float, float]:
    return {
        r: (s.sensitivity_dbm if override_dbm is None else override_dbm) for r, s in RATES.items()
    }


def _check_frame(frame_bytes: int) -> None:
    if frame_bytes < 1:
        raise ChannelParameterError([("frame_bytes", f"must be ≥ 1 byte, got {frame_bytes!r}")])


@dataclass(frozen=True)
class ThresholdReception:
    """The paper's rule: decoded iff ``P_r ≥ S(rate)`` and ``P_r / I ≥ capture threshold``.


    ``S(rate)`` is the rate's sensitivity (:mod:`channel.rates`) unless ``sensitivity_dbm``
    overrides it for every rate. The capture threshold defaults to the SNR at which the NIST
    model gives ``capture_per`` (10 %) packet error rate for the frame's rate and size — e.g.
    3.1 / 8.9 / 15.6 / 21.6 dB for 74 B at 3 / 9 / 18 / 27 Mbps; ``capture_threshold_db`` fixes
    it for every rate instead. The ratio is signal to interference only: the paper's model has
    no noise floor (the sensitivity stands in for it). Causes: ``PRO`` below the sensitivity
    (the medium detected the preamble, but the data rate cannot be decoded), otherwise ``COL``.
    """

    sensitivity_dbm: float | None = param(
        None, "sensitivity for every rate (dBm); None: the rate's table value"
    )
    capture_threshold_db: float | None = param(
        None, "minimum signal-to-interference ratio (dB); None: NIST SNR for capture_per"
    )
    capture_per: float = param(
        0.1, "packet error rate defining the default capture threshold (probability, 0..1)"
    )
    _sensitivity: dict[float, float] = field(init=False, repr=False, compare=False)

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        if self.sensitivity_dbm is not None:
            require_finite(problems, "sensitivity_dbm", self.sensitivity_dbm)
        if self.capture_threshold_db is not None:
            require_finite(problems, "capture_threshold_db", self.capture_threshold_db)
        if not 0.0 < self.capture_per < 1.0:
            problems.append(("capture_per", f"must be in (0, 1), got {self.capture_per!r}"))
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        object.__setattr__(self, "_sensitivity", _sensitivity_table(self.sensitivity_dbm))

    def rate_sensitivity_dbm(self, rate_mbps: float) -> float:
        """The rate's sensitivity (dBm): the cut below which a frame is ``PRO``."""
        found = self._sensitivity.get(rate_mbps)
        if found is None:
            lookup_rate(rate_mbps)  # raises for a rate 802.11p does not have
            found = self._sensitivity[float(rate_mbps)]
        return found

    def capture_db(self, rate_mbps: float, frame_bytes: int) -> float:
        """Signal-to-interference ratio (dB) a frame of this rate and size needs to survive."""
        if self.capture_threshold_db is not None:
            return self.capture_threshold_db
        _check_frame(frame_bytes)
        return snr_for_per_db(float(rate_mbps), int(frame_bytes), self.capture_per)

    def decide(
        self,
        rx_power_dbm: FloatArray,
        interference_mw: FloatArray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        """Decide reception at ``n`` receivers; see :class:`channel.protocols.ReceptionModel`.

        Deterministic: ``rng`` is not used.
        """
        sensitivity = self.rate_sensitivity_dbm(rate_mbps)
        rx = np.asarray(rx_power_dbm, dtype=np.float64)
        interference = np.asarray(interference_mw, dtype=np.float64)
        below = rx < sensitivity
        if not np.count_nonzero(interference):  # NaN counts, as in any(); cheaper on small n
            # The common case (no overlapping frame): no capture threshold needed.
            _check_frame(frame_bytes)
            cause = below.view(np.int8) * _PRO
            return Reception(decoded=~below, cause=cause, sinr_db=np.full(rx.shape, np.inf))
        capture = self.capture_db(rate_mbps, frame_bytes)
        # Only the receivers with an interferer need the ratio (usually a small subset).
        hit = (interference != 0.0).nonzero()[0]  # NaN counts, as in flatnonzero; 2× faster
        sir_hit_db = np.log10(interference[hit])
        sir_hit_db *= -10.0
        sir_hit_db += rx[hit]
        sir_db = np.full(rx.shape, np.inf)
        sir_db[hit] = sir_hit_db
        cause = below.view(np.int8) * _PRO
        lost_to_interference = hit[(sir_hit_db < capture) & ~below[hit]]
        cause[lost_to_interference] = _COL
        decoded = ~below
        decoded[lost_to_interference] = False
        return Reception(decoded=decoded, cause=cause, sinr_db=sir_db)


@dataclass(frozen=True)
class SinrReception:
    """SINR against thermal noise plus interference, an error model, one Bernoulli draw.

    ``SINR = P / (N + I)`` with ``N = k T B NF``. There is no sensitivity cut: every receiver
    the medium locked on the frame decodes it with probability ``PSR(SINR)`` using one uniform
    ``u`` per receiver (drawn for every receiver, so the stream advances by ``n`` whatever
    happens). A failed frame is ``COL`` if it would have been decoded with the same ``u``
    without the interferers (``u < PSR(P / N)``), else ``PRO``. ``error_model`` chooses PSR:
    ``"nist"`` is ``chunk_success_rate(rate, SINR, 8 × frame_bytes)``; ``"goubet2015"`` is
    ``1 − FER(Eb/N0)`` of :mod:`channel.goubet` (the curve Sepulcre et al. 2022 use, one curve
    for every rate and frame size).
    """

    error_model: str = param("nist", "frame error model: 'nist' or 'goubet2015' (Sepulcre 2022)")
    noise_figure_db: float = param(7.0, "receiver noise figure NF (dB, ≥ 0)")
    temperature_k: float = param(290.0, "noise temperature T (K, > 0)")
    bandwidth_hz: float = param(10e6, "noise bandwidth B (Hz, > 0)")
    _noise_mw: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        if not (0.0 <= self.noise_figure_db < float("inf")):
            problems.append(
                ("noise_figure_db", f"must be a finite dB value ≥ 0, got {self.noise_figure_db!r}")
            )
        require_positive(problems, "temperature_k", self.temperature_k)
        require_positive(problems, "bandwidth_hz", self.bandwidth_hz)
        if self.error_model not in ERROR_MODELS:
            problems.append(
                (
                    "error_model",
                    f"must be one of {', '.join(ERROR_MODELS)}, got {self.error_model!r}",
                )
            )
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        noise_dbm = thermal_noise_dbm(self.temperature_k, self.bandwidth_hz, self.noise_figure_db)
        object.__setattr__(self, "_noise_mw", 10.0 ** (noise_dbm / 10.0))

    @property
    def noise_dbm(self) -> float:
        """Thermal noise floor ``k T B NF`` (dBm)."""
        return 10.0 * math.log10(self._noise_mw)

    def rate_sensitivity_dbm(self, rate_mbps: float) -> float:
        """The rate's table sensitivity (dBm): a reference level for plots, not a cut."""
        return lookup_rate(rate_mbps).sensitivity_dbm

    def decide(
        self,
        rx_power_dbm: FloatArray,
        interference_mw: FloatArray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        """Decide reception at ``n`` receivers; see :class:`channel.protocols.ReceptionModel`.

        Draws exactly ``n`` uniforms from ``rng``.
        """
        _check_frame(frame_bytes)
        rx = np.asarray(rx_power_dbm, dtype=np.float64)
        interference = np.asarray(interference_mw, dtype=np.float64)
        signal_mw = np.power(10.0, rx / 10.0)
        sinr = signal_mw / (interference + self._noise_mw)
        n_bits = 8 * int(frame_bytes)
        u = rng.random(rx.shape)
        psr = self._success_rate(rate_mbps, sinr, n_bits)
        failed = u >= psr
        cause = failed.view(np.int8) * _PRO
        interfered = failed & (interference > 0.0)
        if np.count_nonzero(interfered):
            snr_alone = signal_mw[interfered] / self._noise_mw
            would_decode = u[interfered] < self._success_rate(rate_mbps, snr_alone, n_bits)
            cause[np.flatnonzero(interfered)[would_decode]] = _COL
        return Reception(decoded=~failed, cause=cause, sinr_db=10.0 * np.log10(sinr))

    def _success_rate(self, rate_mbps: float, sinr: FloatArray, n_bits: int) -> FloatArray:
        """PSR of the error model at linear ``sinr`` (shape kept)."""
        if self.error_model == "goubet2015":
            sinr_db = 10.0 * np.log10(np.maximum(sinr, 1e-30))
            return 1.0 - frame_error_rate(eb_n0_db(sinr_db, rate_mbps, self.bandwidth_hz))
        # NIST only where the outcome is uncertain: below the SNR where the success rate is
        # exactly 1.0 (same result as evaluating everywhere).
        psr = np.ones(sinr.shape)
        uncertain = np.flatnonzero(sinr < certain_success_snr(rate_mbps))
        if uncertain.size:
            psr[uncertain] = chunk_success_rate(rate_mbps, sinr[uncertain], n_bits)
        return psr


_V1_CAUSES = np.full(256, _PRO, dtype=np.int8)
_V1_CAUSES[0] = 0
_V1_CAUSES[int(LossCause.COL)] = _COL
"""Version-1 cause → version-2 cause: INTERFERENCE → COL, anything else lost → PRO."""


@dataclass(frozen=True)
class SyncThresholdAdapter:
    """A version-1 reception plug-in (``sync_threshold_dbm`` + ``decide``) as a version-2 model.

    Interpretation: the plug-in's ``sync_threshold_dbm(rate)`` is read as the rate's *decoding*
    sensitivity, never as a carrier-sense or locking level (the medium detects preambles at
    ``radio.cca_threshold_dbm`` whatever the rate). A receiver the medium locked on a frame
    below that level loses it as ``PRO``; elsewhere the plug-in's own decision stands, its
    version-1 causes mapped to version 2: ``INTERFERENCE`` → ``COL``, ``BELOW_SENSITIVITY``
    and ``BIT_ERRORS`` (and any other non-zero code) → ``PRO``.
    """

    model: ReceptionModelV1

    def rate_sensitivity_dbm(self, rate_mbps: float) -> float:
        """The plug-in's ``sync_threshold_dbm(rate_mbps)`` (dBm)."""
        return float(self.model.sync_threshold_dbm(rate_mbps))

    def decide(
        self,
        rx_power_dbm: FloatArray,
        interference_mw: FloatArray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        """The plug-in's decision with version-2 causes (see the class docstring)."""
        out = self.model.decide(rx_power_dbm, interference_mw, rate_mbps, frame_bytes, rng)
        rx = np.asarray(rx_power_dbm, dtype=np.float64)
        decoded = np.asarray(out.decoded, dtype=bool)
        cause = _V1_CAUSES[np.asarray(out.cause).astype(np.uint8)]
        cause[~decoded & (cause == 0)] = _PRO
        cause[rx < self.rate_sensitivity_dbm(rate_mbps)] = _PRO
        return Reception(decoded=cause == 0, cause=cause, sinr_db=np.asarray(out.sinr_db))

    def __repr__(self) -> str:
        return f"SyncThresholdAdapter({self.model!r})"


def as_reception_model(model: object) -> ReceptionModel:
    """``model`` itself if it satisfies the version-2 protocol, else its version-1 adapter.

    Raises
    ------
    UnknownModelError
        If ``model`` has neither ``rate_sensitivity_dbm`` nor ``sync_threshold_dbm`` next to
        ``decide``.
    """
    if isinstance(model, ReceptionModel):
        return model
    if isinstance(model, ReceptionModelV1):
        return SyncThresholdAdapter(model)
    raise UnknownModelError(
        [
            (
                "reception",
                f"{type(model).__qualname__} satisfies neither ReceptionModel (decide, "
                "rate_sensitivity_dbm) nor version 1 (decide, sync_threshold_dbm)",
            )
        ]
    )
