"""The ``cosim score`` sub-command's arguments (the CLI itself is :mod:`cosim.cli`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from cosim.awareness.rescore import (
    DEFAULT_WINDOWS,
    RUN_THRESHOLDS,
    ScoreError,
    parse_threshold,
    score_run,
)


def add_score_command(
    sub: argparse._SubParsersAction[argparse.ArgumentParser],
    verbose: argparse.ArgumentParser,
    out_dir: Callable[[str], Path],
) -> None:
    """Add ``cosim score RUN_DIR`` to the sub-commands (``verbose``: the shared ``-v``)."""
    score = sub.add_parser(
        "score",
        help="re-score a finished run's records under every lost-sample policy, threshold "
        "and window, without re-simulating",
        parents=[verbose],
    )
    score.add_argument("run_dir", type=Path, help="a finished cosim run directory")
    score.add_argument(
        "--out", type=out_dir, help="new file to write (default: RUN_DIR/scores.json, or -N)"
    )
    score.add_argument(
        "--policy",
        dest="policies",
        action="append",
        default=[],
        help="hold, drop or zero (repeatable; default: all three)",
    )
    score.add_argument(
        "--threshold",
        dest="thresholds",
        action="append",
        default=[],
        help="'run' (the run's own thresholds) or a θ in [0, 1] (repeatable; default: run)",
    )
    score.add_argument(
        "--window",
        dest="windows",
        action="append",
        default=[],
        metavar="SAMPLES",
        help="samples scored around the abnormal interval, 0 = whole run (repeatable; "
        "default: 0, 806 and 1611)",
    )


def score_from_args(args: argparse.Namespace) -> Path:
    """Run ``cosim score`` for parsed ``args``; the file written (:class:`ScoreError` else)."""
    windows: list[int] = []
    for text in args.windows:
        try:
            windows.append(int(text))
        except ValueError:
            raise ScoreError(f"--window: expected an integer ≥ 0, got {text!r}") from None
    return score_run(
        args.run_dir,
        args.out,
        policies=args.policies or None,
        thresholds=[parse_threshold(t) for t in args.thresholds] or [RUN_THRESHOLDS],
        windows=windows or DEFAULT_WINDOWS,
    )
