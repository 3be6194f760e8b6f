"""The highway validation report: cosim's PDR per 25 m bin against the paper and the model.

Reads ``RESULTS/<configuration>/seed<N>/{distance_bins.csv, cbr.csv}`` (written by
:mod:`cosim.validation.highway_runs`), and writes a Markdown report with, per configuration of
Sepulcre et al. 2022:

* mean and max |ΔPDR| over the bins 0–500 m against the published simulated curve and against
  the analytical model (:func:`cosim.validation.sepulcre_model.model`), pass when mean ≤ 0.03 and
  max ≤ 0.08 against the published curve;
* the loss causes per bin, as fractions of transmitted frames (SEN, RXB + half duplex, PRO, COL),
  beside the model's;
* the CBR (mean over stations and windows) beside the model's (its eq. 35).

Per bin, the PDR of a seed is received / rows (rows = frames transmitted by a sender with the
receiver in the bin; queue drops never reach the air and are counted apart). The interval is a
Student-t 95 % interval of the mean over seeds, clipped to [0, 1].
"""

from __future__ import annotations

import csv
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from cosim.errors import CosimError
from cosim.validation.sepulcre import Curve, HighwayConfig, deviation, load_reference
from cosim.validation.sepulcre_model import ModelResult, model

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
MAX_DISTANCE_M = 500.0
PASS_MEAN = 0.03
PASS_MAX = 0.08
CAUSES = ("sen", "rxb", "pro", "col")


class ResultsError(CosimError):
    """The results directory does not hold the expected runs."""


@dataclass(frozen=True)
class ConfigResult:
    """One configuration over its seeds; per-bin arrays have shape (bins,)."""

    config: HighwayConfig
    seeds: int
    centre_m: FloatArray
    pdr: FloatArray
    pdr_lo: FloatArray
    pdr_hi: FloatArray
    causes: dict[str, FloatArray]
    """Fraction of transmitted frames lost per cause (mean over seeds)."""
    cbr: float
    queue_drops: int


def _read_csv(path: Path) -> dict[str, FloatArray]:
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise ResultsError(f"{path}: cannot read: {exc}") from None
    if not rows:
        raise ResultsError(f"{path}: no rows")
    out: dict[str, FloatArray] = {}
    for key in rows[0]:
        try:
            out[key] = np.array([float(r[key]) for r in rows])
        except ValueError:
            continue
    return out


def t_interval(samples: FloatArray, level: float = 0.95) -> tuple[FloatArray, FloatArray]:
    """Student-t interval of the mean over axis 0 (seeds), clipped to [0, 1]; shape (bins,)."""
    n = samples.shape[0]
    mean = samples.mean(axis=0)
    if n < 2:
        return mean.copy(), mean.copy()
    half = stats.t.ppf(0.5 + level / 2, n - 1) * samples.std(axis=0, ddof=1) / math.sqrt(n)
    return np.clip(mean - half, 0.0, 1.0), np.clip(mean + half, 0.0, 1.0)


def load_config(directory: Path, config: HighwayConfig) -> ConfigResult:
    """Aggregate the seeds of one configuration's directory (``seed*/`` inside)."""
    seeds = sorted(p for p in directory.glob("seed*") if (p / "distance_bins.csv").exists())
    if not seeds:
        raise ResultsError(f"{directory}: no seed*/distance_bins.csv")
    pdrs: list[FloatArray] = []
    causes: dict[str, list[FloatArray]] = {c: [] for c in CAUSES}
    cbrs: list[float] = []
    drops = 0
    centre = np.zeros(0)
    for seed in seeds:
        bins = _read_csv(seed / "distance_bins.csv")
        keep = bins["distance_hi_m"] <= MAX_DISTANCE_M + 1e-9
        centre = 0.5 * (bins["distance_lo_m"][keep] + bins["distance_hi_m"][keep])
        rows = np.maximum(bins["rows"][keep], 1.0)
        pdrs.append(bins["received"][keep] / rows)
        causes["sen"].append(bins["lost_sen"][keep] / rows)
        causes["rxb"].append((bins["lost_rxb"][keep] + bins["lost_half_duplex"][keep]) / rows)
        causes["pro"].append(bins["lost_pro"][keep] / rows)
        causes["col"].append(bins["lost_col"][keep] / rows)
        drops += int(bins["lost_queue_full"].sum())
        cbr_path = seed / "cbr.csv"
        if cbr_path.exists():
            table = _read_csv(cbr_path)
            # per station and window (``cbr``), or per station (``mean`` over its windows)
            cbrs.append(float(np.nanmean(table["cbr"] if "cbr" in table else table["mean"])))
    samples = np.vstack(pdrs)
    lo, hi = t_interval(samples)
    return ConfigResult(
        config,
        len(seeds),
        centre,
        samples.mean(axis=0),
        lo,
        hi,
        {c: np.vstack(v).mean(axis=0) for c, v in causes.items()},
        float(np.mean(cbrs)) if cbrs else math.nan,
        drops,
    )


