"""The highway configurations of Sepulcre et al. 2022 and their published PDR-vs-distance curves.

M. Sepulcre, M. Gonzalez-Martín, J. Gozalvez, R. Molina-Masegosa, B. Coll-Perales, "Analytical
Models of the Performance of IEEE 802.11p Vehicle to Vehicle Communications", IEEE TVT 71(1),
2022, published simulated PDR curves per configuration, named like
``0.12vehm_18Mbps_10Hz_Pt23_190Bytes`` (density, data rate, beacon rate, transmit power, packet
size). The project's copy is ``shared/reference/data/sepulcre2022_pdr_vs_distance.csv`` (columns
``config, distance_m, pdr``; distances 0–500 m in 25 m steps).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cosim.errors import CosimError

FloatArray = NDArray[np.float64]

NAME = re.compile(
    r"^(?P<density>[0-9.]+)vehm_(?P<rate>[0-9.]+)Mbps_(?P<hz>[0-9.]+)Hz_Pt(?P<power>-?[0-9.]+)_"
    r"(?P<size>[0-9]+)Bytes$"
)
HEADER_BYTES = 30
"""Headers on air besides the packet in the model (its ``H``): on-air size is B + 30 bytes."""


class ReferenceError(CosimError):
    """The reference file is missing or not in the expected format."""


@dataclass(frozen=True, slots=True)
class HighwayConfig:
    """One configuration of the study.

    Attributes
    ----------
    density_per_m : float
        Vehicles per metre of highway (veh/m).
    rate_mbps : float
        802.11p data rate (Mbps).
    beacon_hz : float
        Packets per second per vehicle (Hz).
    tx_power_dbm : float
        Transmit power (dBm).
    packet_bytes : int
        Packet size B (bytes); on air B + :data:`HEADER_BYTES`.
    """

    density_per_m: float
    rate_mbps: float
    beacon_hz: float
    tx_power_dbm: float
    packet_bytes: int

    @classmethod
    def parse(cls, name: str) -> HighwayConfig:
        """The configuration a name such as ``0.06vehm_6Mbps_10Hz_Pt23_190Bytes`` means."""
        match = NAME.match(name)
        if match is None:
            raise ReferenceError(
                f"configuration {name!r}: expected <density>vehm_<rate>Mbps_<hz>Hz_Pt<dBm>_<B>Bytes"
            )
        return cls(
            float(match["density"]),
            float(match["rate"]),
            float(match["hz"]),
            float(match["power"]),
            int(match["size"]),
        )

    @property
    def name(self) -> str:
        """The reference name (``0.12vehm_18Mbps_10Hz_Pt23_190Bytes``)."""
        return (
            f"{self.density_per_m:g}vehm_{self.rate_mbps:g}Mbps_{self.beacon_hz:g}Hz_"
            f"Pt{self.tx_power_dbm:g}_{self.packet_bytes}Bytes"
        )

    def overrides(self) -> list[str]:
        """``--set`` assignments turning ``scenarios/highway.toml`` into this configuration."""
        return [
            f"mobility.highway.density_per_m={self.density_per_m!r}",
            f"radio.data_rate_mbps={self.rate_mbps!r}",
            f"traffic.sample_rate_hz={self.beacon_hz!r}",
            f"radio.tx_power_dbm={self.tx_power_dbm!r}",
            f"traffic.payload_bytes={self.packet_bytes}",
            f"traffic.header_bytes={HEADER_BYTES}",
        ]


@dataclass(frozen=True, slots=True)
class Curve:
    """A PDR-vs-distance curve: ``distance_m`` (n,) increasing, ``pdr`` (n,) in [0, 1]."""

    distance_m: FloatArray
    pdr: FloatArray

    def at(self, distance_m: FloatArray) -> FloatArray:
        """The curve linearly interpolated at ``distance_m`` (within its range)."""
        return np.interp(np.asarray(distance_m, dtype=np.float64), self.distance_m, self.pdr)


def load_reference(path: Path) -> dict[HighwayConfig, Curve]:
    """Every configuration's published curve in ``path`` (CSV ``config, distance_m, pdr``)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ReferenceError(f"{path}: cannot read the reference curves: {exc}") from None
    rows = list(csv.DictReader(text.splitlines()))
    if not rows or set(rows[0]) != {"config", "distance_m", "pdr"}:
        raise ReferenceError(f"{path}: expected the columns config, distance_m, pdr")
    points: dict[str, list[tuple[float, float]]] = {}
    for row in rows:
        points.setdefault(row["config"], []).append((float(row["distance_m"]), float(row["pdr"])))
    curves = {}
    for name, pairs in points.items():
        pairs.sort()
        d, p = (np.array(v, dtype=np.float64) for v in zip(*pairs, strict=True))
        curves[HighwayConfig.parse(name)] = Curve(d, p)
    return curves


@dataclass(frozen=True, slots=True)
class Deviation:
    """How far a simulated curve is from the reference, over the compared bins."""

    mean_abs: float
    max_abs: float
    at_max_m: float
    bins: int


def deviation(centre_m: FloatArray, pdr: FloatArray, reference: Curve) -> Deviation:
    """|ΔPDR| between simulated bins (centres ``centre_m``, PDR ``pdr``) and the reference.

    Only bins whose centre lies within the reference's distance range and whose PDR is defined
    are compared; the reference is interpolated linearly at the bin centres.
    """
    centre = np.asarray(centre_m, dtype=np.float64)
    sim = np.asarray(pdr, dtype=np.float64)
    keep = (centre >= reference.distance_m[0]) & (centre <= reference.distance_m[-1])
    keep &= np.isfinite(sim)
    if not np.count_nonzero(keep):
        raise ReferenceError("no simulated bin lies within the reference's distances")
    diff = np.abs(sim[keep] - reference.at(centre[keep]))
    worst = int(np.argmax(diff))
    return Deviation(float(diff.mean()), float(diff[worst]), float(centre[keep][worst]), diff.size)
