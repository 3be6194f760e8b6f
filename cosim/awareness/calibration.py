"""Calibrate the ``[awareness]`` defaults on a training scenario (normal driving only).

Runs :func:`agents.calibration.calibrate` on the training scenario's own run and on its held-out
normal run (seed + ``awareness.heldout_seed_offset``), with the random streams a run uses, so
the values it prints are those :class:`cosim.config.awareness_section.CalibratedDefaults`
must hold::

    python -m cosim.awareness.calibration scenarios/perimeter_monitoring.toml

It never sees an abnormal run.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

import numpy as np

from agents.abnormality import Aggregate
from agents.calibration import CalibrationReport, Grids, calibrate
from cosim.awareness.models import heldout_scenario, train_config, training_series
from cosim.config.awareness_section import OBSERVABLE
from cosim.config.scenario import Scenario, load_scenario
from cosim.engine.seeds import Purpose, Role, Streams

logger = logging.getLogger(__name__)


def calibrate_scenario(
    training: Scenario, *, grids: Grids | None = None, n_particles: int | None = None
) -> CalibrationReport:
    """Calibrate on ``training`` (its ``[awareness]`` gives columns, offset and particles)."""
    awareness = training.awareness
    heldout = heldout_scenario(training, awareness.heldout_seed_offset)
    columns = [OBSERVABLE.index(c) for c in awareness.observe]
    train_runs = {n: s[:, columns] for n, s in training_series(training).items()}
    held_runs = {n: s[:, columns] for n, s in training_series(heldout).items()}
    names = list(train_runs)
    streams = Streams(training.scenario.seed, Role.TRAINING)
    held_streams = Streams(heldout.scenario.seed, Role.TRAINING)

    def model_rng(v: int) -> np.random.Generator:
        return streams.generator(Purpose.TRAINING, names[v])

    def fit_rng(v: int, count: int) -> np.random.Generator:
        return streams.generator(Purpose.TRAINING, names[v % len(names)], v, count)

    def filter_rng(v: int) -> np.random.Generator:
        return held_streams.generator(Purpose.FILTER, names[v])

    return calibrate(
        train_runs,
        held_runs,
        1.0 / training.traffic.sample_rate_hz,
        train_config(awareness),
        model_rng=model_rng,
        fit_rng=fit_rng,
        filter_rng=filter_rng,
        n_particles=awareness.n_particles if n_particles is None else n_particles,
        aggregate=Aggregate(awareness.aggregate),
        grids=grids,
    )


def report_text(report: CalibrationReport) -> str:
    """The chosen values and every criterion, as plain text."""
    lines = [
        f"state_nodes = {report.state_nodes}",
        f"derivative_nodes = {report.derivative_nodes}",
        f"obs_noise_scale = {report.obs_noise_scale:g}",
        f"jump_probability = {report.jump_probability:g}",
        f"noise_window = {report.noise_window}",
        "",
        f"state-GNG quantisation error per count: {report.state_qe} (knee at {report.state_knee})",
        "median word dwell (samples) per (state, derivative) nodes: "
        + ", ".join(f"{k}: {v:.2f}" for k, v in report.median_dwell_steps.items()),
        "",
        "state deriv scale  eps    held-out ll  mean θ per vehicle  admissible",
    ]
    for p in report.grid:
        thetas = " ".join(f"{t:.3f}" for t in p.mean_theta)
        lines.append(
            f"{p.state_nodes:5d} {p.derivative_nodes:5d} {p.obs_noise_scale:5g} "
            f"{p.jump_probability:6g} {p.log_likelihood:11.4f}  {thetas:18s}  {p.admissible}"
        )
    lines.append("")
    lines.append("noise window  held-out ll  mean θ per vehicle  admissible")
    for p in report.window_grid:
        thetas = " ".join(f"{t:.3f}" for t in p.mean_theta)
        lines.append(f"{p.noise_window:12d} {p.log_likelihood:11.4f}  {thetas:18s}  {p.admissible}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: print the calibrated values of a training scenario."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="training scenario (normal driving)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    report = calibrate_scenario(load_scenario(args.scenario))
    sys.stdout.write(report_text(report) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
