"""Helpers for declaring a model's parameters as fields of a frozen dataclass.

Every built-in model is a frozen dataclass whose ``init`` fields are its parameters: a default,
a unit in the name and a one-line description in the field metadata (``doc``). Its
``validate()`` returns every problem as ``(key, message)`` pairs and ``__post_init__`` raises
:class:`~channel.errors.ChannelParameterError` with all of them, so a model can never exist
with out-of-range parameters.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import field
from typing import Any

from channel.errors import ChannelParameterError

Problems = list[tuple[str, str]]


def param(default: Any, doc: str) -> Any:
    """A dataclass field holding a model parameter with its one-line description (unit included)."""
    return field(default=default, metadata={"doc": doc})


def derived() -> Any:
    """A dataclass field computed in ``__post_init__``: not a parameter, not compared or shown."""
    return field(init=False, repr=False, compare=False)


def raise_if_any(problems: Iterable[tuple[str, str]]) -> None:
    """Raise :class:`ChannelParameterError` listing ``problems`` if there is at least one."""
    found = list(problems)
    if found:
        raise ChannelParameterError(found)


def require_positive(problems: Problems, key: str, value: float) -> None:
    """Append a problem unless ``value`` is finite and > 0."""
    if not (value > 0.0 and value < float("inf")):
        problems.append((key, f"must be a finite number > 0, got {value!r}"))


def require_finite(problems: Problems, key: str, value: float) -> None:
    """Append a problem unless ``value`` is a finite number."""
    if not (-float("inf") < value < float("inf")):
        problems.append((key, f"must be a finite number, got {value!r}"))
