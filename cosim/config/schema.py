"""Validate nested TOML tables against frozen dataclasses, collecting every problem.

A section is a frozen dataclass; each field's ``metadata`` may hold ``doc`` (one line, with the
unit), ``min``/``max`` (inclusive bounds, or ``gt``/``lt`` for strict ones) and ``choices``. A
field whose type is itself a section dataclass is a sub-table. Unknown keys are problems with a
"did you mean" from the known keys.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar

from cosim.errors import Problem

T = TypeVar("T")


def did_you_mean(name: str, candidates: Sequence[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest candidate, or ``""``."""
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def unknown_key(path: str, key: str, known: Sequence[str]) -> Problem:
    """A problem for a key that is not part of a table."""
    valid = ", ".join(sorted(known)) or "none"
    return Problem(
        join(path, key), f"unknown key{did_you_mean(key, known)}; valid keys here: {valid}"
    )


def join(path: str, key: str) -> str:
    """Dotted path of ``key`` inside ``path``."""
    return f"{path}.{key}" if path else key


def type_name(tp: Any) -> str:
    """A user-facing name for an annotation."""
    names = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}
    if tp in names:
        return names[tp]
    origin = typing.get_origin(tp)
    if origin in (tuple, list):
        return "a list"
    if origin in (typing.Union, types.UnionType):
        return " or ".join(type_name(a) for a in typing.get_args(tp) if a is not type(None))
    if dataclasses.is_dataclass(tp):
        return "a table"
    return getattr(tp, "__name__", str(tp))


def is_section(tp: Any) -> bool:
    """True for a dataclass annotation (a sub-table)."""
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def coerce(value: Any, tp: Any, path: str, problems: list[Problem]) -> Any:
    """Check ``value`` against the annotation ``tp``; return it converted, or ``None``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            trial: list[Problem] = []
            out = coerce(value, arg, path, trial)
            if not trial:
                return out
        problems.append(Problem(path, f"expected {type_name(tp)}, got {value!r}"))
        return None
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            if math.isfinite(value):
                return float(value)
            problems.append(Problem(path, f"expected a finite number, got {value!r}"))
            return None
    elif tp is str:
        if isinstance(value, str):
            return value
    elif origin in (tuple, list):
        if isinstance(value, list | tuple):
            args = typing.get_args(tp)
            items: list[Any] = []
            for i, item in enumerate(value):
                item_tp = args[0] if args else Any
                if len(args) == 2 and args[1] is Ellipsis:
                    item_tp = args[0]
                elif len(args) > 1:
                    item_tp = args[i] if i < len(args) else Any
                items.append(coerce(item, item_tp, f"{path}[{i}]", problems))
            return tuple(items)
    elif tp is Any:
        return value
    elif is_section(tp):
        if isinstance(value, Mapping):
            return build_section(tp, value, path, problems)
    problems.append(Problem(path, f"expected {type_name(tp)}, got {value!r}"))
    return None


def check_range(value: Any, meta: Mapping[str, Any], path: str, problems: list[Problem]) -> None:
    """Apply ``min``/``max``/``gt``/``lt``/``choices`` from a field's metadata."""
    if value is None:
        return
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        hint = did_you_mean(value, [str(c) for c in choices]) if isinstance(value, str) else ""
        problems.append(Problem(path, f"{value!r} is not one of {listed}{hint}"))
        return
    values = value if isinstance(value, tuple) and meta.get("each") else (value,)
    for v in values:
        if not isinstance(v, int | float) or isinstance(v, bool):
            continue
        if "min" in meta and v < meta["min"]:
            problems.append(Problem(path, f"{v!r} is out of range: expected ≥ {meta['min']}"))
        if "max" in meta and v > meta["max"]:
            problems.append(Problem(path, f"{v!r} is out of range: expected ≤ {meta['max']}"))
        if "gt" in meta and not v > meta["gt"]:
            problems.append(Problem(path, f"{v!r} is out of range: expected > {meta['gt']}"))
        if "lt" in meta and not v < meta["lt"]:
            problems.append(Problem(path, f"{v!r} is out of range: expected < {meta['lt']}"))


def build_section(cls: type[T], table: Mapping[str, Any], path: str, problems: list[Problem]) -> T:
    """Build the frozen dataclass ``cls`` from ``table``, appending every problem found.

    Missing keys take the field's default; a missing key without default is a problem. On
    problems the returned object may hold defaults in place of invalid values: callers raise
    when ``problems`` is non-empty.
    """
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in table:
        if key not in fields:
            problems.append(unknown_key(path, key, list(fields)))
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key_path = join(path, name)
        tp = hints[name]
        if name in table:
            value = coerce(table[name], tp, key_path, problems)
            if value is None and table[name] is not None:
                value = default_of(f)
            else:
                check_range(value, f.metadata, key_path, problems)
            kwargs[name] = value
        elif is_section(tp):
            kwargs[name] = build_section(tp, {}, key_path, problems)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            problems.append(Problem(key_path, f"missing; expected {type_name(tp)}"))
            kwargs[name] = None
    return cls(**kwargs)


def default_of(f: dataclasses.Field[Any]) -> Any:
    """The default value of a dataclass field (``None`` when it has none)."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def to_table(obj: Any) -> Any:
    """Turn a section dataclass back into nested plain data (for writing the resolved scenario)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_table(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [to_table(v) for v in obj]
    if isinstance(obj, Mapping):
        return {k: to_table(v) for k, v in obj.items()}
    return obj


def rules_text(meta: Mapping[str, Any]) -> str:
    """The validation rules of a field as text (``"> 0, ≤ 100"``, ``"one of a, b"``)."""
    if meta.get("choices") is not None:
        return "one of " + ", ".join(
            f"{c:g}" if isinstance(c, float) else str(c) for c in meta["choices"]
        )
    symbols = {"gt": ">", "min": "≥", "lt": "<", "max": "≤"}
    return ", ".join(f"{sym} {meta[key]:g}" for key, sym in symbols.items() if key in meta)


def describe(cls: type, path: str = "") -> list[tuple[str, str, Any, str, str]]:
    """Rows (dotted key, type, default, allowed values, doc) of every key, recursively."""
    rows: list[tuple[str, str, Any, str, str]] = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if is_section(tp):
            rows.extend(describe(tp, join(path, f.name)))
        else:
            rows.append(
                (
                    join(path, f.name),
                    type_name(tp),
                    default_of(f),
                    rules_text(f.metadata),
                    f.metadata.get("doc", ""),
                )
            )
    return rows


def meta(doc: str, **rules: Any) -> dict[str, Any]:
    """Field metadata: a one-line doc (with unit) and validation rules."""
    return {"doc": doc, **rules}
