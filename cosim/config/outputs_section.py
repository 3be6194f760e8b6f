"""``[outputs]``: how a run's logs are written (format, when a run counts as large, aggregates)."""

from __future__ import annotations

from dataclasses import dataclass, field

from cosim.config.schema import meta

LOG_FORMATS = ("auto", "csv", "parquet", "none")


@dataclass(frozen=True)
class OutputsSection:
    """``[outputs]``: formats of the streamed logs and the resolution of the aggregates.

    A run is *large* when it has more than ``large_run_vehicles`` vehicles: its ``auto`` logs are
    Parquet, its delay percentiles come from a fixed-bin histogram and the per-link figures
    (which need the whole frame log in memory) are not drawn. A small run keeps CSV logs and
    exact percentiles, so its files are those of earlier versions.
    """

    frames: str = field(
        default="auto",
        metadata=meta(
            "frame and transmission logs: auto (csv for small runs, parquet for large ones) | "
            "csv | parquet | none",
            choices=LOG_FORMATS,
        ),
    )
    samples: str = field(
        default="auto",
        metadata=meta(
            "sample log (states and sensor readings): auto | csv | parquet | none",
            choices=LOG_FORMATS,
        ),
    )
    large_run_vehicles: int = field(
        default=20,
        metadata=meta(
            "a run with more vehicles than this is large (parquet, histogram percentiles)", min=1
        ),
    )
    distance_bin_m: float = field(
        default=25.0, metadata=meta("width of the distance bins of PDR and loss causes (m)", gt=0.0)
    )
    delay_bin_s: float = field(
        default=1e-5,
        metadata=meta("large runs: bin width of the delay histograms (s)", gt=0.0, max=1.0),
    )

    def is_large(self, n_vehicles: int) -> bool:
        """Whether a run of ``n_vehicles`` vehicles is large."""
        return n_vehicles > self.large_run_vehicles

    def format_of(self, log: str, n_vehicles: int) -> str:
        """``csv``, ``parquet`` or ``none`` for the log ``"frames"`` or ``"samples"``."""
        chosen = str(getattr(self, log))
        if chosen != "auto":
            return chosen
        return "parquet" if self.is_large(n_vehicles) else "csv"
