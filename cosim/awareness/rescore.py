"""Re-score a finished run from its records, without re-simulating (``cosim score RUN_DIR``).

A run directory holds everything scoring needs: ``awareness.csv`` (every θ each observer had,
:class:`~cosim.awareness.views.ViewLog`), the sample trace (``samples.csv`` / ``.parquet``:
the observed vehicles' grid and ground-truth labels) and ``summary.json`` (vehicle names, the
run's operating thresholds, m, its lost-sample policy). :func:`score_records` scores every
(observer, observed) pair under every requested scoring-only lost-sample policy, threshold and
evaluation window with the run's own code path (:func:`cosim.awareness.evaluation.evaluate_pairs`),
so the run's ``summary.json`` figures are one of its rows (tested). A run whose observers applied
their policy live (``zero_observation``, or ``lost_samples_live``) is scored as it ran: its
records already carry that policy's θ, and the other policies cannot be recovered from them.

:func:`score_run` writes the result as JSON into a new file, atomically, never over an existing
one. Bad input raises :class:`ScoreError` (one line naming the file or option).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cosim.awareness.bank import ZERO_OBSERVATION
from cosim.awareness.evaluation import LOST_SAMPLE_POLICIES, evaluate_pairs
from cosim.errors import CosimError
from cosim.outputs.run_outputs import read_run_log
from cosim.outputs.table_read import read_table

SCORES_FILE = "scores.json"
"""Default output name inside the run directory (``scores-2.json``, … when taken)."""

DEFAULT_WINDOWS = (0, 806, 1611)
"""Whole run, and the two window sizes the paper's ACC and PLR fractions point to."""

RUN_THRESHOLDS = "run"
"""The run's own operating thresholds (``summary.json``: ``awareness.thresholds``)."""

VIEW_COLUMNS = {
    "observer": np.int32,
    "observed": np.int32,
    "step": np.int64,
    "time_s": np.float64,
    "theta": np.float64,
    "source": np.int8,
}


class ScoreError(CosimError):
    """A run directory or option ``cosim score`` cannot use."""


@dataclass(frozen=True)
class RunRecords:
    """What re-scoring reads from a finished run.

    Attributes
    ----------
    source : Path
        The run directory.
    names : tuple of str
        Vehicle names, in index order.
    views : dict
        The θ log columns (observer, observed, step, time_s, theta, source).
    samples : dict
        The sample trace columns (vehicle, k, time_s, abnormal).
    thresholds : tuple of float
        The run's operating threshold per observed vehicle (θ).
    threshold_rule : str
        ``awareness.threshold`` of the run, as text.
    consecutive : int
        m, samples at or above the threshold that make a detection.
    live_policy : str or None
        The lost-sample policy the observers applied live, if any.
    """

    source: Path
    names: tuple[str, ...]
    views: dict[str, NDArray[Any]]
    samples: dict[str, NDArray[Any]]
    thresholds: tuple[float, ...]
    threshold_rule: str
    consecutive: int
    live_policy: str | None


