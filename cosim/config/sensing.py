"""``[sensing]``: sensor noise."""

from __future__ import annotations

from dataclasses import dataclass, field

from cosim.config.schema import meta


@dataclass(frozen=True)
class SensingSection:
    """``[sensing]``: Gaussian sensor noise (standard deviations)."""

    position_noise_m: float = field(default=0.02, metadata=meta("odometry x, y noise (m)", min=0.0))
    steering_noise_rad: float = field(
        default=0.002, metadata=meta("steering-angle noise (rad)", min=0.0)
    )
    power_noise_w: float = field(default=10.0, metadata=meta("rotor-power noise (W)", min=0.0))
    power_mode: str = field(
        default="signed",
        metadata=meta(
            "signed (negative while braking) | traction (clipped at 0)",
            choices=("signed", "traction"),
        ),
    )
