"""Models by name: the built-ins, user registrations and ``"package.module:Class"`` plug-ins.

A model class declares its parameters as the ``init`` fields of a dataclass (frozen
recommended) — each with a default, a unit in its name and a ``doc`` string in the field
metadata — or, alternatively, as a nested frozen dataclass ``Params`` that its constructor
takes as its only argument. A ``validate()`` method returning ``(key, message)`` problems is
optional; :func:`build` reports its problems together with unknown names and wrong types.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import numbers
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from channel.correlated_fading import CorrelatedRayleighFading, CorrelatedRicianFading
from channel.errors import ChannelParameterError, UnknownModelError
from channel.fading import NakagamiFading, NoFading, RayleighFading, RicianFading
from channel.gilbert_elliott import GilbertElliott, NoPostReception, PostReceptionModel
from channel.path_loss import FriisPathLoss, LogDistancePathLoss, TwoRayGroundPathLoss
from channel.protocols import FadingModel, PathLossModel, ReceptionModel, ReceptionModelV1
from channel.reception import SinrReception, ThresholdReception, as_reception_model
from channel.shadowing import LogNormalShadowing, NoShadowing
from channel.stages import LinkFadingModel, ShadowingModel
from channel.winner import WinnerB1LosPathLoss

STAGES: tuple[str, ...] = ("path_loss", "shadowing", "fading", "reception", "post_reception")

_PROTOCOLS: dict[str, tuple[tuple[type, tuple[str, ...]], ...]] = {
    "path_loss": ((PathLossModel, ("gain_db",)),),
    "shadowing": ((ShadowingModel, ("link_shadow_db",)),),
    "fading": ((FadingModel, ("power_gain",)), (LinkFadingModel, ("link_power_gain",))),
    "reception": (
        (ReceptionModel, ("rate_sensitivity_dbm", "decide")),
        (ReceptionModelV1, ("sync_threshold_dbm", "decide")),
    ),
    "post_reception": ((PostReceptionModel, ("link_losses",)),),
}
"""Stage → the Protocol versions it accepts, each with its methods (v1 first)."""

_REGISTRY: dict[str, dict[str, type]] = {
    "path_loss": {
        "friis": FriisPathLoss,
        "log_distance": LogDistancePathLoss,
        "two_ray": TwoRayGroundPathLoss,
        "winner_b1": WinnerB1LosPathLoss,
    },
    "shadowing": {"none": NoShadowing, "log_normal": LogNormalShadowing},
    "fading": {
        "none": NoFading,
        "rayleigh": RayleighFading,
        "rician": RicianFading,
        "nakagami": NakagamiFading,
        "correlated_rayleigh": CorrelatedRayleighFading,
        "correlated_rician": CorrelatedRicianFading,
    },
    "reception": {"threshold": ThresholdReception, "sinr": SinrReception},
    "post_reception": {"none": NoPostReception, "gilbert_elliott": GilbertElliott},
}

ParameterSpec = dict[str, tuple[type, object, str]]
"""Parameter name → (type, default, one-line description with unit).

