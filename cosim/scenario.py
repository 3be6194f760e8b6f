"""Scenario files: the TOML schema, validation with dotted paths, and the frozen :class:`Scenario`.

``load_scenario(path, overrides)`` reads a file, applies ``--set`` overrides, validates every
table (collecting all problems) and returns a :class:`Scenario` with defaults resolved. Any
problem raises :class:`cosim.errors.ScenarioError` naming the file and the dotted key.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from channel.rates import RATES_MBPS
from cosim.channel_config import ChannelConfig, build_channel_config
from cosim.errors import Problem, ScenarioError
from cosim.overrides import apply_overrides
from cosim.schema import build_section, to_table, unknown_key

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
"""A run name is also a directory name: no separators, no leading dot."""

ACCESS_CATEGORIES = ("AC_BK", "AC_BE", "AC_VI", "AC_VO")


def meta(doc: str, **rules: Any) -> dict[str, Any]:
    """Field metadata: a one-line doc (with unit) and validation rules."""
    return {"doc": doc, **rules}


@dataclass(frozen=True)
class ScenarioSection:
    """``[scenario]``: identity, seed and length of the run."""

    name: str = field(
        default="", metadata=meta("run name (default: the file's stem); letters, digits, - _ .")
    )
    description: str = field(default="", metadata=meta("free text"))
    seed: int = field(default=1, metadata=meta("root seed of numpy.random.SeedSequence", min=0))
    duration_s: float = field(
        default=200.0, metadata=meta("simulated time (s)", gt=0.0, max=86_400.0)
    )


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
    ed_threshold_dbm: float = field(
        default=-65.0,
        metadata=meta("energy-detection carrier-sense threshold (dBm)", min=-120.0, max=0.0),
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

    @property
    def frame_bytes(self) -> int:
        """Bytes on air per frame."""
        return self.payload_bytes + self.header_bytes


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


@dataclass(frozen=True)
class TrackSection:
    """``[mobility.track]``: the closed rounded-rectangle loop."""

    length_m: float = field(default=38.0, metadata=meta("outer extent along x (m)", gt=0.0))
    width_m: float = field(default=33.0, metadata=meta("outer extent along y (m)", gt=0.0))
    corner_radius_m: float = field(default=3.5, metadata=meta("corner radius (m)", gt=0.0))


@dataclass(frozen=True)
class LeaderSection:
    """``[mobility.leader]``."""

    cruise_speed_mps: float = field(
        default=1.7, metadata=meta("lane-following speed (m/s)", gt=0.0, max=20.0)
    )


@dataclass(frozen=True)
class FollowerSection:
    """``[mobility.follower]``: IDM car following, or a scripted speed profile."""

    initial_gap_m: float = field(
        default=6.0, metadata=meta("bumper-to-bumper gap at start, along the path (m)", gt=0.0)
    )
    time_headway_s: float = field(
        default=1.5, metadata=meta("IDM desired time headway (s)", gt=0.0)
    )
    min_gap_m: float = field(default=2.0, metadata=meta("IDM jam distance (m)", gt=0.0))
    speed_profile: tuple[tuple[float, float], ...] = field(
        default=(),
        metadata=meta("[[time_s, speed_mps], ...] replacing IDM (the distance study); [] = IDM"),
    )


@dataclass(frozen=True)
class PedestrianSection:
    """``[mobility.pedestrian]``: a pedestrian crossing in front of the leader."""

    enabled: bool = field(default=False, metadata=meta("whether the pedestrian appears"))
    time_s: float = field(default=100.0, metadata=meta("when it steps onto the track (s)", min=0.0))
    ahead_m: float = field(
        default=8.0, metadata=meta("where: distance ahead of the leader along the path (m)", gt=0.0)
    )
    crossing_duration_s: float = field(
        default=6.0, metadata=meta("how long it stays on the track (s)", gt=0.0)
    )


@dataclass(frozen=True)
class ParkedSection:
    """``[mobility.parked]``: vehicles at fixed positions (link-budget studies)."""

    layout: str = field(
        default="pair", metadata=meta("pair | line | road", choices=("pair", "line", "road"))
    )
    distance_m: float = field(
        default=20.0, metadata=meta("pair: distance between the two (m)", gt=0.0)
    )
    count: int = field(default=2, metadata=meta("line/road: number of vehicles", min=2, max=5000))
    length_m: float = field(
        default=100.0, metadata=meta("line: length they are spread over (m)", gt=0.0)
    )
    spacing_m: float = field(
        default=20.0, metadata=meta("road: distance between neighbours (m)", gt=0.0)
    )


@dataclass(frozen=True)
class MobilitySection:
    """``[mobility]``: how vehicles move."""

    kind: str = field(
        default="track", metadata=meta("track | road | parked", choices=("track", "road", "parked"))
    )
    motion_step_s: float = field(
        default=0.02, metadata=meta("kinematics integration step (s)", gt=0.0, max=0.1)
    )
    followers: int = field(
        default=1, metadata=meta("track/road: vehicles behind the leader", min=0)
    )
    road_length_m: float = field(
        default=2000.0, metadata=meta("road: length of the straight road (m)", gt=0.0)
    )
    track: TrackSection = field(default_factory=TrackSection)
    leader: LeaderSection = field(default_factory=LeaderSection)
    follower: FollowerSection = field(default_factory=FollowerSection)
    pedestrian: PedestrianSection = field(default_factory=PedestrianSection)
    parked: ParkedSection = field(default_factory=ParkedSection)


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


SECTIONS: dict[str, type] = {
    "scenario": ScenarioSection,
    "radio": RadioSection,
    "traffic": TrafficSection,
    "sensing": SensingSection,
    "mobility": MobilitySection,
    "awareness": AwarenessSection,
}
KNOWN_TABLES = (*SECTIONS, "channel")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario with every default resolved. Immutable."""

    source: str
    scenario: ScenarioSection
    radio: RadioSection
    traffic: TrafficSection
    sensing: SensingSection
    mobility: MobilitySection
    awareness: AwarenessSection
    channel: ChannelConfig

    @property
    def name(self) -> str:
        """The run's name."""
        return self.scenario.name

    def to_table(self) -> dict[str, Any]:
        """Nested plain data of the resolved scenario (TOML/JSON-writable)."""
        out: dict[str, Any] = {name: to_table(getattr(self, name)) for name in SECTIONS}
        out["channel"] = self.channel.to_table()
        return out


