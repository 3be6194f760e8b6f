"""The ``[channel]`` table: a model name per stage and their parameters, checked by the registry.

Stages in order: ``path_loss`` → ``shadowing`` → ``fading`` → ``reception`` →
``post_reception`` (e.g. Gilbert–Elliott bursts). Parameters sit flat
in ``[channel]`` next to the model names (``k_factor = 3`` beside ``fading = "rician"``), so
``--set channel.k_factor=0`` works; each one is routed to the stage whose chosen model declares
it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from channel import registry
from channel.errors import ChannelParameterError, UnknownModelError
from cosim.config.schema import did_you_mean, join
from cosim.errors import Problem

STAGES = ("path_loss", "shadowing", "fading", "reception", "post_reception")
DEFAULT_MODELS = {
    "path_loss": "friis",
    "shadowing": "none",
    "fading": "rician",
    "reception": "threshold",
    "post_reception": "none",
}


@dataclass(frozen=True)
class ChannelConfig:
    """Chosen model per stage and the parameters given for it (defaults are the model's)."""

    path_loss: str = DEFAULT_MODELS["path_loss"]
    fading: str = DEFAULT_MODELS["fading"]
    reception: str = DEFAULT_MODELS["reception"]
    params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    shadowing: str = DEFAULT_MODELS["shadowing"]
    post_reception: str = DEFAULT_MODELS["post_reception"]

    def build(self, stage: str) -> Any:
        """Build the model object of one stage."""
        return registry.build(stage, getattr(self, stage), self.params.get(stage, {}))

    def models(self) -> tuple[Any, Any, Any]:
        """Build the (path loss, fading, reception) model objects (see :meth:`build`)."""
        return self.build("path_loss"), self.build("fading"), self.build("reception")

    def to_table(self) -> dict[str, Any]:
        """Flat ``[channel]`` table with every parameter of the chosen models resolved."""
        out: dict[str, Any] = {stage: getattr(self, stage) for stage in STAGES}
        for stage in STAGES:
            declared = registry.parameters(stage, getattr(self, stage))
            given = self.params.get(stage, {})
            for name, (_tp, default, _doc) in declared.items():
                out[name] = given.get(name, default)
        return out


def build_channel_config(
    table: Mapping[str, Any], path: str, problems: list[Problem]
) -> ChannelConfig:
    """Validate the ``[channel]`` table, appending every problem with its dotted key."""
    names: dict[str, str] = {}
    declared: dict[str, dict[str, tuple[type, Any, str]]] = {}
    for stage in STAGES:
        name = table.get(stage, DEFAULT_MODELS[stage])
        if not isinstance(name, str):
            problems.append(
                Problem(join(path, stage), f"expected a model name (string), got {name!r}")
            )
            continue
        try:
            declared[stage] = registry.parameters(stage, name)
            names[stage] = name
        except UnknownModelError as exc:
            problems.extend(Problem(join(path, stage), msg) for _key, msg in exc.problems)
    routed: dict[str, dict[str, Any]] = {stage: {} for stage in STAGES}
    for key, value in table.items():
        if key in STAGES:
            continue
        owners = [stage for stage, params in declared.items() if key in params]
        if len(owners) == 1:
            routed[owners[0]][key] = value
        elif len(owners) > 1:
            problems.append(
                Problem(join(path, key), f"declared by more than one chosen model ({owners})")
            )
        elif len(declared) == len(STAGES):
            problems.append(
                Problem(join(path, key), unknown_parameter_message(key, names, declared))
            )
    for stage, name in names.items():
        try:
            registry.build(stage, name, routed[stage])
        except ChannelParameterError as exc:
            problems.extend(Problem(join(path, key), msg) for key, msg in exc.problems)
    return ChannelConfig(
        path_loss=names.get("path_loss", DEFAULT_MODELS["path_loss"]),
        fading=names.get("fading", DEFAULT_MODELS["fading"]),
        reception=names.get("reception", DEFAULT_MODELS["reception"]),
        params=routed,
        shadowing=names.get("shadowing", DEFAULT_MODELS["shadowing"]),
        post_reception=names.get("post_reception", DEFAULT_MODELS["post_reception"]),
    )


def unknown_parameter_message(
    key: str, names: Mapping[str, str], declared: Mapping[str, Mapping[str, Any]]
) -> str:
    """Explain a key no chosen model declares, naming the models that would take it."""
    valid = [p for params in declared.values() for p in params]
    elsewhere = [
        f"{stage} '{other}'"
        for stage in STAGES
        for other in registry.available(stage)
        if other != names.get(stage) and key in registry.parameters(stage, other)
    ]
    chosen = ", ".join(f"{stage} = '{names[stage]}'" for stage in STAGES)
    hint = (
        f"; it is a parameter of {', '.join(elsewhere)}" if elsewhere else did_you_mean(key, valid)
    )
    listed = ", ".join([*STAGES, *valid])
    return f"not a parameter of the chosen models ({chosen}){hint}; valid keys here: {listed}"
