"""The ``cosim`` command: parses arguments, calls the public API, maps typed errors to exit codes.

Exit codes: 0 success, 1 some sweep runs failed (the others are kept), 2 bad input (scenario,
sweep file, override, output directory, model file, executor), 128 + the signal when SIGINT
(130) or SIGTERM (143) stopped the command. Every failure is one line per problem on stderr;
an interrupt is one line saying what was left (``interrupted; nothing written``).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

from cosim.errors import CosimError, Interrupted, ScenarioError

EXIT_OK = 0
EXIT_RUNS_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_SIGNAL_BASE = 128


def out_dir(text: str) -> Path:
    """An output directory argument: any path but an empty one."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a directory path, got an empty one")
    return Path(text)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command.

    ``-v`` is accepted before or after the sub-command (``cosim -v run …``, ``cosim run … -v``).
    """
    from cosim import __version__

    parser = argparse.ArgumentParser(
        prog="cosim", description="Co-simulation of connected vehicles, 802.11p and awareness."
    )
    parser.add_argument("--version", action="version", version=f"cosim {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    # the sub-commands' own -v must not reset a -v given before them: default SUPPRESS
    verbose = argparse.ArgumentParser(add_help=False)
    verbose.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        default=argparse.SUPPRESS,
        help="log progress details",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario and write its results", parents=[verbose])
    run.add_argument("scenario", type=Path, help="scenario TOML file")
    run.add_argument(
        "--out",
        type=out_dir,
        help="results directory (default results/<scenario>/, results/<scenario>-seed<N>/ "
        "with --seed N)",
    )
    run.add_argument("--seed", type=int, help="override scenario.seed")
    add_set_option(run)
    run.add_argument("--force", action="store_true", help="replace existing results in --out")
    run.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (or, off a terminal, progress lines)",
    )

    validate = sub.add_parser(
        "validate",
        help="check a scenario or sweep file without running it",
        parents=[verbose],
    )
    validate.add_argument(
        "scenario",
        type=Path,
        metavar="FILE",
        help="scenario TOML file, or a sweep file (one with a [sweep] table: every expanded "
        "scenario is checked)",
    )
    validate.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of FILE (of the scenario, or of the sweep file: "
        "fixed.scenario.duration_s=10) (repeatable)",
    )

    train = sub.add_parser(
        "train", help="learn every vehicle's DBN from a training scenario", parents=[verbose]
    )
    train.add_argument(
        "scenario", type=Path, help="training scenario TOML (e.g. perimeter monitoring)"
    )
    train.add_argument("--out", type=out_dir, required=True, help="directory for the model files")
    add_set_option(train)
    train.add_argument("--force", action="store_true", help="replace existing models in --out")

    sweep = sub.add_parser(
        "sweep", help="run a grid of scenario overrides over seeds, aggregated", parents=[verbose]
    )
    sweep.add_argument("sweep_file", type=Path, help="sweep TOML file")
    sweep.add_argument(
        "--out", type=out_dir, required=True, help="sweep directory (re-running resumes it)"
    )
    sweep.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default: all cores, at most one per run; 1 = serial)",
    )
    sweep.add_argument(
        "--dask",
        metavar="ADDRESS",
        default=None,
        help="a Dask scheduler tcp://host:8786, or 'local' for a LocalCluster of --workers",
    )
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of the sweep file, e.g. --set sweep.seeds=1 or "
        "--set fixed.scenario.duration_s=10 (repeatable)",
    )

    channels = sub.add_parser(
        "channels",
        help="list the registered channel models, or check a plug-in (--check)",
        parents=[verbose],
    )
    channels.add_argument(
        "--check",
        metavar="MODEL",
        help="check a model ('package.module:Class' or a registered name) and report",
    )
    channels.add_argument(
        "--param",
        dest="params",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a parameter of the checked model, value in TOML syntax (repeatable)",
    )
    channels.add_argument(
        "--stage",
        choices=("path_loss", "shadowing", "fading", "reception", "post_reception"),
        help="the checked model's stage (default: inferred from its methods)",
    )
    add_export_command(sub, verbose)
    from cosim.awareness.score_command import add_score_command

    add_score_command(sub, verbose, out_dir)
    return parser


def parse_params(items: Sequence[str]) -> dict[str, object]:
    """``["k=3", "name=x"]`` → ``{"k": 3, "name": "x"}``: TOML values, bare words as strings."""
    import tomllib

    from channel.errors import ChannelParameterError

    params: dict[str, object] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ChannelParameterError([("--param", f"expected KEY=VALUE, got {item!r}")])
        try:
            value: object = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        params[key.strip()] = value
    return params


def check_channel_command(args: argparse.Namespace) -> int:
    """``cosim channels --check``: print the report; exit 2 when the model fails a check."""
    from channel.checker import check_model

    report = check_model(args.check, parse_params(args.params), args.stage)
    print(report)
    return EXIT_OK if report.ok else EXIT_BAD_INPUT


def add_export_command(
    sub: argparse._SubParsersAction[argparse.ArgumentParser], verbose: argparse.ArgumentParser
) -> None:
    """``cosim export FORMAT RUN_DIR [--out FILE]`` (see :mod:`cosim.export`)."""
    export = sub.add_parser(
        "export", help="write a run's true motion in another tool's format", parents=[verbose]
    )
    export.add_argument("format", choices=("one-movement",), help="one-movement: ONE trace")
    export.add_argument("run_dir", type=Path, help="a run directory with motion.csv")
    export.add_argument("--out", type=out_dir, help="file to write (default: in RUN_DIR)")


def run_export_command(args: argparse.Namespace) -> int:
    """``cosim export``: one file written, its path printed."""
    from cosim.export import export_one_movement

    target = export_one_movement(args.run_dir, args.out)
    print(f"wrote {target}")
    return EXIT_OK


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """``--set key=value`` (repeatable)."""
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set channel.k_factor=0 (repeatable)",
    )


@contextmanager
def interrupts_raise() -> Iterator[None]:
    """While the command runs, SIGINT and SIGTERM raise :class:`Interrupted` in this thread.

    Every ``finally`` then runs as for Ctrl-C: staging directories are removed, pool workers
    stopped. Only the first signal raises; more of them (a second Ctrl-C) are ignored, so the
    clean-up itself is not interrupted half-way. The previous handlers are restored after.
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be set from the main thread
        return
    fired: list[int] = []

    def handler(signum: int, frame: FrameType | None) -> None:
        if fired:
            return
        fired.append(signum)
        raise Interrupted(signum)

    previous = {
        signum: signal.signal(signum, handler) for signum in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cosim`` console script; returns the exit code."""
    with interrupts_raise():
        try:
            return run_command(argv)
        except Interrupted as exc:
            print(f"interrupted; {exc.what or 'nothing written'}", file=sys.stderr)
            return EXIT_SIGNAL_BASE + exc.signum
        except KeyboardInterrupt:  # raised by a handler other than ours
            print("interrupted; nothing written", file=sys.stderr)
            return EXIT_SIGNAL_BASE + signal.SIGINT


def run_command(argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run it, mapping every typed error to one line and an exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed its usage message
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    from agents.vehicle import VehicleConfigError  # imported here: they load highway-env
    from channel.errors import ChannelParameterError

    # what a long step is doing (training, each finished sweep run) is shown without -v
    logging.getLogger("cosim.progress").setLevel(logging.INFO)
    try:
        return dispatch(args)
    except ScenarioError as exc:
        for problem in exc.problems:
            print(f"error: {problem.origin or exc.source}: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (VehicleConfigError, ChannelParameterError) as exc:
        # validation checks these first; this is the net under combinations it cannot foresee
        print(f"error: {getattr(args, 'scenario', '')}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # a file cosim reads or writes, outside the checks above
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def dispatch(args: argparse.Namespace) -> int:
    """Run the chosen sub-command."""
    from channel.errors import ChannelParameterError
    from cosim import api

    if args.command == "channels":
        if args.check is not None:
            return check_channel_command(args)
        if args.params or args.stage:
            raise ChannelParameterError([("--param", "--param and --stage need --check MODEL")])
        print(api.describe_channels())
        return EXIT_OK
    if args.command == "sweep":
        return run_sweep_command(args)
    if args.command == "export":
        return run_export_command(args)
    if args.command == "score":
        from cosim.awareness.score_command import score_from_args

        print(f"wrote {score_from_args(args)}")
        return EXIT_OK
    if args.command == "validate" and api.is_sweep_file(args.scenario):
        print(api.validate_sweep(args.scenario, args.overrides))
        return EXIT_OK
    scenario = api.load_scenario(args.scenario, args.overrides, seed=getattr(args, "seed", None))
    if args.command == "train":
        with reported_interrupt(args.out):
            models = api.train(scenario, args.out, force=args.force)
        print(f"learned {len(models.names)} models ({', '.join(models.names)}) into {args.out}")
        return EXIT_OK
    if args.command == "validate":
        print(f"{args.scenario}: valid ({scenario.name}, seed {scenario.scenario.seed})")
        return EXIT_OK
    out = args.out if args.out is not None else api.default_out_dir(scenario, args.seed)
    with reported_interrupt(out):
        result = api.run(scenario, out, force=args.force, progress=not args.no_progress)
    print(result.report())
    print(f"results written to {out}")
    return EXIT_OK


@contextmanager
def reported_interrupt(out: Path) -> Iterator[None]:
    """Turn an interrupt of a command writing ``out`` into one that says what it left there.

    The results are published in one rename with signals held (``signals_deferred``), so
    ``out`` is either as before or complete; a published ``out`` is a new directory (another
    inode) holding cosim's list of files.
    """
    from cosim.outputs.ownership import MARKER

    def state() -> tuple[int, int] | None:
        try:
            info = out.stat()
        except OSError:
            return None
        return (info.st_dev, info.st_ino) if (out / MARKER).is_file() else None

    before = state()
    try:
        yield
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        after = state()
        published = after is not None and after != before
        what = f"results written to {out}" if published else f"nothing written to {out}"
        raise Interrupted(signum, what) from None


def run_sweep_command(args: argparse.Namespace) -> int:
    """``cosim sweep``: exit 1 when some runs failed (the finished ones are kept)."""
    from cosim.sweep import SweepIncompleteError, run_sweep

    logging.getLogger("distributed").setLevel(logging.WARNING)
    try:
        result = run_sweep(
            args.sweep_file,
            args.out,
            workers=args.workers,
            dask_address=args.dask,
            progress=not args.no_progress and sys.stderr.isatty(),
            overrides=args.overrides,
        )
    except SweepIncompleteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_RUNS_FAILED
    print(result.report())
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
