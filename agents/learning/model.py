"""The learned switching DBN as pure data, with an npz file format.

File format (version :data:`FORMAT_VERSION`): an uncompressed npz (no pickles) holding one array per
:class:`DBNModel` field, ``format_version`` (int64 scalar) and ``checksum`` (SHA-256 hex string of
every field's name, dtype, shape and bytes, in field order).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from agents.learning.errors import ModelFormatError
from agents.learning.normalisation import Bounds

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

FORMAT_VERSION = 1

OPTIONAL_FIELDS = ("noise_reference",)
"""Fields added after version 1 shipped: absent from older files of the same version, which
load with the field's default (the checksum covers the fields a file holds)."""


@dataclass(frozen=True, eq=False)
class DBNModel:
    """A switching DBN learned for one vehicle (all arrays read-only).

    Letters and words index the arrays below. d = number of observed columns, G_s / G_d = state /
    derivative letters, W = words. Values are in normalised units (raw mapped by ``bounds``),
    rates in normalised units per second.

    Attributes
    ----------
    dt_s : float
        Sampling period of the training data, s.
    column_names : (d,) str array
    bounds_low, bounds_span : (d,) float arrays
        Normalisation ``(raw - low) / span``.
    state_means, state_covs, state_counts : (G_s, d), (G_s, d, d), (G_s,)
        State letters (switching regions): Gaussians of the states assigned to each node.
    derivative_means, derivative_covs, derivative_counts : (G_d, d), (G_d, d, d), (G_d,)
        Derivative letters (dynamic models), normalised units per second.
    word_state_letter, word_derivative_letter : (W,) int arrays
    word_counts : (W,) int array
        Training samples of each word.
    word_control : (W, d) float array
        U of eq5: mean derivative of the word's samples.
    word_process_cov : (W, 2d, 2d) float array
        Q of the generalised state for each word.
    transition : (W, W) float array
        Row-stochastic word transition matrix.
    word_mean_dwell_steps : (W,) float array
        Mean run length in the word, samples.
    innovation_var : (d,) float array
        Training one-step prediction error variance per column (the within-word variance of
        ``Ẋ Δk``, averaged over samples), normalised²; the MJPF scales its R from it.
    noise_reference : (d,) or (0,) float array
        Median of the squared second differences of the normalised training observations
        (:func:`agents.noise_scale.noise_reference`), normalised²: the sensor-noise level the
        MJPF's run-time noise estimate compares against. Empty in files written before it
        existed (:data:`OPTIONAL_FIELDS`); such a model filters as before but cannot adapt.
    """

    dt_s: float
    column_names: NDArray[np.str_]
    bounds_low: FloatArray
    bounds_span: FloatArray
    state_means: FloatArray
    state_covs: FloatArray
    state_counts: IntArray
    derivative_means: FloatArray
    derivative_covs: FloatArray
    derivative_counts: IntArray
    word_state_letter: IntArray
    word_derivative_letter: IntArray
    word_counts: IntArray
    word_control: FloatArray
    word_process_cov: FloatArray
    transition: FloatArray
    word_mean_dwell_steps: FloatArray
    innovation_var: FloatArray
    noise_reference: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "dt_s":
                continue
            arr = np.array(getattr(self, f.name), copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, f.name, arr)
        object.__setattr__(self, "dt_s", float(self.dt_s))
        self._validate()

    def _validate(self) -> None:
        d = self.bounds_low.shape[0] if self.bounds_low.ndim == 1 else -1
        n_s = self.state_means.shape[0]
        n_d = self.derivative_means.shape[0]
        n_w = self.word_state_letter.shape[0]
        expected = {
            "column_names": (d,),
            "bounds_span": (d,),
            "state_means": (n_s, d),
            "state_covs": (n_s, d, d),
            "state_counts": (n_s,),
            "derivative_means": (n_d, d),
            "derivative_covs": (n_d, d, d),
            "derivative_counts": (n_d,),
            "word_derivative_letter": (n_w,),
            "word_counts": (n_w,),
            "word_control": (n_w, d),
            "word_process_cov": (n_w, 2 * d, 2 * d),
            "transition": (n_w, n_w),
            "word_mean_dwell_steps": (n_w,),
            "innovation_var": (d,),
        }
        if d < 1 or n_w < 1:
            raise ModelFormatError("expected at least one column and one word")
        for name, shape in expected.items():
            actual = getattr(self, name).shape
            if actual != shape:
                raise ModelFormatError(f"expected {name} of shape {shape}, got {actual}")
        if np.any(~(self.innovation_var > 0.0)):
            raise ModelFormatError("expected a positive innovation_var")
        if self.noise_reference.shape not in ((d,), (0,)):
            raise ModelFormatError(
                f"expected noise_reference of shape ({d},) or (0,), "
                f"got {self.noise_reference.shape}"
            )
        if np.any(~(self.noise_reference > 0.0)):
            raise ModelFormatError("expected a positive noise_reference")
        if not self.dt_s > 0.0:
            raise ModelFormatError(f"expected a positive dt_s, got {self.dt_s}")
        if np.any(self.word_state_letter < 0) or np.any(self.word_state_letter >= n_s):
            raise ModelFormatError("word_state_letter out of range")
        if np.any(self.word_derivative_letter < 0) or np.any(self.word_derivative_letter >= n_d):
            raise ModelFormatError("word_derivative_letter out of range")
        if not np.allclose(self.transition.sum(axis=1), 1.0) or np.any(self.transition < 0.0):
            raise ModelFormatError("expected a row-stochastic transition matrix")

    @property
    def n_columns(self) -> int:
        """Number of observed columns d."""
        return int(self.bounds_low.shape[0])

    @property
    def n_words(self) -> int:
        """Number of words W."""
        return int(self.word_state_letter.shape[0])

    @property
    def bounds(self) -> Bounds:
        """The normalisation bounds."""
        return Bounds(low=self.bounds_low, span=self.bounds_span)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every field as an array, in field order (dt_s as a 0-d float64 array).

        An optional field left at its empty default is omitted, so a model loaded from an older
        file has the checksum that file stores.
        """
        out = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}
        for name in OPTIONAL_FIELDS:
            if out[name].size == 0:
                del out[name]
        return out

    def checksum(self) -> str:
        """SHA-256 hex digest of every field's name, dtype, shape and bytes."""
        return _checksum(self.arrays())

    def equals(self, other: DBNModel) -> bool:
        """True if every array of ``other`` is bit-for-bit identical (same dtype and shape)."""
        return self.checksum() == other.checksum()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model to ``path`` atomically (temporary file in the same folder + os.replace).

        Parameters
        ----------
        path : path-like
            Destination; written exactly there (no suffix is appended).
        """
        target = Path(path)
        payload = self.arrays()
        payload["format_version"] = np.asarray(FORMAT_VERSION, dtype=np.int64)
        payload["checksum"] = np.asarray(_checksum(self.arrays()))
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
        try:
            os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; model files are shared like any
            with os.fdopen(fd, "wb") as handle:
                np.savez(handle, allow_pickle=False, **payload)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(tmp_name, target)
        except BaseException:
            Path(tmp_name).unlink(missing_ok=True)
            raise

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> DBNModel:
        """Read a model written by :meth:`save`.

        Raises
        ------
        ModelFormatError
            If the file is not a readable npz, has another format version, misses a field, or
            its checksum does not match its contents.
        FileNotFoundError
            If ``path`` does not exist.
        """
        names = [f.name for f in fields(cls)]
        try:
            with np.load(path, allow_pickle=False) as data:
                if "format_version" not in data.files:
                    raise ModelFormatError(f"{path}: not a DBN model file (no format_version)")
                version = int(data["format_version"])
                if version != FORMAT_VERSION:
                    raise ModelFormatError(
                        f"{path}: expected model format version {FORMAT_VERSION}, got {version}"
                    )
                missing = [
                    n
                    for n in [*names, "checksum"]
                    if n not in data.files and n not in OPTIONAL_FIELDS
                ]
                if missing:
                    raise ModelFormatError(f"{path}: missing fields {missing}")
                arrays = {n: data[n] for n in names if n in data.files}
                stored = str(data["checksum"])
        except FileNotFoundError:
            raise
        except ModelFormatError:
            raise
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            # numpy's own message may advise allow_pickle, never right for an untrusted file
            raise ModelFormatError(
                f"{path}: unreadable or corrupt model file (not an npz of plain arrays); "
                "delete it and learn the models again (cosim train)"
            ) from None
        if _checksum(arrays) != stored:
            raise ModelFormatError(f"{path}: checksum mismatch, the file is corrupt")
        try:
            kwargs: dict[str, object] = dict(arrays)
            kwargs["dt_s"] = float(arrays["dt_s"])
            return cls(**kwargs)  # type: ignore[arg-type]
        except ModelFormatError:
            raise
        except (TypeError, ValueError) as exc:
            raise ModelFormatError(f"{path}: inconsistent model arrays ({exc})") from exc


def _umask() -> int:
    """The process's file-creation mask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256()
    for name, arr in arrays.items():
        a = np.ascontiguousarray(arr)
        digest.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()
