"""Sweep files: the TOML schema and its validation into a frozen :class:`SweepSpec`.

A sweep file names a base scenario, overrides applied to every run (``[fixed]``), a grid of
overrides whose Cartesian product makes the configurations (``[grid]``), references (extra
configurations such as the no-loss run, ``[references.<name>]``) and the seeds::

    [sweep]
    base = "emergency_stop.toml"      # relative to the sweep file
    seeds = 5                         # seeds 1..5, or a list [1, 7, 9]

    [fixed]
    radio.tx_power_dbm = 4.0

    [grid]
    channel.k_factor = [0, 1.8, 2.6, 3]
    radio.data_rate_mbps = [18, 27]

    [references.no_loss]
    radio.ideal = true

Keys inside ``[fixed]``, ``[grid]`` and a reference are dotted scenario keys; nested TOML tables
and quoted dotted keys are the same thing. Problems are collected and raised together as one
:class:`cosim.errors.ScenarioError`; whether a key exists in a scenario is checked later, when
every expanded scenario is validated (:mod:`cosim.sweep.expand`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.config.overrides import apply_overrides
from cosim.config.scenario import read_toml
from cosim.config.schema import unknown_key
from cosim.errors import Problem, ScenarioError

TOP_TABLES = ("sweep", "fixed", "grid", "references", "aggregate")
SWEEP_KEYS = ("name", "description", "base", "seeds")
AGGREGATE_KEYS = ("observer", "observed")
SEED_KEY = "scenario.seed"
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]+$")
MAX_SEEDS = 10_000


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file.

    Attributes
    ----------
    source : str
        The sweep file.
    name : str
        Sweep name (default: the file's stem).
    description : str
    base : Path
        Absolute path of the base scenario file.
    fixed : tuple of (str, Any)
        Dotted key and value applied to every run, in file order.
    grid : tuple of (str, tuple)
        Each grid axis: dotted key and its values, in file order.
    references : tuple of (str, tuple of (str, Any))
        Each reference configuration: its name and its overrides.
    seeds : tuple of int
        The seeds every configuration is run with.
    observer, observed : str
        The (observer, observed) pair whose detection quality and link are aggregated.
    """

    source: str
    name: str
    description: str
    base: Path
    fixed: tuple[tuple[str, Any], ...]
    grid: tuple[tuple[str, tuple[Any, ...]], ...]
    references: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]
    seeds: tuple[int, ...]
    observer: str = "follower"
    observed: str = "leader"

    @property
    def axes(self) -> tuple[str, ...]:
        """Dotted keys of the grid axes."""
        return tuple(key for key, _ in self.grid)


def flatten(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """Nested tables → ``[(dotted key, leaf value), ...]`` in file order."""
    out: list[tuple[str, Any]] = []
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.extend(flatten(value, dotted))
        else:
            out.append((dotted, value))
    return out


def check_overrides(
    pairs: list[tuple[str, Any]], where: str, problems: list[Problem]
) -> list[tuple[str, Any]]:
    """Refuse the seed key (seeds come from ``sweep.seeds``) and keep the other pairs."""
    kept = []
    for key, value in pairs:
        if key == SEED_KEY:
            problems.append(
                Problem(f"{where}.{key}", "the seed is set by sweep.seeds, not as an override")
            )
        else:
            kept.append((key, value))
    return kept


def parse_seeds(value: Any, problems: list[Problem]) -> tuple[int, ...]:
    """``n`` → ``1..n``; a list → its distinct non-negative integers in order."""
    key = "sweep.seeds"
    if isinstance(value, bool):
        problems.append(Problem(key, f"expected an integer ≥ 1 or a list of seeds, got {value!r}"))
        return ()
    if isinstance(value, int):
        if not 1 <= value <= MAX_SEEDS:
            problems.append(
                Problem(key, f"{value} is out of range: expected 1 ≤ seeds ≤ {MAX_SEEDS}")
            )
            return ()
        return tuple(range(1, value + 1))
    if isinstance(value, list):
        if not value:
            problems.append(Problem(key, "empty list: expected at least one seed"))
            return ()
        bad = [v for v in value if isinstance(v, bool) or not isinstance(v, int) or v < 0]
        if bad:
            problems.append(Problem(key, f"expected integers ≥ 0, got {bad!r}"))
            return ()
        if len(set(value)) != len(value):
            problems.append(Problem(key, f"seeds repeat: {value!r}"))
            return ()
        return tuple(value)
    problems.append(Problem(key, f"expected an integer ≥ 1 or a list of seeds, got {value!r}"))
    return ()


def parse_grid(raw: Any, problems: list[Problem]) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    """Every axis must be a non-empty list of distinct values."""
    if not isinstance(raw, Mapping):
        problems.append(Problem("grid", f"expected a table [grid], got {raw!r}"))
        return ()
    axes = []
    for key, values in check_overrides(flatten(raw), "grid", problems):
        path = f"grid.{key}"
        if not isinstance(values, list):
            problems.append(Problem(path, f"expected a list of values, got {values!r}"))
        elif not values:
            problems.append(Problem(path, "empty axis: expected at least one value"))
        elif len({repr(v) for v in values}) != len(values):
            problems.append(Problem(path, f"values repeat: {values!r}"))
        else:
            axes.append((key, tuple(values)))
    return tuple(axes)


def parse_references(
    raw: Any, problems: list[Problem]
) -> tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]:
    """``[references.<name>]`` tables of overrides (names usable in directory names)."""
    if not isinstance(raw, Mapping):
        problems.append(Problem("references", f"expected tables [references.<name>], got {raw!r}"))
        return ()
    out = []
    for name, table in raw.items():
        path = f"references.{name}"
        if not NAME_PATTERN.match(name):
            problems.append(Problem(path, "expected a name of letters, digits, '_' or '-'"))
        elif not isinstance(table, Mapping) or not table:
            problems.append(Problem(path, "expected a non-empty table of overrides"))
        else:
            out.append((name, tuple(check_overrides(flatten(table), path, problems))))
    return tuple(out)


