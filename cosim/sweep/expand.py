"""Expand a sweep into its configurations and runs, validating every scenario up front.

A configuration is one point of the grid (or one reference combined with the grid axes it does
not set); a run is a configuration with one seed. Overrides are applied in the order
``[fixed]``, grid values, reference, seed, so a reference may pin a grid axis.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cosim
from cosim.awareness.models import cache_key
from cosim.config.awareness_section import AwarenessSection
from cosim.config.overrides import apply_overrides
from cosim.config.scenario import Scenario, load_scenario, read_toml, validate_table
from cosim.errors import Problem, ScenarioError
from cosim.outputs.ownership import MARKER
from cosim.sweep.spec import SEED_KEY, SweepSpec

UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")


@dataclass(frozen=True)
class Configuration:
    """One configuration of the sweep (all its seeds share it).

    Attributes
    ----------
    label : str
        Directory-safe name, e.g. ``"k_factor-3__data_rate_mbps-18"`` or
        ``"no_loss__data_rate_mbps-18"``.
    reference : str
        The reference's name, or ``""`` for a grid point.
    axis_values : tuple of (str, Any)
        The value every grid axis has in this configuration (a reference's own value where it
        pins an axis), in grid order.
    overrides : tuple of str
        ``"dotted.key=value"`` assignments (``--set`` syntax) without the seed.
    """

    label: str
    reference: str
    axis_values: tuple[tuple[str, Any], ...]
    overrides: tuple[str, ...]

    def value(self, key: str) -> Any:
        """The value of grid axis ``key`` in this configuration."""
        return dict(self.axis_values)[key]


@dataclass(frozen=True)
class PlannedRun:
    """One run: a configuration, a seed, the validated scenario and its key."""

    config: Configuration
    seed: int
    scenario: Scenario
    key: str

    @property
    def dir_name(self) -> str:
        """``<configuration>__seed-<n>--<key prefix>``: readable, unique per resolved scenario."""
        return f"{self.config.label}__seed-{self.seed}--{self.key[:12]}"

    @property
    def overrides(self) -> tuple[str, ...]:
        """Every override of this run, the seed last."""
        return (*self.config.overrides, f"{SEED_KEY}={self.seed}")


@dataclass(frozen=True)
class SweepPlan:
    """The expanded sweep: configurations in table order and runs (configuration-major)."""

    spec: SweepSpec
    configurations: tuple[Configuration, ...]
    runs: tuple[PlannedRun, ...]


def toml_value(value: Any) -> str:
    """TOML text of a scalar or list value (JSON's spelling is valid TOML for these).

    Non-finite floats get TOML's spelling (``nan``, ``inf``) so that validation, not JSON,
    reports them.
    """
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(value, allow_nan=False)


def format_value(value: Any) -> str:
    """Short, directory-safe text of an axis value (``3``, ``1.8``, ``true``, ``rician``)."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = f"{value:g}"
    elif isinstance(value, int | str):
        text = str(value)
    else:
        text = toml_value(value)
    return UNSAFE.sub("_", text)


def axis_names(axes: Sequence[str]) -> dict[str, str]:
    """Each axis by its last dotted part, or its full key where last parts collide."""
    last = [key.rsplit(".", 1)[-1] for key in axes]
    return {
        key: (short if last.count(short) == 1 else key.replace(".", "_"))
        for key, short in zip(axes, last, strict=True)
    }


def configurations(spec: SweepSpec) -> list[Configuration]:
    """Grid points (Cartesian product, first axis slowest), then each reference's points."""
    axes = spec.axes
    names = axis_names(axes)
    fixed = [f"{k}={toml_value(v)}" for k, v in spec.fixed]
    out: list[Configuration] = []
    for point in itertools.product(*(values for _, values in spec.grid)):
        values = tuple(zip(axes, point, strict=True))
        label = "__".join(f"{names[k]}-{format_value(v)}" for k, v in values)
        grid = [f"{k}={toml_value(v)}" for k, v in values]
        out.append(Configuration(label, "", values, (*fixed, *grid)))
    for name, pairs in spec.references:
        pinned = dict(pairs)
        free = [(k, vs) for k, vs in spec.grid if k not in pinned]
        for point in itertools.product(*(vs for _, vs in free)):
            chosen = dict(zip((k for k, _ in free), point, strict=True))
            values = tuple((k, chosen.get(k, pinned.get(k))) for k in axes)
            label = "__".join([name, *(f"{names[k]}-{format_value(v)}" for k, v in chosen.items())])
            grid = [f"{k}={toml_value(v)}" for k, v in chosen.items()]
            own = [f"{k}={toml_value(v)}" for k, v in pairs]
            out.append(Configuration(label, name, values, (*fixed, *grid, *own)))
    return out


RESULT_PACKAGES = ("cosim", "channel", "agents")
"""Packages whose code makes a run's results (hashed into every run key)."""

NOT_RESULT_CODE = ("cosim/sweep/", "cosim/cli.py", "cosim/__main__.py")
"""Code that runs around the runs but does not change what one run writes."""


@functools.lru_cache(maxsize=1)
def results_code_digest() -> str:
    """SHA-256 of the source of the code that makes a run's results (read once per process).

    Any change to it (physics, models, outputs) changes every run key, so a resumed sweep never
    mixes runs made by different code; editing the sweep machinery or the CLI does not.
    """
    return code_digest(Path(cosim.__file__).resolve().parents[1])


def code_digest(root: Path) -> str:
    """SHA-256 of the result-making ``*.py`` files under ``root`` (names and bytes)."""
    digest = hashlib.sha256()
    for package in RESULT_PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            name = path.relative_to(root).as_posix()
            if not name.startswith(NOT_RESULT_CODE):
                digest.update(name.encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()


def run_key(scenario: Scenario) -> str:
    """SHA-256 of what a run's results depend on: the resolved scenario table (seed included),
    the cosim version and the code that makes results (:func:`results_code_digest`).

    The awareness paths are replaced by what they hold — the training scenario by the hash of
    its content and of the learning code (the model cache key), a model directory by the hash
    of its files — and the cache location is left out, so keys do not change when a checkout
    moves, and do change when the training data or the code would.
    """
    table = scenario.to_table()
    awareness = dict(table["awareness"])
    awareness.pop("cache_dir", None)
    if scenario.awareness.enabled:
        if scenario.awareness.model_dir:
            awareness["model_dir"] = directory_digest(Path(scenario.awareness.model_dir))
            awareness.pop("training", None)
        elif scenario.awareness.training:
            awareness["training"] = training_digest(scenario.awareness)
    else:
        awareness.pop("training", None)
        awareness.pop("model_dir", None)
    content = {
        "scenario": {**table, "awareness": awareness},
        "cosim_version": cosim.__version__,
        "code": results_code_digest(),
    }
    text = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def training_digest(awareness: AwarenessSection) -> str:
    """The model cache key of a run's training scenario, memoised on the file's content."""
    content = Path(awareness.training).read_bytes()
    return _training_digest(awareness, hashlib.sha256(content).hexdigest())


@functools.lru_cache(maxsize=64)
def _training_digest(awareness: AwarenessSection, content_sha256: str) -> str:
    del content_sha256  # part of the memo key only
    return cache_key(load_scenario(awareness.training), awareness)


def directory_digest(directory: Path) -> str:
    """SHA-256 of the names and bytes of the files in ``directory`` (not recursive), without
    cosim's list of them (:data:`~cosim.outputs.ownership.MARKER`, derived from the rest)."""
    digest = hashlib.sha256()
    for path in sorted(p for p in directory.iterdir() if p.is_file() and p.name != MARKER):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def check_unique_labels(spec: SweepSpec, configs: Sequence[Configuration]) -> None:
    """Raise :class:`ScenarioError` if two configurations would share a label (and directory)."""
    seen: dict[str, int] = {}
    for config in configs:
        seen[config.label] = seen.get(config.label, 0) + 1
    twice = sorted(label for label, count in seen.items() if count > 1)
    if twice:
        raise ScenarioError(
            spec.source,
            [
                Problem(
                    "grid",
                    f"configurations {twice} would share a label and a run directory: make the "
                    "values (or a reference's name) distinct",
                )
            ],
        )


def origin_of(key: str, spec: SweepSpec, config: Configuration) -> str:
    """The sweep-file key a scenario problem at ``key`` comes from (``""`` if from the base)."""
    for prefix, pairs in (
        (f"references.{config.reference}", dict(spec.references).get(config.reference, ())),
        ("grid", [(k, None) for k in spec.axes]),
        ("fixed", spec.fixed),
    ):
        for dotted, _ in pairs:
            if key == dotted or key.startswith(dotted + ".") or key.startswith(dotted + "["):
                return f"{prefix}.{key}"
    return ""


def check_pair(spec: SweepSpec, runs: Sequence[PlannedRun]) -> None:
    """Raise :class:`ScenarioError` unless every run has the aggregated observer and observed."""
    from cosim.engine.worlds import vehicle_names  # imports agents

    problems: list[Problem] = []
    for key in ("observer", "observed"):
        name = getattr(spec, key)
        missing = [run for run in runs if name not in vehicle_names(run.scenario)]
        if missing:
            names = ", ".join(vehicle_names(missing[0].scenario))
            problems.append(
                Problem(
                    f"aggregate.{key}",
                    f"no vehicle {name!r} in {missing[0].config.label} (vehicles: {names})",
                )
            )
    if problems:
        raise ScenarioError(spec.source, problems)


def expand(spec: SweepSpec) -> SweepPlan:
    """Every configuration × seed as a validated scenario.

    Raises
    ------
    ScenarioError
        Any expanded scenario is invalid; the problems name the sweep-file key they come from
        (``grid.channel.k_factr``) and, for values, the configuration.
    """
    base_table = read_toml(spec.base)
    found: dict[tuple[str, str], list[str]] = {}
    runs: list[PlannedRun] = []
    configs = configurations(spec)
    check_unique_labels(spec, configs)
    for config in configs:
        for seed in spec.seeds:
            overrides = (*config.overrides, f"{SEED_KEY}={seed}")
            try:
                table = apply_overrides(base_table, overrides)
                scenario = validate_table(
                    table, str(spec.base), default_name=spec.base.stem, base_dir=spec.base.parent
                )
            except ScenarioError as exc:
                for p in exc.problems:
                    where = origin_of(p.key, spec, config) or f"{spec.base.name}: {p.key}"
                    found.setdefault((where, p.message), []).append(config.label)
                break  # the other seeds of this configuration have the same problems
            runs.append(PlannedRun(config, seed, scenario, run_key(scenario)))
    if found:
        reference_of = {c.label: c.reference for c in configs}
        group_sizes = {
            ref: sum(c.reference == ref for c in configs) for ref in reference_of.values()
        }
        problems = []
        for (where, message), labels in found.items():
            groups = {reference_of[label] for label in labels}
            everywhere = len(labels) == sum(group_sizes[g] for g in groups)
            scope = "" if everywhere else f" (in {', '.join(labels)})"
            problems.append(Problem(where, message + scope))
        raise ScenarioError(spec.source, problems)
    check_pair(spec, runs)
    return SweepPlan(spec, tuple(configs), tuple(runs))