``default`` is :data:`dataclasses.MISSING` for a required parameter; an optional parameter
(``float | None``) is listed with its base type and default ``None``.
"""

T = TypeVar("T", bound=type)


def _check_stage(stage: str) -> None:
    if stage not in _REGISTRY:
        raise ChannelParameterError(
            [("stage", f"{stage!r} is not a channel stage; expected one of {', '.join(STAGES)}")]
        )


def _did_you_mean(word: str, candidates: list[str]) -> str:
    close = difflib.get_close_matches(word, candidates, n=1)
    return f"did you mean {close[0]!r}? " if close else ""


def _missing_methods(stage: str, cls: type) -> list[str]:
    """Methods ``cls`` lacks for the closest Protocol version of ``stage`` (empty if one fits)."""
    missing = [
        [m for m in methods if not callable(getattr(cls, m, None))]
        for _, methods in _PROTOCOLS[stage]
    ]
    return min(missing, key=len)


def _protocol_names(stage: str) -> str:
    return " or ".join(p.__name__ for p, _ in _PROTOCOLS[stage])


def register_model(stage: str, name: str, cls: type) -> None:
    """Register ``cls`` under ``name`` for ``stage`` (replacing any earlier registration).

    Raises
    ------
    UnknownModelError
        If ``cls`` lacks a method of the stage's Protocol.
    """
    _check_stage(stage)
    missing = _missing_methods(stage, cls)
    if missing:
        protocol = _protocol_names(stage)
        raise UnknownModelError(
            [
                (
                    stage,
                    f"{cls.__qualname__} does not satisfy {protocol}: missing {', '.join(missing)}",
                )
            ]
        )
    _REGISTRY[stage][name] = cls


def register(stage: str, name: str) -> Callable[[T], T]:
    """Class decorator: ``@register("fading", "weibull")`` registers the class under that name."""

    def decorate(cls: T) -> T:
        register_model(stage, name, cls)
        return cls

    return decorate


def available(stage: str) -> list[str]:
    """Registered model names of ``stage`` (one of :data:`STAGES`)."""
    _check_stage(stage)
    return sorted(_REGISTRY[stage])


def _import_class(stage: str, spec: str) -> type:
    module_name, _, class_name = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # any import failure of user code is a configuration problem
        raise UnknownModelError(
            [
                (
                    stage,
                    f"cannot import {module_name!r} of {spec!r}: {type(exc).__name__}: {exc}",
                )
            ]
        ) from exc
    obj: Any = module
    for part in class_name.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise UnknownModelError(
                [(stage, f"module {module_name!r} has no attribute {class_name!r}")]
            )
    if not isinstance(obj, type):
        raise UnknownModelError([(stage, f"{spec!r} is not a class")])
    missing = _missing_methods(stage, obj)
    if missing:
        protocol = _protocol_names(stage)
        raise UnknownModelError(
            [
                (
                    stage,
                    f"{spec!r} does not satisfy {protocol}: missing method(s) {', '.join(missing)}",
                )
            ]
        )
    return obj


def resolve(stage: str, name: str) -> type:
    """The model class for a registered ``name`` or a ``"package.module:Class"`` string.

    Raises
    ------
    UnknownModelError
        Unknown name (with the registered names and a "did you mean"), a module that does not
        import, a missing class, or a class that does not satisfy the stage's Protocol.
    """
    _check_stage(stage)
    found = _REGISTRY[stage].get(name)
    if found is not None:
        return found
    if ":" in name:
        return _import_class(stage, name)
    names = available(stage)
    raise UnknownModelError(
        [
            (
                stage,
                f"unknown model {name!r}; {_did_you_mean(name, names)}"
                f"registered: {', '.join(names)}; or give a 'package.module:Class' plug-in",
            )
        ]
    )


def _params_dataclass(cls: type) -> tuple[type | None, bool]:
    """The dataclass holding ``cls``'s parameters and whether it is a nested ``Params``."""
    if dataclasses.is_dataclass(cls):
        return cls, False
    nested = getattr(cls, "Params", None)
    if isinstance(nested, type) and dataclasses.is_dataclass(nested):
        return nested, True
    return None, False


