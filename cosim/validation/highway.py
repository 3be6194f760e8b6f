"""Highway validation against Sepulcre et al. 2022: run the sweep, write the report.

    python -m cosim.validation.highway run scenarios/highway_validation.toml --out RESULTS
        [--workers 2] [--set sweep.seeds=2 --set fixed.scenario.duration_s=2]
    python -m cosim.validation.highway report RESULTS --write docs/validation-highway.md
        [--figures docs/figures]

The report compares, per configuration and 25 m bin, cosim's PDR (mean over seeds and a
Student-t 95 % interval over seeds) with the published simulated curve and with the analytical
model (:mod:`cosim.validation.sepulcre_model`), the loss causes per bin beside the model's, and
the CBR beside the model's (see :mod:`cosim.validation.highway_report`).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from cosim.errors import CosimError

logger = logging.getLogger(__name__)

REFERENCE = (
    Path(__file__).resolve().parents[3] / "shared/reference/data/sepulcre2022_pdr_vs_distance.csv"
)
"""Default reference file (``shared/`` beside the checkout)."""


def build_parser() -> argparse.ArgumentParser:
    """The command line of the validation."""
    parser = argparse.ArgumentParser(prog="python -m cosim.validation.highway", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run every configuration × seed of the sweep file")
    run.add_argument("sweep_file", type=Path)
    run.add_argument("--out", type=Path, required=True)
    run.add_argument("--workers", type=int, default=1)
    run.add_argument("--dask", default=None, help="tcp://host:8786, or 'local'")
    run.add_argument("--only", action="append", default=[], metavar="CONFIGURATION")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    report = sub.add_parser("report", help="compare the runs with the paper and the model")
    report.add_argument("results", type=Path)
    report.add_argument("--write", type=Path, required=True, help="the Markdown report")
    report.add_argument("--figures", type=Path, default=None, help="default: beside --write")
    report.add_argument("--reference", type=Path, default=REFERENCE)
    report.add_argument(
        "--beside",
        action="append",
        default=[],
        metavar="LABEL=DIR",
        help="a variant's results tabulated beside the main ones (repeatable)",
    )
    report.add_argument(
        "--notes", type=Path, default=None, help="Markdown inserted after the table"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 on bad input, one line)."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    try:
        if args.command == "run":
            from cosim.validation.highway_runs import run_all

            run_all(
                args.sweep_file,
                args.out,
                workers=args.workers,
                dask_address=args.dask,
                overrides=tuple(args.overrides),
                only=tuple(args.only),
            )
            return 0
        from cosim.validation.highway_report import write_report

        figures = args.figures or args.write.parent / "figures"
        beside = []
        for item in args.beside:
            label, sep, directory = item.partition("=")
            if not sep:
                raise CosimError(f"--beside {item!r}: expected LABEL=DIR")
            beside.append((label, Path(directory)))
        notes = args.notes.read_text(encoding="utf-8") if args.notes else ""
        write_report(args.results, args.write, figures, args.reference, tuple(beside), notes)
        return 0
    except CosimError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