def read_run_records(run_dir: str | Path) -> RunRecords:
    """The records of the finished run in ``run_dir``.

    Raises
    ------
    ScoreError
        Not a directory, no (or a corrupt) ``summary.json``, awareness off, or a missing log.
    """
    root = Path(run_dir)
    if not root.is_dir():
        raise ScoreError(f"{root}: not a directory (expected a finished cosim run directory)")
    summary_path = root / "summary.json"
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScoreError(f"{summary_path}: missing (not a finished cosim run directory)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScoreError(f"{summary_path}: not readable JSON ({exc})") from None
    awareness = summary.get("awareness") if isinstance(summary, dict) else None
    if not isinstance(awareness, dict):
        raise ScoreError(f"{summary_path}: no awareness results (awareness.enabled was false)")
    try:
        names = tuple(str(n) for n in summary["vehicles"])
        by_name = awareness["thresholds"]
        thresholds = tuple(float(by_name[n]) for n in names if n in by_name)
        consecutive = int(awareness["detection_samples"])
        policy = str(awareness.get("lost_samples", "hold"))
    except (KeyError, TypeError, ValueError) as exc:
        raise ScoreError(f"{summary_path}: missing or malformed field {exc}") from None
    live: str | None = None
    if policy == ZERO_OBSERVATION or awareness.get("lost_samples_live"):
        live = policy
    views_path = root / "awareness.csv"
    try:
        views = read_table(views_path, VIEW_COLUMNS)
        samples = read_run_log(root, "samples")
    except FileNotFoundError as exc:
        raise ScoreError(f"{root}: {exc.filename or exc} missing (a log scoring needs)") from None
    except (KeyError, ValueError) as exc:
        raise ScoreError(f"{root}: a log is malformed ({exc})") from None
    for name in ("observer", "observed", "step", "time_s", "theta"):
        if name not in views:
            raise ScoreError(f"{views_path}: column {name!r} missing")
    return RunRecords(
        root,
        names,
        views,
        {k: samples[k] for k in ("vehicle", "k", "time_s", "abnormal")},
        thresholds,
        str(awareness.get("threshold_rule", "")),
        consecutive,
        live,
    )


def parse_threshold(text: str) -> str | float:
    """A ``--threshold`` value: ``run`` or a number in [0, 1]."""
    if text == RUN_THRESHOLDS:
        return RUN_THRESHOLDS
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1.0:
        raise ScoreError(f"--threshold: expected 'run' or a number in [0, 1], got {text!r}")
    return value


def score_records(
    records: RunRecords,
    *,
    policies: Sequence[str] | None = None,
    thresholds: Sequence[str | float] = (RUN_THRESHOLDS,),
    windows: Sequence[int] = DEFAULT_WINDOWS,
) -> dict[str, Any]:
    """Every pair's detection figures per policy × threshold × window.

    Parameters
    ----------
    records : RunRecords
        From :func:`read_run_records`.
    policies : sequence of str, optional
        Scoring-only lost-sample policies (default all of :data:`LOST_SAMPLE_POLICIES`; a run
        that applied a policy live is scored under it alone).
    thresholds : sequence of ``"run"`` or float
        ``"run"``: the run's own threshold per observed vehicle; a number: that θ for all.
    windows : sequence of int
        Samples scored around the abnormal interval (0: the whole run).

    Returns
    -------
    dict
        ``run``, ``vehicles``, ``live_policy`` and ``rows``: one dict per (policy, threshold,
        window, pair) with ``policy``, ``threshold_rule``, ``window_samples`` and the pair's
        entry of ``summary.json``'s ``detection`` list.
    """
    for window in windows:
        if isinstance(window, bool) or not isinstance(window, int) or window < 0:
            raise ScoreError(f"--window: expected an integer ≥ 0 (0 = whole run), got {window!r}")
    if records.live_policy is not None:
        chosen = [records.live_policy]
        if policies and list(policies) != chosen:
            raise ScoreError(
                f"{records.source}: its observers applied {records.live_policy!r} live; the "
                "records cannot be scored under another lost-sample policy"
            )
    else:
        chosen = list(policies or LOST_SAMPLE_POLICIES)
        for policy in chosen:
            if policy not in LOST_SAMPLE_POLICIES:
                raise ScoreError(
                    f"--policy: expected one of {', '.join(LOST_SAMPLE_POLICIES)}, got {policy!r}"
                )
    live_scoring = records.live_policy is not None and records.live_policy != ZERO_OBSERVATION
    rows: list[dict[str, Any]] = []
    for threshold in thresholds:
        if threshold == RUN_THRESHOLDS:
            per_vehicle = records.thresholds
            rule = records.threshold_rule or RUN_THRESHOLDS
        else:
            per_vehicle = (float(threshold),) * len(records.names)
            rule = str(float(threshold))
        for window in windows:
            for policy in chosen:
                metrics, _ = evaluate_pairs(
                    records.views,
                    records.samples,
                    records.names,
                    per_vehicle,
                    consecutive=records.consecutive,
                    window=window,
                    policy=policy,
                    live=live_scoring,
                )
                for entry in metrics:
                    entry.pop("lost_sample_policies", None)
                    rows.append(
                        {"policy": policy, "threshold_rule": rule, "window_samples": window} | entry
                    )
    return {
        "run": str(records.source),
        "vehicles": list(records.names),
        "live_policy": records.live_policy,
        "detection_samples": records.consecutive,
        "rows": rows,
    }


def free_name(directory: Path, name: str = SCORES_FILE) -> Path:
    """``directory/name``, or the first ``stem-N.suffix`` (N = 2, 3, …) that does not exist."""
    first = directory / name
    if not first.exists():
        return first
    stem, suffix = first.stem, first.suffix
    n = 2
    while (directory / f"{stem}-{n}{suffix}").exists():
        n += 1
    return directory / f"{stem}-{n}{suffix}"


def write_new(path: Path, text: str) -> None:
    """Write ``text`` into a new file ``path`` atomically; an existing file is never replaced.

    The text goes to a temporary file in the same directory, which is then hard-linked to
    ``path`` (``link`` fails if ``path`` exists, so a file created meanwhile is not clobbered).
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.link(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


def score_run(
    run_dir: str | Path,
    out: str | Path | None = None,
    *,
    policies: Sequence[str] | None = None,
    thresholds: Sequence[str | float] = (RUN_THRESHOLDS,),
    windows: Sequence[int] = DEFAULT_WINDOWS,
) -> Path:
    """Re-score ``run_dir`` (see :func:`score_records`) and write the result as JSON.

    Parameters
    ----------
    run_dir : path
        A finished ``cosim run`` directory with awareness on.
    out : path, optional
        The file to write; it must not exist. Default: ``scores.json`` in ``run_dir`` (or the
        first free ``scores-N.json``).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ScoreError
        Bad run directory, option, or an existing ``out``.
    """
    records = read_run_records(run_dir)
    result = score_records(records, policies=policies, thresholds=thresholds, windows=windows)
    target = free_name(records.source) if out is None else Path(out)
    if out is not None and (target.exists() or target.is_symlink()):
        raise ScoreError(f"{target}: exists; cosim score never replaces a file (choose --out)")
    if not target.parent.is_dir():
        raise ScoreError(f"{target.parent}: no such directory (for --out)")
    text = json.dumps(clean(result), indent=2, sort_keys=True, allow_nan=False) + "\n"
    try:
        write_new(target, text)
    except FileExistsError:
        raise ScoreError(f"{target}: created meanwhile by another process; not replaced") from None
    except OSError as exc:
        raise ScoreError(f"{target}: cannot write ({exc.strerror or exc})") from None
    return target


def clean(value: Any) -> Any:
    """JSON-ready: NaN → None, NumPy scalars → Python."""
    if isinstance(value, Mapping):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