def _base_type(hint: Any) -> tuple[Any, bool]:
    """``(type, optional)`` for a field annotation: ``float | None`` → ``(float, True)``."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        optional = len(args) < len(typing.get_args(hint))
        return (args[0] if len(args) == 1 else object), optional
    return hint, False


def _fields(holder: type) -> list[tuple[dataclasses.Field[Any], Any, bool]]:
    hints = typing.get_type_hints(holder)
    out = []
    for f in dataclasses.fields(holder):
        if f.init:
            base, optional = _base_type(hints.get(f.name, object))
            out.append((f, base, optional))
    return out


def _default(f: dataclasses.Field[Any]) -> object:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def parameters(stage: str, name: str) -> ParameterSpec:
    """Parameters of a model: name → (type, default, one-line description with unit)."""
    holder, _ = _params_dataclass(resolve(stage, name))
    if holder is None:
        return {}
    return {
        f.name: (
            base if isinstance(base, type) else object,
            _default(f),
            str(f.metadata.get("doc", "")),
        )
        for f, base, _ in _fields(holder)
    }


def _coerce(value: object, base: Any, optional: bool) -> tuple[object, str | None]:
    """``(value, None)`` converted to ``base``, or ``(None, problem)``."""
    if value is None:
        return (None, None) if optional else (None, f"must be a {_type_name(base)}, got None")
    if base is float:
        if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
            return float(value), None
    elif base is int:
        if isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_):
            return int(value), None
    elif not isinstance(base, type) or base is object or isinstance(value, base):
        return value, None
    got = type(value).__name__
    return (
        None,
        f"must be a {_type_name(base)}{' or None' if optional else ''}, got {got} {value!r}",
    )


def _type_name(base: Any) -> str:
    return {float: "number", int: "integer", bool: "boolean", str: "string"}.get(
        base, getattr(base, "__name__", str(base))
    )


def build(stage: str, name: str, params: Mapping[str, object] | None = None) -> Any:
    """Construct the model ``name`` of ``stage`` with ``params``, checking everything.

    Parameters
    ----------
    stage : str
        One of :data:`STAGES`.
    name : str
        A registered name (:func:`available`) or ``"package.module:Class"``.
    params : mapping, optional
        Parameter values by name; missing ones take their defaults.

    Returns
    -------
    object
        An instance satisfying the stage's Protocol.

    Raises
    ------
    UnknownModelError
        See :func:`resolve`.
    ChannelParameterError
        Listing every problem at once: unknown parameters (with the valid names and a
        "did you mean"), wrong types, missing required values and out-of-range values.
    """
    cls = resolve(stage, name)
    given = dict(params or {})
    holder, nested = _params_dataclass(cls)
    spec = _fields(holder) if holder is not None else []
    valid = [f.name for f, _, _ in spec]
    problems: list[tuple[str, str]] = []
    for key in given:
        if key not in valid:
            listing = ", ".join(valid) if valid else "none"
            problems.append(
                (key, f"unknown parameter of {stage} model {name!r}; "
                      f"{_did_you_mean(key, valid)}valid parameters: {listing}")
            )  # fmt: skip
    values: dict[str, object] = {}
    missing_required = False
    for f, base, optional in spec:
        if f.name not in given:
            if _default(f) is dataclasses.MISSING:
                missing_required = True
                problems.append((f.name, f"required ({f.metadata.get('doc', _type_name(base))})"))
            continue
        value, problem = _coerce(given[f.name], base, optional)
        if problem is None:
            values[f.name] = value
        else:
            problems.append((f.name, problem))
    if missing_required:
        raise ChannelParameterError(problems)
    model = _construct(cls, holder, nested, values, problems)
    validate = getattr(model, "validate", None)
    if model is not None and callable(validate):
        problems.extend(p for p in validate() if p not in problems)
    if problems:
        raise ChannelParameterError(problems)
    if stage == "reception":
        return as_reception_model(model)  # version-1 plug-ins through their adapter
    if not any(isinstance(model, protocol) for protocol, _ in _PROTOCOLS[stage]):
        raise UnknownModelError([(stage, f"{name!r} does not satisfy {_protocol_names(stage)}")])
    return model


def _construct(
    cls: type,
    holder: type | None,
    nested: bool,
    values: dict[str, object],
    problems: list[tuple[str, str]],
) -> Any:
    """Instantiate, turning the model's own range checks into problems (``None`` on failure)."""
    try:
        if holder is None:
            return cls()
        if nested:
            return cls(holder(**values))
        return cls(**values)
    except ChannelParameterError as exc:
        problems.extend(exc.problems)
    except (TypeError, ValueError) as exc:
        problems.append((cls.__name__, f"rejected its parameters: {exc}"))
    return None
