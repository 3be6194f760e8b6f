"""The learned DBNs of a run: trained from a training scenario, cached, saved and loaded.

Training follows the paper: the training scenario (perimeter monitoring) is simulated and every
vehicle's own sensor series is learned into one switching DBN; every vehicle then holds all of
them (eqDBN). A model set is a directory of ``<vehicle>.npz`` files plus ``manifest.json``.
Models learned on demand are cached under a key of everything they depend on, so a second run
does not retrain and a changed training scenario does.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import cosim
from agents.learning import (
    FORMAT_VERSION,
    DBNModel,
    GNGConfig,
    LearningError,
    ModelFormatError,
    TrainConfig,
)
from agents.learning import train as train_dbn
from cosim.config.awareness_section import OBSERVABLE, AwarenessSection
from cosim.config.mobility_section import input_files
from cosim.config.scenario import Scenario, load_scenario
from cosim.engine.kernel import Simulation
from cosim.engine.seeds import Purpose, Role, Streams
from cosim.engine.worlds import vehicle_names
from cosim.errors import ModelFileError, TrainingError
from cosim.outputs.atomic import atomic_write_text, staged_directory
from cosim.progress import activity

logger = logging.getLogger(__name__)

MANIFEST = "manifest.json"


@dataclass(frozen=True)
class ModelSet:
    """One DBN per vehicle, in the order of ``names``.

    Attributes
    ----------
    names : tuple of str
        Vehicle names the models belong to.
    models : tuple of DBNModel
    columns : tuple of str
        Observation columns (names from :data:`cosim.config.scenario.OBSERVABLE`).
    origin : str
        ``"trained"``, ``"cache"`` or ``"model_dir"``: where this run got them from.
    """

    names: tuple[str, ...]
    models: tuple[DBNModel, ...]
    columns: tuple[str, ...]
    origin: str

    def column_indices(self) -> list[int]:
        """Indices of :attr:`columns` in the kernel's observation vector."""
        return [OBSERVABLE.index(c) for c in self.columns]


def train_config(awareness: AwarenessSection) -> TrainConfig:
    """The learner's configuration from an ``[awareness]`` table."""
    return TrainConfig(
        state_gng=GNGConfig(max_nodes=awareness.state_nodes),
        derivative_gng=GNGConfig(max_nodes=awareness.derivative_nodes),
        column_names=tuple(awareness.observe),
    )


def training_series(training: Scenario) -> dict[str, np.ndarray]:
    """Simulate the training scenario; each vehicle's observations, shape (T, 4) (raw units)."""
    sim = Simulation(training, role=Role.TRAINING)
    sim.run()
    return {name: sim.samples.observations(i)[1] for i, name in enumerate(sim.names)}


def train_models(training: Scenario, awareness: AwarenessSection) -> ModelSet:
    """Learn one DBN per vehicle of ``training`` with the learning keys of ``awareness``."""
    config = train_config(awareness)
    columns = [OBSERVABLE.index(c) for c in awareness.observe]
    dt_s = 1.0 / training.traffic.sample_rate_hz
    streams = Streams(training.scenario.seed, Role.TRAINING)
    series = training_series(training)
    models = []
    for name, observations in series.items():
        logger.info("learning the DBN of %s from %d samples", name, observations.shape[0])
        rng = streams.generator(Purpose.TRAINING, name)
        try:
            models.append(train_dbn(observations[:, columns], dt_s, config, rng))
        except LearningError as exc:
            raise TrainingError(
                f"{training.source}: cannot learn the DBN of {name}: {exc}"
            ) from None
    return ModelSet(tuple(series), tuple(models), tuple(awareness.observe), "trained")


def save_models(
    models: ModelSet,
    out_dir: Path,
    *,
    force: bool = False,
    key: str = "",
    keep_existing: bool = False,
) -> None:
    """Write a model set to ``out_dir`` atomically (refused if it holds results, unless force).

    ``keep_existing`` is for the cache: a set another process published first is kept.
    """
    with staged_directory(out_dir, force=force, keep_existing=keep_existing) as staging:
        for name, model in zip(models.names, models.models, strict=True):
            model.save(staging / f"{name}.npz")
        manifest = {
            "format_version": FORMAT_VERSION,
            "cosim_version": cosim.__version__,
            "vehicles": list(models.names),
            "columns": list(models.columns),
            "dt_s": models.models[0].dt_s,
            "key": key,
        }
        atomic_write_text(staging / MANIFEST, json.dumps(manifest, indent=2, sort_keys=True) + "\n")


