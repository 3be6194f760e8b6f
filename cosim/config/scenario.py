"""Scenario files: the TOML schema, validation with dotted paths, and the frozen :class:`Scenario`.

``load_scenario(path, overrides)`` reads a file, applies ``--set`` overrides, validates every
table (collecting all problems) and returns a :class:`Scenario` with defaults resolved. Any
problem raises :class:`cosim.errors.ScenarioError` naming the file and the dotted key.
"""

from __future__ import annotations

import itertools
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim.config.awareness_section import AwarenessSection, resolve_awareness
from cosim.config.channel_section import ChannelConfig, build_channel_config
from cosim.config.mobility_section import MobilitySection, resolve_mobility
from cosim.config.outputs_section import OutputsSection
from cosim.config.overrides import OVERRIDES_SOURCE, apply_overrides, attribute, set_keys
from cosim.config.radio import RadioSection, TrafficSection
from cosim.config.schema import build_section, meta, to_table, unknown_key
from cosim.config.sensing import SensingSection
from cosim.errors import Problem, ScenarioError

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
"""A run name is also a directory name: no separators, no leading dot."""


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


SECTIONS: dict[str, type] = {
    "scenario": ScenarioSection,
    "radio": RadioSection,
    "traffic": TrafficSection,
    "sensing": SensingSection,
    "mobility": MobilitySection,
    "awareness": AwarenessSection,
    "outputs": OutputsSection,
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
    outputs: OutputsSection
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
    sections["mobility"] = resolve_mobility(sections["mobility"], base_dir or Path.cwd(), problems)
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
        from cosim.config.mobility_checks import mobility_problems  # imports agents

        problems.extend(mobility_problems(mobility))
    radio: RadioSection = sections["radio"]
    traffic: TrafficSection = sections["traffic"]
    if traffic.frame_bytes < 1:
        problems.append(
            Problem(
                "traffic.payload_bytes",
                "a frame of 0 bytes (payload_bytes + header_bytes = 0): expected ≥ 1 byte",
            )
        )
    if traffic.frame_bytes > 2304 + 34:
        problems.append(Problem("traffic.payload_bytes", "frame exceeds the 802.11 MSDU limit"))
    if radio.cutoff_dbm > radio.ed_threshold_dbm:
        problems.append(
            Problem(
                "radio.cutoff_dbm", "expected ≤ radio.ed_threshold_dbm (it bounds what is sensed)"
            )
        )
    if radio.cutoff_dbm > radio.cca_threshold_dbm:
        problems.append(
            Problem(
                "radio.cutoff_dbm",
                "expected ≤ radio.cca_threshold_dbm (frames below the cut-off are never detected)",
            )
        )
    if traffic.jitter_s >= 1.0 / traffic.sample_rate_hz:
        problems.append(
            Problem("traffic.jitter_s", "expected < 1 / traffic.sample_rate_hz (one beacon period)")
        )
    return problems


EMPTY_FILE_HINT = (
    "the file is empty, and an empty scenario would silently run every default; a minimal "
    "scenario is the two lines '[scenario]' and 'duration_s = 20' (every other key has a "
    "default, see docs/scenarios.md)"
)

BOM = "\ufeff"
"""A UTF-8 byte-order mark, written by some Windows editors; TOML forbids it, cosim skips it."""


def read_toml(path: Path, *, allow_empty: bool = False) -> dict[str, Any]:
    """Read a TOML file, turning a missing, empty or malformed file into :class:`ScenarioError`.

    A leading UTF-8 byte-order mark is skipped. A file with no keys at all is refused unless
    ``allow_empty``: it is far more likely a mistake than a wish for every default.
    """
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(source, [Problem("", "file not found")]) from None
    except IsADirectoryError:
        raise ScenarioError(source, [Problem("", "is a directory, expected a TOML file")]) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            source, [Problem("", f"not UTF-8 text (byte {exc.start}): save it as UTF-8")]
        ) from None
    except OSError as exc:
        problem = Problem("", f"cannot read the file ({exc.strerror})")
        raise ScenarioError(source, [problem]) from None
    try:
        table = tomllib.loads(text.removeprefix(BOM))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, [Problem("", f"not valid TOML: {exc}")]) from None
    if not table and not allow_empty:
        raise ScenarioError(source, [Problem("", EMPTY_FILE_HINT)])
    return table


def load_scenario(
    path: str | Path, overrides: Iterable[str] = (), *, seed: int | None = None
) -> Scenario:
    """Read, override and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    overrides : iterable of str
        ``"dotted.key=value"`` assignments applied before validation (values parsed as TOML).
    seed : int or None
        ``scenario.seed``, applied after ``overrides`` (the CLI's ``--seed``).

    Raises
    ------
    ScenarioError
        The file is missing, empty, not TOML, or any key is unknown, mistyped or out of range;
        a problem with a value given in ``overrides`` or ``seed`` says so (its ``origin`` is
        ``"--set"`` or ``"--seed"``).
    """
    path = Path(path)
    assignments = list(overrides)
    origins = dict.fromkeys(set_keys(assignments), OVERRIDES_SOURCE)
    if seed is not None:
        assignments.append(f"scenario.seed={seed}")
        origins["scenario.seed"] = "--seed"
    table = apply_overrides(read_toml(path), assignments)
    try:
        return validate_table(table, str(path), default_name=path.stem, base_dir=path.parent)
    except ScenarioError as exc:
        raise attribute(exc, origins) from None
