"""DBNModel: determinism, npz round trip, typed errors for other versions and corrupt files."""

from __future__ import annotations

import hashlib
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agents.learning import FORMAT_VERSION, DBNModel, ModelFormatError, TrainConfig, train
from agents.mjpf import MJPF, MJPFConfig, MJPFError, run
from tests.agents.learning.synthetic import DT_S, simulate_run, standard_scenario


def test_same_seed_gives_bit_identical_model() -> None:
    obs = simulate_run(1, np.random.default_rng(5)).observations
    a = train(obs, DT_S, TrainConfig(), np.random.default_rng(42))
    b = train(obs, DT_S, TrainConfig(), np.random.default_rng(42))
    for name, arr in a.arrays().items():
        np.testing.assert_array_equal(arr, b.arrays()[name], err_msg=name)
        assert arr.dtype == b.arrays()[name].dtype
    assert a.equals(b)
    c = train(obs, DT_S, TrainConfig(), np.random.default_rng(43))
    assert not a.equals(c)


def test_model_is_read_only_data() -> None:
    model = standard_scenario().model
    with pytest.raises(ValueError, match="read-only"):
        model.transition[0, 0] = 0.5
    with pytest.raises(AttributeError):
        model.dt_s = 1.0  # type: ignore[misc]


def test_save_load_round_trip_and_identical_filtering(tmp_path: Path) -> None:
    sc = standard_scenario()
    path = tmp_path / "leader.dbn"
    sc.model.save(path)
    assert path.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["leader.dbn"]  # no temp file left
    loaded = DBNModel.load(path)
    assert loaded.equals(sc.model)
    assert loaded.dt_s == sc.model.dt_s
    assert list(loaded.column_names) == ["x_m", "y_m", "steering_rad", "power_w"]
    obs = sc.normal_lap.observations[:200]
    r1 = run(sc.model, obs, 50, np.random.default_rng(9))
    r2 = run(loaded, obs, 50, np.random.default_rng(9))
    np.testing.assert_array_equal(r1.theta, r2.theta)
    np.testing.assert_array_equal(r1.updated_state, r2.updated_state)
    np.testing.assert_array_equal(r1.word, r2.word)


def _rewrite(src: Path, dst: Path, **overrides: np.ndarray) -> None:
    with np.load(src, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(overrides)
    with dst.open("wb") as fh:
        np.savez(fh, **arrays)


def test_other_version_raises_typed_error(tmp_path: Path) -> None:
    good = tmp_path / "m.npz"
    standard_scenario().model.save(good)
    bad = tmp_path / "v2.npz"
    _rewrite(good, bad, format_version=np.asarray(FORMAT_VERSION + 1))
    with pytest.raises(ModelFormatError, match="version"):
        DBNModel.load(bad)


def test_tampered_array_fails_checksum(tmp_path: Path) -> None:
    good = tmp_path / "m.npz"
    model = standard_scenario().model
    model.save(good)
    bad = tmp_path / "tampered.npz"
    t = np.array(model.transition)
    t[0] = np.roll(t[0], 1)  # still row-stochastic, but not what was saved
    _rewrite(good, bad, transition=t)
    with pytest.raises(ModelFormatError, match="checksum"):
        DBNModel.load(bad)


def test_truncated_and_garbage_files_raise_typed_error(tmp_path: Path) -> None:
    good = tmp_path / "m.npz"
    standard_scenario().model.save(good)
    raw = good.read_bytes()
    truncated = tmp_path / "trunc.npz"
    truncated.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ModelFormatError):
        DBNModel.load(truncated)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a model at all")
    with pytest.raises(ModelFormatError):
        DBNModel.load(garbage)
    # flip bytes inside the stored transition matrix (zip CRC or checksum must catch it)
    flipped = bytearray(raw)
    with zipfile.ZipFile(good) as zf:
        info = zf.getinfo("transition.npy")
    start = info.header_offset + 30 + len(info.filename) + 200
    flipped[start : start + 8] = bytes(b ^ 0xFF for b in flipped[start : start + 8])
    corrupt = tmp_path / "flipped.npz"
    corrupt.write_bytes(bytes(flipped))
    with pytest.raises(ModelFormatError):
        DBNModel.load(corrupt)
    missing = tmp_path / "missing.npz"
    _rewrite(good, missing)
    with np.load(missing) as data:
        arrays = {k: data[k] for k in data.files if k != "word_control"}
    np.savez(missing, **arrays)
    with pytest.raises(ModelFormatError, match="missing"):
        DBNModel.load(missing)
    with pytest.raises(FileNotFoundError):
        DBNModel.load(tmp_path / "nope.npz")


def test_wrong_dtype_in_file_raises_typed_error(tmp_path: Path) -> None:
    good = tmp_path / "m.npz"
    model = standard_scenario().model
    model.save(good)
    arrays = model.arrays()
    arrays["word_state_letter"] = np.asarray(["a"] * model.n_words)
    digest = hashlib.sha256()  # a file written consistently, but with a string array
    for name, arr in arrays.items():
        a = np.ascontiguousarray(arr)
        digest.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        digest.update(a.tobytes())
    bad = tmp_path / "dtype.npz"
    _rewrite(
        good,
        bad,
        word_state_letter=arrays["word_state_letter"],
        checksum=np.asarray(digest.hexdigest()),
    )
    with pytest.raises(ModelFormatError):
        DBNModel.load(bad)


def test_inconsistent_shapes_rejected() -> None:
    model = standard_scenario().model
    with pytest.raises(ModelFormatError):
        replace(model, word_control=np.zeros((model.n_words + 1, model.n_columns)))


def test_a_file_written_before_noise_reference_loads_and_filters_without_adaptation(
    tmp_path: Path,
) -> None:
    """A version-1 file of the old layout (no noise_reference): its own checksum still holds;
    the MJPF filters with it when adaptation is off and names the remedy when it is on."""
    sc = standard_scenario()
    old = tmp_path / "old.dbn"
    # saving a model whose optional field is empty writes exactly the old layout
    replace(sc.model, noise_reference=np.zeros(0)).save(old)
    with np.load(old, allow_pickle=False) as data:
        assert "noise_reference" not in data.files
        stored = str(data["checksum"])
    loaded = DBNModel.load(old)
    assert loaded.noise_reference.size == 0
    assert loaded.checksum() == stored
    assert sc.model.noise_reference.shape == (4,)
    obs = sc.normal_lap.observations[:100]
    off = MJPFConfig(noise_window=0)
    np.testing.assert_array_equal(
        run(loaded, obs, 30, np.random.default_rng(1), off).theta,
        run(sc.model, obs, 30, np.random.default_rng(1), off).theta,
    )
    with pytest.raises(MJPFError, match=r"noise_reference.*noise_window = 0"):
        MJPF(loaded, 30, np.random.default_rng(1))