def load_models(model_dir: Path, origin: str = "model_dir") -> ModelSet:
    """Read a model set written by :func:`save_models`.

    Raises
    ------
    ModelFileError
        The directory, its manifest or a model file is missing, corrupt or of another version.
    """
    manifest_path = model_dir / MANIFEST
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        names = tuple(str(n) for n in manifest["vehicles"])
        columns = tuple(str(c) for c in manifest["columns"])
    except FileNotFoundError:
        raise ModelFileError(
            f"{manifest_path}: not found (write models with cosim train)"
        ) from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ModelFileError(f"{manifest_path}: unreadable manifest ({exc})") from None
    models = []
    for name in names:
        path = model_dir / f"{name}.npz"
        try:
            models.append(DBNModel.load(path))
        except (ModelFormatError, OSError) as exc:
            raise ModelFileError(f"{path}: {exc}") from None
    return ModelSet(names, tuple(models), columns, origin)


TRAINING_SECTIONS = ("scenario", "traffic", "sensing", "mobility")
"""The parts of a training scenario the training data depend on (not its radio or channel)."""

TRAINING_CODE = (
    "cosim/engine/kernel.py",
    "cosim/engine/records.py",
    "cosim/engine/seeds.py",
    "cosim/engine/worlds.py",
    "cosim/config/mobility_checks.py",
)
"""Co-simulation modules the training data come from, besides the whole agents package."""


def training_code_digest() -> str:
    """Hash of the code that makes training data and learns from it (agents, kernel, seeds)."""
    import agents

    root = Path(agents.__file__).resolve().parents[1]
    files = sorted((root / "agents").rglob("*.py")) + [root / name for name in TRAINING_CODE]
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def cache_key(training: Scenario, awareness: AwarenessSection) -> str:
    """Hash of everything a learned model set depends on (inputs, parameters and code)."""
    table = training.to_table()
    scenario = {k: v for k, v in table["scenario"].items() if k not in ("name", "description")}
    content: dict[str, Any] = {
        "format_version": FORMAT_VERSION,
        "cosim_version": cosim.__version__,
        "code": training_code_digest(),
        "training": {**{name: table[name] for name in TRAINING_SECTIONS}, "scenario": scenario},
        "mobility_files": [
            hashlib.sha256(path.read_bytes()).hexdigest() for path in input_files(training.mobility)
        ],
        "learning": {
            "observe": list(awareness.observe),
            "state_nodes": awareness.state_nodes,
            "derivative_nodes": awareness.derivative_nodes,
        },
    }
    text = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def obtain_models(scenario: Scenario) -> ModelSet:
    """The models a run uses: from ``model_dir``, else from the cache, else trained and cached."""
    awareness = scenario.awareness
    if awareness.model_dir:
        models = load_models(Path(awareness.model_dir))
    else:
        training = load_scenario(awareness.training)
        key = cache_key(training, awareness)
        cached = Path(awareness.cache_dir) / f"models-{key[:20]}"
        if (cached / MANIFEST).is_file():
            logger.info("using cached models %s", cached)
            models = load_models(cached, origin="cache")
        else:
            name = Path(training.source).name
            with activity(f"training the awareness models from {name} (once, then cached)"):
                models = train_models(training, awareness)
            try:
                save_models(models, cached, key=key, keep_existing=True)
            except OSError as exc:
                raise ModelFileError(
                    f"awareness.cache_dir: cannot write the model cache {cached} ({exc.strerror})"
                ) from None
    check_compatible(models, scenario)
    return models


def check_compatible(models: ModelSet, scenario: Scenario) -> None:
    """Raise :class:`ModelFileError` unless the models fit the scenario's vehicles and sampling."""
    names = vehicle_names(scenario)
    problems = []
    if tuple(models.names) != names:
        problems.append(
            f"models are for vehicles {list(models.names)}, the scenario has {list(names)}"
        )
    if tuple(models.columns) != tuple(scenario.awareness.observe):
        problems.append(
            f"models observe {list(models.columns)}, awareness.observe is "
            f"{list(scenario.awareness.observe)}"
        )
    dt_s = 1.0 / scenario.traffic.sample_rate_hz
    if models.models and not np.isclose(models.models[0].dt_s, dt_s):
        problems.append(
            f"models sampled every {models.models[0].dt_s} s, the scenario every {dt_s} s"
        )
    if problems:
        raise ModelFileError(f"{scenario.source}: " + "; ".join(problems))