def validate_table(
    table: Mapping[str, Any], source: str, default_name: str = "", base_dir: Path | None = None
) -> Scenario:
    """Validate raw tables; raise :class:`ScenarioError` listing every problem.

    Relative paths in ``[awareness]`` are resolved against ``base_dir`` (default: the current
    directory) and stored absolute.
    """
    problems: list[Problem] = []
    for key, value in table.items():
        if key not in KNOWN_TABLES:
            problems.append(unknown_key("", key, KNOWN_TABLES))
        elif not isinstance(value, Mapping):
            problems.append(Problem(key, f"expected a table [{key}], got {value!r}"))
    sections: dict[str, Any] = {}
    for name, cls in SECTIONS.items():
        raw = table.get(name, {})
        sections[name] = build_section(cls, raw if isinstance(raw, Mapping) else {}, name, problems)
    raw_channel = table.get("channel", {})
    channel = build_channel_config(
        raw_channel if isinstance(raw_channel, Mapping) else {}, "channel", problems
    )
    problems.extend(cross_checks(sections))
    sections["awareness"] = resolve_awareness(
        sections["awareness"], base_dir or Path.cwd(), problems
    )
    if problems:
        raise ScenarioError(source, problems)
    if not sections["scenario"].name:
        sections["scenario"] = ScenarioSection(
            **{**to_table(sections["scenario"]), "name": default_name or "scenario"}
        )
    return Scenario(source=source, channel=channel, **sections)


def cross_checks(sections: Mapping[str, Any]) -> list[Problem]:
    """Rules that involve more than one key."""
    problems: list[Problem] = []
    name = sections["scenario"].name
    if name and not NAME_PATTERN.fullmatch(name):
        problems.append(
            Problem("scenario.name", f"{name!r}: expected letters, digits, '-', '_' or '.' only")
        )
    mobility: MobilitySection = sections["mobility"]
    profile = mobility.follower.speed_profile
    times = [t for t, _ in profile] if all(p is not None and len(p) == 2 for p in profile) else []
    if profile and len(times) != len(profile):
        problems.append(
            Problem("mobility.follower.speed_profile", "expected pairs [time_s, speed_mps]")
        )
    elif any(b <= a for a, b in itertools.pairwise(times)):
        problems.append(Problem("mobility.follower.speed_profile", "times must increase strictly"))
    elif any(v < 0 for _, v in profile):
        problems.append(Problem("mobility.follower.speed_profile", "speeds must be ≥ 0 m/s"))
    track = mobility.track
    if 2 * track.corner_radius_m >= min(track.length_m, track.width_m):
        problems.append(
            Problem(
                "mobility.track.corner_radius_m",
                f"{track.corner_radius_m} m is too large: expected < min(length_m, width_m) / 2",
            )
        )
    if not problems:
        from cosim.worlds import mobility_problems  # imports agents; only for a valid table

        problems.extend(mobility_problems(mobility))
    radio: RadioSection = sections["radio"]
    traffic: TrafficSection = sections["traffic"]
    if traffic.frame_bytes > 2304 + 34:
        problems.append(Problem("traffic.payload_bytes", "frame exceeds the 802.11 MSDU limit"))
    if radio.cutoff_dbm > radio.ed_threshold_dbm:
        problems.append(
            Problem(
                "radio.cutoff_dbm", "expected ≤ radio.ed_threshold_dbm (it bounds what is sensed)"
            )
        )
    return problems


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


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file, turning a missing file or a syntax error into :class:`ScenarioError`."""
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(source, [Problem("", "file not found")]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, [Problem("", f"cannot read the file: {exc}")]) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, [Problem("", f"not valid TOML: {exc}")]) from None


def load_scenario(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Read, override and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    overrides : iterable of str
        ``"dotted.key=value"`` assignments applied before validation (values parsed as TOML).

    Raises
    ------
    ScenarioError
        The file is missing, not TOML, or any key is unknown, mistyped or out of range.
    """
    path = Path(path)
    table = apply_overrides(read_toml(path), overrides)
    return validate_table(table, str(path), default_name=path.stem, base_dir=path.parent)