def validate_sweep_table(table: Mapping[str, Any], path: Path) -> SweepSpec:
    """Validate a sweep file's tables; raise :class:`ScenarioError` listing every problem."""
    source = str(path)
    problems: list[Problem] = []
    for key in table:
        if key not in TOP_TABLES:
            problems.append(unknown_key("", key, TOP_TABLES))
    head = table.get("sweep", {})
    if not isinstance(head, Mapping):
        problems.append(Problem("sweep", f"expected a table [sweep], got {head!r}"))
        head = {}
    for key in head:
        if key not in SWEEP_KEYS:
            problems.append(unknown_key("sweep", key, SWEEP_KEYS))
    name = head.get("name", path.stem)
    description = head.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            problems.append(Problem(f"sweep.{key}", f"expected a string, got {value!r}"))
    base_text = head.get("base")
    base = Path()
    if not isinstance(base_text, str) or not base_text:
        problems.append(Problem("sweep.base", "missing: name the base scenario file"))
    else:
        base = (path.parent / base_text).resolve()
        if not base.is_file():
            problems.append(Problem("sweep.base", f"file not found: {base}"))
    seeds = parse_seeds(head.get("seeds", 1), problems)
    raw_fixed = table.get("fixed", {})
    fixed: list[tuple[str, Any]] = []
    if isinstance(raw_fixed, Mapping):
        fixed = check_overrides(flatten(raw_fixed), "fixed", problems)
    else:
        problems.append(Problem("fixed", f"expected a table [fixed], got {raw_fixed!r}"))
    raw_grid = table.get("grid", {})
    grid = parse_grid(raw_grid, problems)
    if isinstance(raw_grid, Mapping) and not raw_grid:
        problems.append(Problem("grid", "empty grid: expected at least one axis of values"))
    references = parse_references(table.get("references", {}), problems)
    aggregate = table.get("aggregate", {})
    pair = {"observer": "follower", "observed": "leader"}
    if isinstance(aggregate, Mapping):
        for key, value in aggregate.items():
            if key not in AGGREGATE_KEYS:
                problems.append(unknown_key("aggregate", key, AGGREGATE_KEYS))
            elif not isinstance(value, str):
                problems.append(
                    Problem(f"aggregate.{key}", f"expected a vehicle name, got {value!r}")
                )
            else:
                pair[key] = value
    else:
        problems.append(Problem("aggregate", f"expected a table [aggregate], got {aggregate!r}"))
    if problems:
        raise ScenarioError(source, problems)
    return SweepSpec(
        source=source,
        name=str(name),
        description=str(description),
        base=base,
        fixed=tuple(fixed),
        grid=grid,
        references=references,
        seeds=seeds,
        observer=pair["observer"],
        observed=pair["observed"],
    )


def load_sweep(path: str | Path, overrides: Iterable[str] = ()) -> SweepSpec:
    """Read and validate a sweep file (not yet the scenarios it expands to).

    ``overrides`` are ``"dotted.key=value"`` assignments to the sweep file's own keys, applied
    before validation (``sweep.seeds=1``, ``fixed.scenario.duration_s=10``).

    Raises
    ------
    ScenarioError
        The file is missing, not TOML, or has unknown keys, an empty grid axis or bad seeds.
    """
    path = Path(path)
    return validate_sweep_table(apply_overrides(read_toml(path, allow_empty=True), overrides), path)
