"""The learned DBNs of a run: trained from a training scenario, cached, saved and loaded.

Training follows the paper: the training scenario (perimeter monitoring) is simulated and every
vehicle's own sensor series is learned into one switching DBN; every vehicle then holds all of
them (eqDBN). A model set is a directory of ``<vehicle>.npz`` files, ``heldout.npz`` (every
vehicle's observations in the held-out normal run: the training scenario with seed +
``awareness.heldout_seed_offset``, which the threshold rules and the calibration need) and
``manifest.json``. Model sets written before the held-out run existed (set version 1) load; a
threshold rule that needs the held-out run then fails with a message naming the version.
Models learned on demand are cached under a key of everything they depend on, so a second run
does not retrain and a changed training scenario does; a corrupt cache entry is rebuilt.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import zipfile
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
HELDOUT = "heldout.npz"
TRAINING = "training.npz"
SET_VERSION = 2
"""Version of the model-set layout: 1 = models only, 2 = models + held-out normal run."""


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
    heldout : tuple of (T, 4) float arrays, or None
        Every vehicle's raw observations (all four columns) in the held-out normal run; None
        for a set written before it existed.
    heldout_seed : int
        Seed of the held-out run (-1 when there is none).
    training : tuple of (T, 4) float arrays, or None
        Every vehicle's raw training observations (plug-in detectors are fitted on them);
        None for a set written before they were stored.
    set_version : int
        Layout version the set was read from (:data:`SET_VERSION` when written now).
    source : str
        Where the set was read from (empty when just trained).
    """

    names: tuple[str, ...]
    models: tuple[DBNModel, ...]
    columns: tuple[str, ...]
    origin: str
    heldout: tuple[np.ndarray, ...] | None = None
    heldout_seed: int = -1
    training: tuple[np.ndarray, ...] | None = None
    set_version: int = SET_VERSION
    source: str = ""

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


def heldout_scenario(training: Scenario, offset: int) -> Scenario:
    """The held-out normal run: the training scenario with seed + ``offset``."""
    section = dataclasses.replace(training.scenario, seed=training.scenario.seed + offset)
    return dataclasses.replace(training, scenario=section)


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
    heldout = heldout_scenario(training, awareness.heldout_seed_offset)
    logger.info("simulating the held-out normal run (seed %d)", heldout.scenario.seed)
    held = training_series(heldout)
    return ModelSet(
        tuple(series),
        tuple(models),
        tuple(awareness.observe),
        "trained",
        heldout=tuple(held[name] for name in series),
        heldout_seed=heldout.scenario.seed,
        training=tuple(series.values()),
    )


def save_models(
    models: ModelSet,
    out_dir: Path,
    *,
    force: bool = False,
    key: str = "",
    keep_existing: bool = False,
    owned: bool = False,
) -> None:
    """Write a model set to ``out_dir`` atomically (refused if it holds results, unless force).

    ``keep_existing`` is for the cache: a set another process published first is kept.
    """
    with staged_directory(
        out_dir, force=force, keep_existing=keep_existing, owned=owned
    ) as staging:
        for name, model in zip(models.names, models.models, strict=True):
            model.save(staging / f"{name}.npz")
        if models.heldout is not None:
            save_arrays(staging / HELDOUT, dict(zip(models.names, models.heldout, strict=True)))
        if models.training is not None:
            save_arrays(staging / TRAINING, dict(zip(models.names, models.training, strict=True)))
        manifest = {
            "set_version": SET_VERSION if models.heldout is not None else 1,
            "heldout_seed": models.heldout_seed,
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
        except ModelFormatError as exc:
            raise ModelFileError(str(exc)) from None  # the message names the file already
        except OSError as exc:
            raise ModelFileError(f"{path}: cannot read the model file ({exc.strerror})") from None
    version = int(manifest.get("set_version", 1))
    heldout = training = None
    if version >= 2:
        heldout = load_heldout(model_dir / HELDOUT, names)
        training = load_heldout(model_dir / TRAINING, names)
    return ModelSet(
        names,
        tuple(models),
        columns,
        origin,
        heldout=heldout,
        heldout_seed=int(manifest.get("heldout_seed", -1)),
        training=training,
        set_version=version,
        source=str(model_dir),
    )


def save_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write plain numeric arrays to an npz (no pickles), created with the user's umask."""
    with path.open("wb") as handle:
        np.savez(handle, allow_pickle=False, **arrays)


def load_heldout(path: Path, names: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """Read the stored series (held-out or training) of ``names`` (raise ModelFileError)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            series = tuple(np.asarray(data[name], dtype=np.float64) for name in names)
    except FileNotFoundError:
        raise ModelFileError(f"{path}: missing (the model set is version 2)") from None
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        raise ModelFileError(f"{path}: unreadable or corrupt series file") from None
    if any(s.ndim != 2 or s.shape[1] != len(OBSERVABLE) for s in series):
        raise ModelFileError(f"{path}: expected (T, {len(OBSERVABLE)}) arrays per vehicle")
    return series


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
            "heldout_seed_offset": awareness.heldout_seed_offset,
            "set_version": SET_VERSION,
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
        found: ModelSet | None = None
        if (cached / MANIFEST).is_file():
            try:
                found = load_models(cached, origin="cache")
                logger.info("using cached models %s", cached)
            except ModelFileError as exc:
                logger.warning("rebuilding the corrupt model cache entry: %s", exc)
        if found is not None:
            models = found
        else:
            name = Path(training.source).name
            with activity(f"training the awareness models from {name} (once, then cached)"):
                models = train_models(training, awareness)
            try:
                # a cache entry is cosim's alone: a corrupt one is replaced whatever it holds
                save_models(models, cached, key=key, force=cached.exists(), owned=True)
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
    awareness = scenario.awareness
    if awareness.noise_window and any(m.noise_reference.size == 0 for m in models.models):
        problems.append(
            f"models from {models.source or 'model_dir'} predate the sensor-noise reference "
            f"that awareness.noise_window = {awareness.noise_window} needs; learn them again "
            "with cosim train, or set awareness.noise_window = 0"
        )
    if problems:
        raise ModelFileError(f"{scenario.source}: " + "; ".join(problems))