def load_results(results: Path) -> list[ConfigResult]:
    """Every configuration directory under ``results`` whose name is a study configuration."""
    found = []
    for directory in sorted(p for p in results.iterdir() if p.is_dir()):
        try:
            config = HighwayConfig.parse(directory.name)
        except CosimError:
            continue
        if not any((p / "distance_bins.csv").exists() for p in directory.glob("seed*")):
            logger.warning("%s: no finished run yet, skipped", directory)
            continue
        found.append(load_config(directory, config))
    if not found:
        raise ResultsError(f"{results}: no configuration directories (e.g. 0.12vehm_...)")
    return found


@dataclass(frozen=True)
class Compared:
    """One configuration against the paper and the model."""

    result: ConfigResult
    paper: Curve
    analytical: ModelResult
    vs_paper: tuple[float, float]
    vs_model: tuple[float, float]

    @property
    def passed(self) -> bool:
        """mean |ΔPDR| ≤ 0.03 and max ≤ 0.08 against the published curve."""
        return self.vs_paper[0] <= PASS_MEAN and self.vs_paper[1] <= PASS_MAX


def compare(result: ConfigResult, paper: Curve) -> Compared:
    """Deviations of ``result`` from the published curve and from the analytical model."""
    c = result.config
    analytical = model(
        c.density_per_m, c.beacon_hz, c.tx_power_dbm, c.packet_bytes, c.rate_mbps, result.centre_m
    )
    d_paper = deviation(result.centre_m, result.pdr, paper)
    model_curve = Curve(analytical.distance_m, analytical.pdr)
    d_model = deviation(result.centre_m, result.pdr, model_curve)
    return Compared(
        result,
        paper,
        analytical,
        (d_paper.mean_abs, d_paper.max_abs),
        (d_model.mean_abs, d_model.max_abs),
    )


def _figures(compared: list[Compared], figures: Path) -> list[str]:
    from cosim.validation.highway_figures import cause_figure, cbr_figure, pdr_figure

    figures.mkdir(parents=True, exist_ok=True)
    return [
        pdr_figure(compared, figures / "validation_highway_pdr.png"),
        cause_figure(compared, figures / "validation_highway_causes.png"),
        cbr_figure(compared, figures / "validation_highway_cbr.png"),
    ]


