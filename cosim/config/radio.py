"""``[radio]`` and ``[traffic]``: the 802.11p transmitter, MAC and what each vehicle sends."""

from __future__ import annotations

from dataclasses import dataclass, field

from channel.rates import RATES_MBPS
from cosim.config.schema import meta

ACCESS_CATEGORIES = ("AC_BK", "AC_BE", "AC_VI", "AC_VO")


@dataclass(frozen=True)
class RadioSection:
    """``[radio]``: 802.11p transmitter and MAC settings shared by every vehicle."""

    data_rate_mbps: float = field(
        default=18.0, metadata=meta("802.11p data rate at 10 MHz (Mbps)", choices=RATES_MBPS)
    )
    tx_power_dbm: float = field(
        default=20.0, metadata=meta("transmit power (dBm)", min=-30.0, max=44.8)
    )
    frequency_hz: float = field(
        default=5.9e9, metadata=meta("carrier frequency (Hz)", min=1e8, max=1e11)
    )
    access_category: str = field(
        default="AC_VO", metadata=meta("EDCA access category", choices=ACCESS_CATEGORIES)
    )
    cca_threshold_dbm: float = field(
        default=-85.0,
        metadata=meta(
            "preamble detection: a frame at or above it makes CCA busy and locks the receiver, "
            "whatever its data rate (dBm)",
            min=-120.0,
            max=0.0,
        ),
    )
    ed_threshold_dbm: float = field(
        default=-65.0,
        metadata=meta("energy-detection carrier-sense threshold (dBm)", min=-120.0, max=0.0),
    )
    cca_time_s: float = field(
        default=8e-6,
        metadata=meta(
            "CCA detection time, part of the collision window (s; 10 MHz bound 8 µs)",
            min=0.0,
            max=20e-6,
        ),
    )
    rx_tx_turnaround_s: float = field(
        default=2e-6,
        metadata=meta(
            "RX/TX turnaround time, part of the collision window (s; bound 2 µs)",
            min=0.0,
            max=10e-6,
        ),
    )
    frame_capture_db: float | None = field(
        default=None,
        metadata=meta(
            "a locked receiver re-locks on a new frame this much stronger (dB); unset: never",
            min=0.0,
            max=100.0,
        ),
    )
    cutoff_dbm: float = field(
        default=-110.0,
        metadata=meta(
            "mean power below which a station is neither receiver nor interferer (dBm)",
            min=-200.0,
            max=0.0,
        ),
    )
    queue_limit: int = field(default=16, metadata=meta("frames a station's queue holds", min=1))
    ideal: bool = field(
        default=False,
        metadata=meta(
            "ideal link: every frame arrives after airtime + d/c, no loss, no contention"
        ),
    )


@dataclass(frozen=True)
class TrafficSection:
    """``[traffic]``: what each vehicle sends, and how often."""

    sample_rate_hz: float = field(
        default=10.0, metadata=meta("sensor sampling and beacon rate (Hz)", gt=0.0, max=1000.0)
    )
    payload_bytes: int = field(
        default=12, metadata=meta("payload: position 4 + steering 2 + power 2 + time 4 (B)", min=0)
    )
    header_bytes: int = field(
        default=62, metadata=meta("UDP 8 + IPv4 20 + MAC 28 + LLC 6 (B)", min=0, max=2304)
    )
    jitter_s: float = field(
        default=0.001,
        metadata=meta(
            "each beacon is sent U(0, jitter_s) after its slot k / sample_rate_hz + phase (s)",
            min=0.0,
            max=1.0,
        ),
    )

    @property
    def frame_bytes(self) -> int:
        """Bytes on air per frame."""
        return self.payload_bytes + self.header_bytes
