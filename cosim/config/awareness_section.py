"""``[awareness]``: the bank of MJPFs every vehicle runs, and its validation."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from agents.detectors import DetectorSpecError, resolve_detector
from agents.mjpf import MJPFConfig
from cosim.config.schema import meta
from cosim.errors import Problem

OBSERVABLE = ("x", "y", "steering", "power")
SHARE_MODES = ("observations", "abnormality", "adaptive")
AGGREGATES = ("weighted_mean", "minimum", "map")
FALSE_ALARM_PREFIX = "false_alarm:"
NEIGHBOUR_MODES = ("all", "radius", "nearest")


_FILTER = MJPFConfig()


@dataclass(frozen=True)
class CalibratedDefaults:
    """The filter defaults, as produced by :mod:`cosim.awareness.calibration` (see its docs).

    ``tests/cosim/awareness/test_calibration.py`` reruns the procedure on the training scenario
    and checks it returns exactly these values; change them only by rerunning it
    (``python -m cosim.awareness.calibration scenarios/perimeter_monitoring.toml``).
    """

    state_nodes: int = 35
    derivative_nodes: int = 4
    obs_noise_scale: float = float(_FILTER.obs_noise_scale)  # type: ignore[arg-type]
    jump_probability: float = _FILTER.jump_probability
    noise_window: int = _FILTER.noise_window
    aggregate: str = str(_FILTER.aggregate)
    """Not calibrated (the likelihood does not depend on it): with the minimum, each step's θ
    is a monotone function of the best particle's Bhattacharyya distance, so θ says whether
    any hypothesis of the filter explains the observation."""


DEFAULT_FILTER = CalibratedDefaults()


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
    threshold: float | str = field(
        default="paper",
        metadata=meta(
            'operating threshold on θ: a number in [0, 1]; "paper" = 2 × mean θ of the '
            'held-out normal run; "false_alarm:q" = exceeded by a fraction q of its samples'
        ),
    )
    detection_samples: int = field(
        default=3,
        metadata=meta(
            "consecutive samples at or above the threshold that make a detection (m)", min=1
        ),
    )
    evaluation_samples: int = field(
        default=0,
        metadata=meta(
            "samples scored per pair: 0 = the whole run, N = N samples centred on the "
            "abnormal interval",
            min=0,
        ),
    )
    lost_samples: str = field(
        default="hold",
        metadata=meta(
            "how a sample whose frame was lost is scored: hold the last θ | drop it | θ = 0 | "
            "zero_observation (fed to the filter as an all-zero observation)",
            choices=("hold", "drop", "zero", "zero_observation"),
        ),
    )
    lost_samples_live: bool = field(
        default=False,
        metadata=meta(
            "apply hold | drop | zero in the observer's filter process as the run goes (its "
            "records then carry the policy's θ for every lost sample) instead of scoring them "
            "from the records afterwards; the figures are the same (tested); all-pairs bank only"
        ),
    )
    heldout_seed_offset: int = field(
        default=1,
        metadata=meta(
            "the held-out normal run is the training scenario with seed + this offset", min=1
        ),
    )
    detector: str = field(
        default="mjpf",
        metadata=meta(
            "the detector: mjpf (built-in) | kalman (built-in baseline) | "
            '"package.module:Class" (a plug-in, see docs/awareness.md)'
        ),
    )
    n_particles: int = field(default=200, metadata=meta("particles per MJPF", min=1, max=100_000))
    jump_probability: float = field(
        default=DEFAULT_FILTER.jump_probability,
        metadata=meta("ε: probability a particle jumps to a word drawn from π", min=0.0, lt=1.0),
    )
    aggregate: str = field(
        default=DEFAULT_FILTER.aggregate,
        metadata=meta("θ over particles: weighted_mean | minimum | map", choices=AGGREGATES),
    )
    obs_noise_scale: float | tuple[float, ...] = field(
        default=DEFAULT_FILTER.obs_noise_scale,
        metadata=meta(
            "observation noise R as a multiple of the training one-step error variance "
            "(one number, or one per observed column)",
            gt=0.0,
            each=True,
        ),
    )
    obs_noise_std: tuple[float, ...] = field(
        default=(),
        metadata=meta(
            "absolute observation noise standard deviation per observed column (raw units: m, "
            "rad, W); overrides obs_noise_scale when given",
            gt=0.0,
            each=True,
        ),
    )
    noise_window: int = field(
        default=DEFAULT_FILTER.noise_window,
        metadata=meta(
            "sensor-noise adaptation: 0 = off; N = R is widened per column by the ratio of the "
            "median squared second difference of the last N observations to the training one",
            min=0,
        ),
    )
    position_noise: str = field(
        default="pooled",
        metadata=meta(
            "position block of Q: pooled over words | each word's own",
            choices=("pooled", "word"),
        ),
    )
    state_nodes: int = field(
        default=DEFAULT_FILTER.state_nodes, metadata=meta("GNG-U nodes on states", min=2)
    )
    derivative_nodes: int = field(
        default=DEFAULT_FILTER.derivative_nodes,
        metadata=meta("GNG-U nodes on derivatives", min=2),
    )
    neighbours: str = field(
        default="all",
        metadata=meta(
            "which neighbours a vehicle filters: all (N × N filters) | radius (those heard "
            "within neighbour_radius_m) | nearest (the neighbour_count nearest heard)",
            choices=NEIGHBOUR_MODES,
        ),
    )
    neighbour_radius_m: float = field(
        default=300.0,
        metadata=meta("radius: largest distance to a filtered neighbour (m)", gt=0.0),
    )
    neighbour_count: int = field(
        default=4, metadata=meta("nearest: neighbours filtered per vehicle (k)", min=1)
    )
    neighbour_timeout_s: float = field(
        default=1.0,
        metadata=meta(
            "radius/nearest: a neighbour not heard or not selected for longer loses its filter (s)",
            gt=0.0,
        ),
    )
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
    check_threshold(section.threshold, problems)
    if section.detector != "mjpf":
        try:
            resolve_detector(section.detector)
        except DetectorSpecError as exc:
            problems.append(Problem("awareness.detector", str(exc)))
    if section.lost_samples_live and section.neighbours != "all":
        problems.append(
            Problem(
                "awareness.lost_samples_live",
                "applies to the all-pairs bank only: expected false with "
                f"awareness.neighbours = {section.neighbours!r} (score the policies from the "
                "records instead: summary.json or cosim score)",
            )
        )
    n_cols = len(section.observe)
    scale = section.obs_noise_scale
    if isinstance(scale, tuple) and len(scale) != n_cols:
        problems.append(
            Problem(
                "awareness.obs_noise_scale",
                f"expected one number or {n_cols} (one per awareness.observe column), "
                f"got {len(scale)}",
            )
        )
    if section.obs_noise_std and len(section.obs_noise_std) != n_cols:
        problems.append(
            Problem(
                "awareness.obs_noise_std",
                f"expected {n_cols} numbers (one per awareness.observe column), "
                f"got {len(section.obs_noise_std)}",
            )
        )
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


def check_threshold(value: float | str, problems: list[Problem]) -> None:
    """A threshold is a number in [0, 1], ``"paper"`` or ``"false_alarm:q"`` with q in (0, 1)."""
    expected = 'expected a number in [0, 1], "paper" or "false_alarm:q" with 0 < q < 1'
    if isinstance(value, float):
        if not 0.0 <= value <= 1.0:
            problems.append(Problem("awareness.threshold", f"{expected}, got {value!r}"))
        return
    if value == "paper":
        return
    if value.startswith(FALSE_ALARM_PREFIX):
        try:
            q = float(value[len(FALSE_ALARM_PREFIX) :])
        except ValueError:
            q = -1.0
        if 0.0 < q < 1.0:
            return
    problems.append(Problem("awareness.threshold", f"{expected}, got {value!r}"))
