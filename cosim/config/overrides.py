"""``--set key=value`` overrides applied to a scenario's raw tables before validation."""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import replace
from typing import Any

from cosim.errors import Problem, ScenarioError

OVERRIDES_SOURCE = "--set"
"""Where a value given with ``--set`` came from, in error messages."""


def parse_value(text: str) -> Any:
    """Read ``text`` as a TOML value (``3``, ``1.8``, ``true``, ``"x"``, ``[1, 2]``).

    Bare words that are not TOML values (``rician``) are taken as strings, so users need not
    quote model names on a command line.
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_assignment(assignment: str) -> tuple[str, Any]:
    """Split ``"a.b=value"`` into the dotted key and its parsed value."""
    key, sep, value = assignment.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ScenarioError(
            OVERRIDES_SOURCE,
            [Problem(assignment, "expected KEY=VALUE with a dotted key, e.g. channel.k_factor=0")],
        )
    return key, parse_value(value.strip())


def apply_overrides(table: Mapping[str, Any], assignments: Iterable[str]) -> dict[str, Any]:
    """Return a deep copy of ``table`` with every ``key=value`` assignment applied.

    Intermediate tables are created as needed; validation afterwards reports unknown keys
    with their dotted path as for keys written in the file.
    """
    out = deep_copy(table)
    problems: list[Problem] = []
    for assignment in assignments:
        key, value = parse_assignment(assignment)
        parts = key.split(".")
        node: dict[str, Any] = out
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                problems.append(Problem(key, f"{where} is a value, not a table"))
                break
            node = child
        else:
            node[parts[-1]] = value
    if problems:
        raise ScenarioError(OVERRIDES_SOURCE, problems)
    return out


def deep_copy(table: Mapping[str, Any]) -> dict[str, Any]:
    """Copy nested dicts (values are immutable TOML scalars or lists, copied shallowly)."""
    return {k: deep_copy(v) if isinstance(v, Mapping) else v for k, v in table.items()}


def set_keys(assignments: Iterable[str]) -> list[str]:
    """The dotted keys ``assignments`` set (each already checked by :func:`apply_overrides`)."""
    return [assignment.partition("=")[0].strip() for assignment in assignments]


def attribute(exc: ScenarioError, origins: Mapping[str, str]) -> ScenarioError:
    """``exc`` with each problem at an overridden key attributed to where its value came from.

    Parameters
    ----------
    exc : ScenarioError
        Problems found validating a file with overrides applied.
    origins : mapping of str to str
        Overridden dotted key → its origin (``"--set"``, ``"--seed"``); a later override of
        the same key wins, as its value does.
    """
    problems = []
    for problem in exc.problems:
        origin = next(
            (
                origins[key]
                for key in reversed(list(origins))
                if problem.key == key or problem.key.startswith((f"{key}.", f"{key}["))
            ),
            "",
        )
        problems.append(replace(problem, origin=origin) if origin else problem)
    return ScenarioError(exc.source, problems)
