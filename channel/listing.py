"""The channel-model catalogue, as structured data and as text (for ``cosim channels``)."""

from __future__ import annotations

import dataclasses

from channel.registry import STAGES, available, parameters, resolve


def catalogue() -> dict[str, dict[str, dict[str, object]]]:
    """Every registered model: ``{stage: {name: {"summary": str, "parameters": spec}}}``.

    ``spec`` is :func:`channel.registry.parameters` for that model.
    """
    out: dict[str, dict[str, dict[str, object]]] = {}
    for stage in STAGES:
        out[stage] = {}
        for name in available(stage):
            doc = (resolve(stage, name).__doc__ or "").strip()
            out[stage][name] = {
                "summary": doc.splitlines()[0].replace("``", "") if doc else "",
                "parameters": parameters(stage, name),
            }
    return out


def describe() -> str:
    """Human-readable listing of every stage, model and parameter (type, default, meaning)."""
    lines: list[str] = []
    for stage, models in catalogue().items():
        lines.append(f"{stage}:")
        for name, info in models.items():
            lines.append(f"  {name} — {info['summary']}")
            spec = info["parameters"]
            listed = spec if isinstance(spec, dict) else {}
            for key, (kind, default, doc) in listed.items():
                shown = "required" if default is dataclasses.MISSING else f"default {default!r}"
                lines.append(f"      {key} ({kind.__name__}, {shown}): {doc}")
    lines.append("Any stage also accepts a plug-in class as 'package.module:Class'.")
    return "\n".join(lines)