def report_markdown(compared: list[Compared], figure_paths: list[str], notes: str = "") -> str:
    """The Markdown of the report (tables; figures linked by relative path)."""
    n_pass = sum(c.passed for c in compared)
    seeds = sorted({c.result.seeds for c in compared})
    lines = [
        "# Highway validation: Sepulcre et al. 2022",
        "",
        "Generated by `python -m cosim.validation.highway report` from the runs of "
        "`scenarios/highway_validation.toml` (`python -m cosim.validation.highway run`). "
        "cosim's PDR per 25 m bin (received / transmitted frames with the receiver in the bin, "
        f"mean over {'/'.join(map(str, seeds))} seeds) is compared with the published simulated "
        "curve (`shared/reference/data/sepulcre2022_pdr_vs_distance.csv`, interpolated at the bin "
        "centres) and with the paper's analytical model (`cosim/validation/sepulcre_model.py`). "
        f"Pass: mean |ΔPDR| ≤ {PASS_MEAN} and max ≤ {PASS_MAX} against the published curve.",
        "",
        f"**{n_pass} of {len(compared)} configurations pass.**",
        "",
        "| configuration | seeds | vs paper mean | vs paper max | vs model mean | vs model max "
        "| CBR cosim | CBR model | queue drops | pass |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in compared:
        r = c.result
        lines.append(
            f"| `{r.config.name}` | {r.seeds} | {c.vs_paper[0]:.3f} | {c.vs_paper[1]:.3f} | "
            f"{c.vs_model[0]:.3f} | {c.vs_model[1]:.3f} | {r.cbr:.3f} | {c.analytical.cbr:.3f} | "
            f"{r.queue_drops} | {'yes' if c.passed else '**no**'} |"
        )
    lines += ["", notes, "", *(f"![{Path(p).stem}]({p})" for p in figure_paths), ""]
    lines += [
        "## Loss causes per bin",
        "",
        "Fractions of transmitted frames, cosim / model (RXB includes cosim's half-duplex "
        "losses, which the model counts in its receiver-busy term).",
        "",
    ]
    for c in compared:
        r = c.result
        lines += [
            f"### `{r.config.name}`",
            "",
            "| bin (m) | PDR cosim [95 %] | PDR paper | PDR model | SEN | RXB | PRO | COL |",
            "|---|---|---|---|---|---|---|---|",
        ]
        paper_at = c.paper.at(r.centre_m)
        for k, centre in enumerate(r.centre_m):
            if k % 2:
                continue  # every 50 m in the text; the figures have every bin
            cells = " | ".join(
                f"{r.causes[cause][k]:.3f} / {getattr(c.analytical, cause)[k]:.3f}"
                for cause in CAUSES
            )
            lines.append(
                f"| {centre - 12.5:.0f}–{centre + 12.5:.0f} | {r.pdr[k]:.3f} "
                f"[{r.pdr_lo[k]:.3f}, {r.pdr_hi[k]:.3f}] | {paper_at[k]:.3f} | "
                f"{c.analytical.pdr[k]:.3f} | {cells} |"
            )
        lines.append("")
    return "\n".join(lines)


def compare_all(results: Path, papers: dict[HighwayConfig, Curve]) -> list[Compared]:
    """Every configuration under ``results`` that has a published curve, compared."""
    compared = []
    for result in load_results(results):
        paper = papers.get(result.config)
        if paper is None:
            logger.warning("%s: no published curve, skipped", result.config.name)
            continue
        compared.append(compare(result, paper))
    return compared


def beside_markdown(main: list[Compared], label: str, other: list[Compared]) -> str:
    """A table of a variant (another error model, road length, cut-off) beside the main runs."""
    by_name = {c.result.config.name: c for c in main}
    lines = [
        f"## Variant: {label}",
        "",
        "| configuration | seeds | vs paper mean | vs paper max | vs model mean | vs model max "
        "| mean abs. PDR difference to the main runs | max | main runs' 95 % half-width (mean) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in other:
        base = by_name.get(c.result.config.name)
        if base is None:
            diff = "–"
        else:
            d = np.abs(c.result.pdr - base.result.pdr)
            half = float(np.mean(base.result.pdr_hi - base.result.pdr_lo) / 2)
            diff = f"{d.mean():.4f} | {d.max():.4f} | {half:.4f}"
        lines.append(
            f"| `{c.result.config.name}` | {c.result.seeds} | {c.vs_paper[0]:.3f} | "
            f"{c.vs_paper[1]:.3f} | {c.vs_model[0]:.3f} | {c.vs_model[1]:.3f} | {diff} |"
        )
    return "\n".join([*lines, ""])


def write_report(
    results: Path,
    out: Path,
    figures: Path,
    reference: Path,
    beside: tuple[tuple[str, Path], ...] = (),
    notes: str = "",
) -> list[Compared]:
    """Compare every configuration under ``results`` and write ``out`` and its figures.

    ``beside``: (label, results directory) of variants tabulated after the main table;
    ``notes``: Markdown inserted after the main table (discussion of misses, run sizes).
    """
    papers = load_reference(reference)
    compared = compare_all(results, papers)
    paths = _figures(compared, figures)
    rel = [os.path.relpath(Path(p).resolve(), out.parent.resolve()) for p in paths]
    text = report_markdown(compared, rel, notes)
    extra = [beside_markdown(compared, label, compare_all(d, papers)) for label, d in beside]
    head, sep, tail = text.partition("## Loss causes per bin")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(head + "\n".join(extra) + "\n" + sep + tail, encoding="utf-8")
    logger.info("wrote %s (%d configurations)", out, len(compared))
    return compared
