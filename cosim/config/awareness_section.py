"""``[awareness]``: the bank of MJPFs every vehicle runs, and its validation."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from cosim.config.schema import meta
from cosim.errors import Problem

OBSERVABLE = ("x", "y", "steering", "power")
SHARE_MODES = ("observations", "abnormality", "adaptive")


@dataclass(frozen=True)
class AwarenessSection:
    """``[awareness]``: every vehicle filters every vehicle with a learned switching DBN."""

    enabled: bool = field(default=False, metadata=meta("run the bank of MJPFs in every vehicle"))
    training: str = field(
        default="",
        metadata=meta("training scenario file (relative to this file), learned on demand"),
    )
    model_dir: str = field(
        default="", metadata=meta("directory of saved models (cosim train); overrides training")
    )
    cache_dir: str = field(
        default=".cosim-cache", metadata=meta("where models learned on demand are cached")
    )
    share: str = field(
        default="observations",
        metadata=meta(
            "what frames carry: observations | abnormality | adaptive", choices=SHARE_MODES
        ),
    )
    observe: tuple[str, ...] = field(
        default=OBSERVABLE,
        metadata=meta("observation columns the models use: x, y, steering, power"),
    )
    threshold: float = field(
        default=0.4,
        metadata=meta("operating threshold on θ for ACC and detection", min=0.0, max=1.0),
    )
    n_particles: int = field(default=200, metadata=meta("particles per MJPF", min=1, max=100_000))
    obs_noise_scale: float = field(
        default=10.0, metadata=meta("observation noise R as a multiple of training errors", gt=0.0)
    )
    state_nodes: int = field(default=35, metadata=meta("GNG-U nodes on states", min=2))
    derivative_nodes: int = field(default=35, metadata=meta("GNG-U nodes on derivatives", min=2))
    adaptive_loss_ratio: float = field(
        default=0.1,
        metadata=meta(
            "adaptive: send observations while the link loss ratio is below", min=0.0, max=1.0
        ),
    )
    adaptive_distance_m: float = field(
        default=80.0, metadata=meta("adaptive: ... and the distance is below (m)", gt=0.0)
    )
    adaptive_window: int = field(
        default=50, metadata=meta("adaptive: frames the loss ratio is estimated over", min=1)
    )
    adaptive_probe_every: int = field(
        default=10,
        metadata=meta(
            "adaptive: in abnormality mode, every n-th frame carries observations", min=1
        ),
    )


def resolve_awareness(
    section: AwarenessSection, base_dir: Path, problems: list[Problem]
) -> AwarenessSection:
    """Check ``[awareness]`` and make its paths absolute."""
    unknown = [c for c in section.observe if c not in OBSERVABLE]
    if unknown or not section.observe or len(set(section.observe)) != len(section.observe):
        problems.append(
            Problem(
                "awareness.observe",
                f"expected distinct names from {OBSERVABLE}, got {list(section.observe)}",
            )
        )
    paths: dict[str, str] = {}
    for key in ("training", "model_dir", "cache_dir"):
        value = getattr(section, key)
        paths[key] = str((base_dir / value).resolve()) if value else ""
    if section.enabled and not (paths["training"] or paths["model_dir"]):
        problems.append(
            Problem("awareness.training", "missing: name a training scenario or a model_dir")
        )
    if paths["training"] and not Path(paths["training"]).is_file():
        problems.append(Problem("awareness.training", f"file not found: {paths['training']}"))
    if paths["model_dir"] and not Path(paths["model_dir"]).is_dir():
        problems.append(
            Problem("awareness.model_dir", f"directory not found: {paths['model_dir']}")
        )
    return dataclasses.replace(
        section,
        training=paths["training"],
        model_dir=paths["model_dir"],
        cache_dir=paths["cache_dir"],
    )
