"""Models: trained on demand and cached by content, saved and loaded by `cosim train`."""

from __future__ import annotations

import json
import os
import shutil
import stat
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from awareness_paths import EMERGENCY, SCENARIOS

from agents.learning import DBNModel
from cosim.api import load_scenario
from cosim.awareness.models import load_models, obtain_models
from cosim.awareness.threshold import operating_thresholds
from cosim.cli import main
from cosim.errors import ModelFileError


def short_training(tmp_path: Path, seed: int) -> Path:
    text = (SCENARIOS / "perimeter_monitoring.toml").read_text()
    text = text.replace("duration_s = 330.0", "duration_s = 100.0")
    text = text.replace("seed = 7", f"seed = {seed}")
    path = tmp_path / "training.toml"
    path.write_text(text)
    return path


def test_second_run_does_not_retrain_and_a_changed_training_scenario_does(tmp_path: Path) -> None:
    training = short_training(tmp_path, seed=7)
    overrides = [f"awareness.training={training}", f"awareness.cache_dir={tmp_path / 'cache'}"]
    scenario = load_scenario(EMERGENCY, overrides)
    first = obtain_models(scenario)
    second = obtain_models(scenario)
    assert (first.origin, second.origin) == ("trained", "cache")
    for a, b in zip(first.models, second.models, strict=True):
        assert a.equals(b)
    short_training(tmp_path, seed=8)  # same file, other content
    third = obtain_models(load_scenario(EMERGENCY, overrides))
    assert third.origin == "trained"
    assert not third.models[0].equals(first.models[0])
    assert len(list((tmp_path / "cache").iterdir())) == 2


def test_train_command_saves_models_a_run_can_use(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    training = short_training(tmp_path, seed=7)
    out = tmp_path / "models"
    assert main(["train", str(training), "--out", str(out)]) == 0
    models = load_models(out)
    assert models.names == ("leader", "follower")
    scenario = load_scenario(EMERGENCY, [f"awareness.model_dir={out}"])
    assert obtain_models(scenario).origin == "model_dir"
    capsys.readouterr()
    assert main(["train", str(training), "--out", str(out)]) == 2  # never overwritten silently
    assert "--force" in capsys.readouterr().err


def test_corrupt_or_mismatched_models_are_clear_errors(
    model_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    broken = tmp_path / "broken"
    shutil.copytree(model_dir, broken)
    (broken / "leader.npz").write_bytes(b"not a model")
    with pytest.raises(ModelFileError, match=r"leader\.npz"):
        load_models(broken)
    code = main(
        [
            "run",
            str(EMERGENCY),
            "--set",
            f"awareness.model_dir={broken}",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    assert code == 2
    assert "leader.npz" in capsys.readouterr().err
    scenario = load_scenario(
        EMERGENCY, [f"awareness.model_dir={model_dir}", "awareness.observe=['x', 'y']"]
    )
    with pytest.raises(ModelFileError, match=r"awareness\.observe"):
        obtain_models(scenario)


def test_a_corrupt_cache_entry_is_rebuilt(tmp_path: Path) -> None:
    training = short_training(tmp_path, seed=7)
    overrides = [f"awareness.training={training}", f"awareness.cache_dir={tmp_path / 'cache'}"]
    scenario = load_scenario(EMERGENCY, overrides)
    first = obtain_models(scenario)
    (entry,) = (tmp_path / "cache").iterdir()
    (entry / "leader.npz").write_bytes(b"half a file")
    again = obtain_models(scenario)
    assert again.origin == "trained"  # rebuilt, not an error on every run
    assert again.models[0].equals(first.models[0])
    assert obtain_models(scenario).origin == "cache"


def test_a_pickled_model_file_is_refused_without_pickle_advice(
    model_dir: Path, tmp_path: Path
) -> None:
    broken = tmp_path / "objects"
    shutil.copytree(model_dir, broken)
    with np.load(model_dir / "leader.npz") as data:
        arrays = {name: data[name] for name in data.files}
    arrays["checksum"] = np.asarray([{"a": 1}], dtype=object)  # needs pickle to load
    with (broken / "leader.npz").open("wb") as handle:
        np.savez(handle, **arrays)
    with pytest.raises(ModelFileError) as info:
        load_models(broken)
    message = str(info.value)
    advice = message.replace(str(broken), "")  # the test's own path says "pickled"
    assert "allow_pickle" not in advice and "pickle" not in advice.lower()
    assert message.count("leader.npz") == 1  # the path once
    assert "cosim train" in message


def test_model_files_follow_the_umask(tmp_path: Path) -> None:
    training = short_training(tmp_path, seed=7)
    old = os.umask(0o027)
    try:
        main(["train", str(training), "--out", str(tmp_path / "m")])
    finally:
        os.umask(old)
    for name in ("leader.npz", "follower.npz"):
        assert stat.S_IMODE((tmp_path / "m" / name).stat().st_mode) == 0o640


def test_an_old_model_set_loads_and_the_paper_threshold_names_its_version(
    model_dir: Path, tmp_path: Path
) -> None:
    old = tmp_path / "v1"
    shutil.copytree(model_dir, old)
    (old / "heldout.npz").unlink()
    manifest = json.loads((old / "manifest.json").read_text())
    del manifest["set_version"], manifest["heldout_seed"]
    (old / "manifest.json").write_text(json.dumps(manifest))
    models = load_models(old)
    assert models.set_version == 1 and models.heldout is None
    fixed = load_scenario(EMERGENCY, [f"awareness.model_dir={old}", "awareness.threshold=0.3"])
    assert operating_thresholds(models, fixed.awareness) == [0.3, 0.3]
    paper = load_scenario(EMERGENCY, [f"awareness.model_dir={old}"])
    with pytest.raises(ModelFileError, match=r"version 1 .*held-out.*version 2"):
        operating_thresholds(models, paper.awareness)


def test_models_without_a_noise_reference_name_the_key_that_needs_it(
    model_dir: Path, tmp_path: Path
) -> None:
    old = tmp_path / "before_noise_reference"
    shutil.copytree(model_dir, old)
    for name in ("leader", "follower"):
        path = old / f"{name}.npz"
        replace(DBNModel.load(path), noise_reference=np.zeros(0)).save(path)
    without = load_scenario(EMERGENCY, [f"awareness.model_dir={old}", "awareness.noise_window=0"])
    assert obtain_models(without).models[0].noise_reference.size == 0
    with pytest.raises(ModelFileError, match=r"noise reference.*awareness\.noise_window = 0"):
        obtain_models(load_scenario(EMERGENCY, [f"awareness.model_dir={old}"]))
