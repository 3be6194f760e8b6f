"""Gym scenarios: a cosim scenario plus an optional ``[gym]`` table (background traffic).

A gym scenario file is a regular scenario file (every table validated as by ``cosim run``) that
may add ``[gym.background]``: parked vehicles standing in a lot beside the track, beaconing large
frames that load the channel. They are stations of the same medium but not members of the
awareness bank (nobody filters them, they filter nobody). ``cosim run`` refuses the ``[gym]``
table; the gym strips it before validating the rest.

Shipped gym scenarios live in ``scenarios/gym/`` and can be named by their stem
(``scenario="loaded"``); the paper's scenarios in ``scenarios/`` by theirs
(``scenario="emergency_stop"``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from channel.rates import RATES_MBPS
from cosim.config.overrides import apply_overrides
from cosim.config.scenario import Scenario, read_toml, validate_table
from cosim.config.schema import build_section, meta
from cosim.errors import Problem, ScenarioError

SCENARIOS_DIR = Path(__file__).resolve().parents[2] / "scenarios"
GYM_SCENARIOS_DIR = SCENARIOS_DIR / "gym"


@dataclass(frozen=True)
class BackgroundSection:
    """``[gym.background]``: parked vehicles on a grid, each beaconing at the sampling rate.

    The default frame (800 B at 6 Mbps, 1.11 ms on air) is a CAM with a collective-perception
    container, the kind of message that fills an ITS-G5 channel; 6 Mbps is the ITS-G5 control
    channel's default rate.
    """

    count: int = field(default=0, metadata=meta("parked beaconing vehicles", min=0, max=1000))
    columns: int = field(default=10, metadata=meta("vehicles per row of the lot", min=1))
    origin_x_m: float = field(default=48.0, metadata=meta("x of the lot's first vehicle (m)"))
    origin_y_m: float = field(default=0.0, metadata=meta("y of the lot's first vehicle (m)"))
    spacing_m: float = field(default=5.0, metadata=meta("distance along a row (m)", gt=0.0))
    row_spacing_m: float = field(default=8.0, metadata=meta("distance between rows (m)", gt=0.0))
    frame_bytes: int = field(
        default=800, metadata=meta("bytes on air per background frame", min=1, max=2338)
    )
    rate_mbps: float = field(
        default=6.0, metadata=meta("data rate of background frames (Mbps)", choices=RATES_MBPS)
    )

    def positions_m(self) -> NDArray[np.float64]:
        """Where the parked vehicles stand, shape (count, 2) (m)."""
        k = np.arange(self.count)
        x = self.origin_x_m + (k % self.columns) * self.spacing_m
        y = self.origin_y_m + (k // self.columns) * self.row_spacing_m
        return np.column_stack([x, y]).astype(np.float64)


@dataclass(frozen=True)
class GymSection:
    """``[gym]``: what a gym scenario adds to a cosim scenario."""

    background: BackgroundSection = field(default_factory=BackgroundSection)


@dataclass(frozen=True)
class GymScenario:
    """A validated cosim scenario and its gym additions.

    Attributes
    ----------
    scenario : Scenario
        Everything ``cosim run`` would run.
    gym : GymSection
        The background traffic (none by default).
    """

    scenario: Scenario
    gym: GymSection = field(default_factory=GymSection)

    def with_seed(self, seed: int) -> GymScenario:
        """The same scenario with ``scenario.seed = seed``."""
        section = dataclasses.replace(self.scenario.scenario, seed=int(seed))
        return dataclasses.replace(
            self, scenario=dataclasses.replace(self.scenario, scenario=section)
        )


def resolve_path(name: str | Path) -> Path:
    """A file path, or the stem of a shipped scenario (``scenarios/gym/`` first)."""
    path = Path(name)
    if path.suffix == ".toml" or path.parent != Path("."):
        return path
    for folder in (GYM_SCENARIOS_DIR, SCENARIOS_DIR):
        candidate = folder / f"{name}.toml"
        if candidate.is_file():
            return candidate
    return path


def shipped_names() -> list[str]:
    """Stems of the shipped scenarios the gym can name."""
    stems = {p.stem for p in GYM_SCENARIOS_DIR.glob("*.toml")}
    stems |= {p.stem for p in SCENARIOS_DIR.glob("*.toml") if "sweep" not in p.read_text()}
    return sorted(stems)


def load_gym_scenario(
    scenario: str | Path | Scenario | GymScenario, overrides: Iterable[str] = ()
) -> GymScenario:
    """Read a gym scenario (file, shipped stem or objects) and apply ``--set``-style overrides.

    Raises
    ------
    ScenarioError
        Every problem of the file and the overrides, with dotted keys (``gym.background.count``).
    """
    overrides = list(overrides)
    if isinstance(scenario, GymScenario):
        if overrides:
            raise ScenarioError("<overrides>", [Problem("", "overrides need a scenario file")])
        return scenario
    if isinstance(scenario, Scenario):
        if overrides:
            raise ScenarioError("<overrides>", [Problem("", "overrides need a scenario file")])
        return GymScenario(scenario)
    path = resolve_path(scenario)
    if not path.is_file():
        known = ", ".join(shipped_names())
        raise ScenarioError(str(path), [Problem("", f"file not found (shipped: {known})")])
    table = apply_overrides(read_toml(path), overrides)
    raw_gym = table.pop("gym", {})
    problems: list[Problem] = []
    gym = _gym_section(raw_gym, problems)
    try:
        cosim_scenario = validate_table(
            table, str(path), default_name=path.stem, base_dir=path.parent
        )
    except ScenarioError as exc:
        raise ScenarioError(str(path), [*exc.problems, *problems]) from None
    if problems:
        raise ScenarioError(str(path), problems)
    return GymScenario(cosim_scenario, gym)


def _gym_section(raw: Any, problems: list[Problem]) -> GymSection:
    if not isinstance(raw, Mapping):
        problems.append(Problem("gym", f"expected a table [gym], got {raw!r}"))
        return GymSection()
    return build_section(GymSection, raw, "gym", problems)
