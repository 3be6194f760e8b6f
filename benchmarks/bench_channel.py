"""Benchmark: channel decisions per second for one frame to N receivers, vectorised vs a loop.

Pipeline per frame: Friis path loss → Rician (K = 3) fading → reception decision, for N
receivers in one vectorised call (``Channel.rx_power_dbm`` + ``Channel.decide``), against a
plain Python loop over the same receivers using the math module. Two loop baselines:

- ``loop``: per receiver, draws its two normals from the same Generator (``rng.standard_normal``
  scalar calls), as a per-link implementation would;
- ``loop*``: the normals are pre-drawn as one array and the loop does only the math (a lower
  bound on any per-receiver loop; the ratio against it is conservative).

The threshold and the SINR (NIST) reception models are both measured. Run from the repository
root: ``python benchmarks/bench_channel.py [--markdown docs/perf/channel.md]``;
``--memory-only [--markdown docs/perf/channel-memory.md]`` runs only the comparison of the
channel with memory (correlated fading + shadowing) against the i.i.d. model, side by side
(:func:`measure_memory`).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from channel.correlated_fading import CorrelatedRicianFading
from channel.fading import RayleighFading, RicianFading
from channel.link import Channel
from channel.nist import snr_for_per_db
from channel.path_loss import SPEED_OF_LIGHT_MPS, FriisPathLoss
from channel.rates import RATES
from channel.reception import SinrReception, ThresholdReception, thermal_noise_dbm
from channel.shadowing import LogNormalShadowing
from cosim.net.link_stages import LinkStages
from cosim.net.links import FadingDraws

F_HZ = 5.9e9
TX_DBM = 20.0
K = 3.0
RATE_MBPS = 6.0
FRAME_BYTES = 74
SIZES = (1, 10, 100, 1000)
BLOCK_FRAMES = 64

# Union-bound spectra (d, c_d) per (b, code rate), for the loop's NIST model.
SPECTRUM_HALF = [
    (10 + 2 * i, c)
    for i, c in enumerate([36, 211, 1404, 11633, 77433, 502690, 3322763, 21292910, 134365911])
]


def loop_psr_qpsk_half(snr: float, n_bits: int) -> float:
    p = 0.5 * math.erfc(math.sqrt(snr / 2.0))
    d = math.sqrt(4.0 * p * (1.0 - p))
    pe = min(1.0, 0.5 * sum(c * d**k for k, c in SPECTRUM_HALF))
    return (1.0 - pe) ** n_bits


class LoopChannel:
    """The same pipeline, one receiver at a time, with the math module."""

    def __init__(self, sinr: bool, rician: bool) -> None:
        lam = SPEED_OF_LIGHT_MPS / F_HZ
        self.g1m_db = 20.0 * math.log10(lam / (4.0 * math.pi))
        self.los = math.sqrt(K / (K + 1.0))
        self.sigma = math.sqrt(0.5 / (K + 1.0))
        self.sens = RATES[RATE_MBPS].sensitivity_dbm
        self.capture_db = snr_for_per_db(RATE_MBPS, FRAME_BYTES)
        self.noise_mw = 10.0 ** (thermal_noise_dbm(290.0, 10e6, 7.0) / 10.0)
        self.sinr = sinr
        self.rician = rician

    def decide_one(self, d: float, x: float, y: float, i_mw: float, u: float) -> int:
        if self.rician:
            re = self.los + self.sigma * x
            im = self.sigma * y
            zeta = re * re + im * im
        else:
            zeta = x  # Rayleigh: x is the Exp(1) power gain itself
        rx = TX_DBM + self.g1m_db - 20.0 * math.log10(d) + 10.0 * math.log10(zeta)
        if rx < self.sens:
            return 1
        if self.sinr:
            p = 10.0 ** (rx / 10.0)
            return 0 if u < loop_psr_qpsk_half(p / (self.noise_mw + i_mw), 8 * FRAME_BYTES) else 3
        if i_mw > 0.0 and rx - 10.0 * math.log10(i_mw) < self.capture_db:
            return 2
        return 0

    def frame(self, d: list[float], i_mw: list[float], rng: np.random.Generator) -> list[int]:
        out = []
        for dj, ij in zip(d, i_mw, strict=True):
            if self.rician:
                x = rng.standard_normal()
                y = rng.standard_normal()
            else:
                x, y = rng.standard_exponential(), 0.0
            u = rng.random() if self.sinr else 0.0
            out.append(self.decide_one(dj, x, y, ij, u))
        return out

    def frame_predrawn(
        self, d: list[float], i_mw: list[float], draws: list[list[float]]
    ) -> list[int]:
        xs, ys, us = draws
        return [self.decide_one(*args) for args in zip(d, xs, ys, i_mw, us, strict=True)]


def per_call_s(fn: Callable[[], object], budget_s: float = 0.6, repeats: int = 7) -> float:
    """Best-of-``repeats`` mean time of one call (s), each repeat running ≈ budget_s / repeats."""
    fn()
    start = time.perf_counter()
    fn()
    once = max(time.perf_counter() - start, 1e-7)
    calls = max(1, int(budget_s / repeats / once))
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def measure_size(channel: Channel, loop: LoopChannel, n: int, rician: bool) -> dict[str, float]:
    """Per-frame times (s) of the vectorised pipeline and both loops for ``n`` receivers."""
    setup = np.random.default_rng(n)
    d = setup.uniform(10.0, 1500.0, n)
    # One receiver in five hears an overlapping frame (−100 … −70 dBm).
    i_mw = np.where(setup.random(n) < 0.2, 10 ** (setup.uniform(-100, -70, n) / 10), 0.0)
    d_list, i_list = d.tolist(), i_mw.tolist()
    rng = np.random.default_rng(0)
    first = rng.standard_normal(n) if rician else rng.standard_exponential(n)
    draws = [first.tolist(), rng.standard_normal(n).tolist(), rng.random(n).tolist()]

    def fading_draws() -> object:
        # drawn for BLOCK_FRAMES frames at once, as the medium pre-draws them (amortised)
        shape = (BLOCK_FRAMES, 2, n) if rician else (BLOCK_FRAMES, n)
        return rng.standard_normal(shape) if rician else rng.standard_exponential(shape)

    predrawn = rng.standard_normal((2, n))
    los_over_sigma = loop.los / loop.sigma
    # ζ P_t G(d) ≥ S  ⟺  ζ/σ² ≥ S / (σ² P_t G(1 m)) · d²  (Friis, α = 2, linear units)
    scale = 10 ** ((loop.sens - TX_DBM - loop.g1m_db) / 10) / loop.sigma**2

    def least_arithmetic() -> object:
        if rician:
            x = predrawn[0] + los_over_sigma
            x *= x
            x += predrawn[1] * predrawn[1]
        else:
            x = predrawn[0]  # stands for the Exp(1) gain ζ (the scale differs; the cost does not)
        d2 = d * d
        d2 *= scale
        return x >= d2

    def vectorised() -> object:
        rx = channel.rx_power_dbm(TX_DBM, d, F_HZ, rng)
        return channel.decide(rx, i_mw, RATE_MBPS, FRAME_BYTES, rng)

    def per_receiver_calls() -> object:
        # The same models through the same API, one receiver per call (a per-link design).
        out = []
        for j in range(n):
            rx = channel.rx_power_dbm(TX_DBM, d[j : j + 1], F_HZ, rng)
            out.append(channel.decide(rx, i_mw[j : j + 1], RATE_MBPS, FRAME_BYTES, rng))
        return out

    return {
        "n": n,
        "vec": per_call_s(vectorised),
        "api": per_call_s(per_receiver_calls),
        # The random numbers alone, per frame: what an implementation drawing this fading from
        # a NumPy Generator pays at best (many frames' worth per call).
        "draws": per_call_s(fading_draws) / BLOCK_FRAMES,
        # The least NumPy work of an exact decision without overlaps: the draws, then the
        # Rician gain |ν + σ(x + iy)|² / σ² and the threshold in linear units (7 operations).
        "floor": per_call_s(fading_draws) / BLOCK_FRAMES + per_call_s(least_arithmetic),
        "loop": per_call_s(lambda: loop.frame(d_list, i_list, rng)),
        "pre": per_call_s(lambda: loop.frame_predrawn(d_list, i_list, draws)),
    }


def measure(sinr: bool, rician: bool = True) -> list[dict[str, float]]:
    reception = SinrReception() if sinr else ThresholdReception()
    fading = RicianFading(k_factor=K) if rician else RayleighFading()
    channel = Channel(FriisPathLoss(), fading, reception)
    loop = LoopChannel(sinr, rician)
    return [measure_size(channel, loop, n, rician) for n in SIZES]


def table(title: str, rows: list[dict[str, float]]) -> str:
    lines = [
        f"**{title}**",
        "",
        "| N | vectorised (µs/frame) | decisions/s vectorised | loop (µs/frame) | decisions/s loop "
        "| loop* (µs/frame) | speed-up vs loop | speed-up vs loop* | fading draws alone (µs) "
        "| floor (µs) | per-receiver calls (µs/frame) | speed-up vs per-receiver calls |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        n = r["n"]
        lines.append(
            f"| {n:.0f} | {r['vec'] * 1e6:.1f} | {n / r['vec']:,.0f} | {r['loop'] * 1e6:.1f} "
            f"| {n / r['loop']:,.0f} | {r['pre'] * 1e6:.1f} | {r['loop'] / r['vec']:.1f}× "
            f"| {r['pre'] / r['vec']:.1f}× | {r['draws'] * 1e6:.1f} | {r['floor'] * 1e6:.1f} "
            f"| {r['api'] * 1e6:.1f} | {r['api'] / r['vec']:.1f}× |"
        )
    return "\n".join(lines)


INTRO = """## Channel: reception decisions per second (`benchmarks/bench_channel.py`)

One frame to N receivers: Friis path loss → fading → reception decision, 6 Mbps, 74 B, one
receiver in five with an overlapping frame. *Vectorised* is `Channel.rx_power_dbm` +
`Channel.decide` (one call each per frame); *loop* is the same pipeline per receiver with the
math module, drawing its fading from the same Generator one scalar at a time; *loop\\** is the
loop with all random numbers pre-drawn as one array (only the arithmetic is looped: the fastest
any per-receiver loop can be). *Fading draws alone* is the cost per frame of the frame's random
numbers (Rician: 2N standard normals; Rayleigh: N exponentials) drawn for 64 frames in one
Generator call, the cheapest way to take them from a NumPy Generator; *floor* adds the least
arithmetic an exact Friis + Rician threshold decision without overlaps needs, in linear units
(Rician: seven array operations, the gain from the normals, d² and the comparison; Rayleigh:
three): the least any NumPy pipeline costs per frame (the SINR rows show it for scale).
*Per-receiver calls* uses the same models through the same API, one receiver per call (what a
per-link design such as a per-receiver analogue-model chain pays); it is shown for scale, the
targets are judged against the math-module loop. Times are per frame, best of 7 repeats."""


def target_lines(rows: list[dict[str, float]]) -> list[str]:
    by_n = {int(r["n"]): r for r in rows}
    r100, r1000 = by_n[100], by_n[1000]
    checks = [
        ("N = 100: speed-up vs loop ≥ 30×", r100["loop"] / r100["vec"], 30.0, "×"),
        ("N = 100: ≥ 3 million decisions/s", 100 / r100["vec"] / 1e6, 3.0, " M/s"),
        ("N = 1000: ≥ 20 million decisions/s", 1000 / r1000["vec"] / 1e6, 20.0, " M/s"),
    ]
    lines = [
        f"- {label}: measured {value:.1f}{unit} — {'met' if value >= goal else 'NOT met'}"
        for label, value, goal, unit in checks
    ]
    fixed_us = by_n[1]["vec"] * 1e6
    slope_ns = (r1000["vec"] - r100["vec"]) / 900 * 1e9
    loop_ns = (r1000["loop"] - r100["loop"]) / 900 * 1e9
    lines += [
        "",
        f"Cost model from these rows: the vectorised call costs ≈ {fixed_us:.0f} µs per frame "
        f"whatever N (about twenty NumPy calls and two Generator calls) plus ≈ {slope_ns:.0f} ns "
        f"per receiver (mostly the two normal draws of the Rician gain); the loop costs "
        f"≈ {loop_ns:.0f} ns per receiver. A 30× ratio at N = 100 would need the whole frame in "
        f"{r100['loop'] / 30 * 1e6:.1f} µs; its 200 standard normals alone (the exact Rician "
        f"gain is a complex Gaussian, drawn from the caller's Generator) cost "
        f"{r100['draws'] * 1e6:.1f} µs per frame even drawn 64 frames at a time, and with "
        f"the least arithmetic of an exact decision a NumPy pipeline needs "
        f"{r100['floor'] * 1e6:.1f} µs ({r100['loop'] / r100['floor']:.0f}× the loop at best), "
        "before the Protocol calls, the dB conversions and the overlap rule. The ratio grows "
        "towards "
        f"{loop_ns / max(slope_ns, 1e-9):.0f}× as N grows.",
    ]
    return lines


MEMORY_N = 100
MEMORY_ROUNDS = 7
"""Rounds of the side-by-side comparison: i.i.d. and with memory alternate (A B A B …)."""


def memory_chunk_calls(n_stations: int) -> int:
    """Calls per timed chunk: one full cycle of block regenerations.

    Both sources draw ``8192 // N`` frames per sender at a time (pre-drawn gains, or the
    counter-based normals of each stage), so with the senders taking turns every block is
    regenerated exactly once per ``N · (8192 // N)`` frames; a chunk of that length counts the
    regenerations at their true rate.
    """
    return n_stations * max(1, 8192 // n_stations)


def chunk_mean_s(fn: Callable[[], object], calls: int) -> float:
    """Mean CPU time of one call (s) over ``calls`` consecutive calls.

    CPU time of this process (``time.process_time``), not wall time: on a shared machine the
    time other processes hold the core would otherwise count, and differently for the two
    sources measured in turn."""
    start = time.process_time()
    for _ in range(calls):
        fn()
    return (time.process_time() - start) / calls


def _memory_setup(label: str, n: int) -> tuple[Callable[[], object], Callable[[], None]]:
    """The row and whole-frame callables of one source (``"iid"`` or ``"mem"``)."""
    import simpy

    from cosim.net.medium import Medium

    setup = np.random.default_rng(1)
    pos0 = setup.uniform(0.0, 800.0, (n, 2))
    speeds = setup.uniform(20.0, 35.0, n)
    env = simpy.Environment()
    pos = [pos0.copy()]
    clock_s = [0.0]
    rngs = [np.random.default_rng(i) for i in range(n)]
    source: FadingDraws | LinkStages = FadingDraws(RicianFading(k_factor=K), rngs, n)
    if label == "mem":
        source = LinkStages(
            CorrelatedRicianFading(k_factor=K), LogNormalShadowing(), rngs,
            [f"v{i}" for i in range(n)], lambda: clock_s[0], F_HZ, 7,
        )  # fmt: skip
        source.on_motion(pos[0], speeds)
    stages = source
    medium = Medium(
        env, lambda: pos[0], FriisPathLoss(), stages, ThresholdReception(), F_HZ,
        np.full(n, TX_DBM), rngs, [np.random.default_rng(i + n) for i in range(n)],
    )  # fmt: skip
    count = [0]

    def move(k: int) -> None:
        if k % 100 == 0:
            pos[0] = pos0 + np.outer(speeds, [clock_s[0], 0.0])
            if isinstance(stages, LinkStages):
                stages.on_motion(pos[0], speeds)

    def row() -> object:
        # the same clock and motion as the frames (run after them: time keeps going forward)
        k = count[0] = count[0] + 1
        clock_s[0] += 1e-3
        move(k)
        return stages.next_row(k % n)

    def frame() -> None:
        k = count[0] = count[0] + 1
        clock_s[0] = env.now
        move(k)
        medium.start_transmission(medium.new_frame(k % n, FRAME_BYTES, RATE_MBPS, None))
        env.run(until=env.now + 1e-3)

    return row, frame


def measure_memory(n_rx: int = MEMORY_N, rounds: int = MEMORY_ROUNDS) -> dict[str, Any]:
    """Per-frame cost (s) of i.i.d. Rician against correlated Rician + shadowing, side by side.

    ``n_rx + 1`` stations 0–800 m apart (all within the cut-off); frames cycle over the senders
    1 ms apart, and the vehicles move every 100 frames (a 0.1 s motion step at 1000 frames/s).
    *medium*: a whole frame through the :class:`~cosim.net.medium.Medium` (start, path loss
    when the vehicles moved, the row, carrier sense, end, the threshold decision), no frame
    log; *row*: the gains' row alone (the medium's ``next_row``), with the same clock and
    motion. After one warm-up chunk each, the two sources alternate chunk by chunk (A B A B …)
    so that a change of the machine's load hits both. Reported: the best round of each source
    (the least disturbed, as in the other tables) and the spread of the round-by-round ratios.
    """
    n = n_rx + 1
    calls = memory_chunk_calls(n)
    fns = {label: _memory_setup(label, n) for label in ("iid", "mem")}
    times: dict[str, list[float]] = {f"{w}_{lab}": [] for w in ("row", "medium") for lab in fns}
    for which, pick in (("medium", 1), ("row", 0)):
        for pair in fns.values():
            chunk_mean_s(pair[pick], calls)  # warm-up: fills the caches and the blocks
        for _ in range(rounds):
            for label, pair in fns.items():
                times[f"{which}_{label}"].append(chunk_mean_s(pair[pick], calls))
    # best of the rounds (as the other tables here): the round least disturbed by other work
    out: dict[str, Any] = {key: float(np.min(v)) for key, v in times.items()}
    for which in ("row", "medium"):
        ratios = np.divide(times[f"{which}_mem"], times[f"{which}_iid"])
        out[f"{which}_ratios"] = ratios.tolist()
    return out


def memory_section(r: dict[str, Any]) -> str:
    ratio_row = r["row_mem"] / r["row_iid"]
    ratio_medium = r["medium_mem"] / r["medium_iid"]
    median = float(np.median(r["medium_ratios"]))
    lo, hi = min(r["medium_ratios"]), max(r["medium_ratios"])
    added = (r["row_mem"] - r["row_iid"]) * 1e6
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return "\n".join(
        [
            f"**Channels with memory, N = {MEMORY_N} receivers per frame** (`measure_memory`; "
            f"CPU time per frame, best of {len(r['medium_ratios'])} alternating rounds; "
            f"load average {load:.1f} at the end)",
            "",
            "| per frame | i.i.d. Rician K=3 (µs) | correlated Rician K=3 + log-normal "
            "shadowing (µs) | ratio |",
            "|---|---:|---:|---:|",
            f"| gains' row alone (`next_row`) | {r['row_iid'] * 1e6:.1f} "
            f"| {r['row_mem'] * 1e6:.1f} | {ratio_row:.1f}× |",
            f"| whole frame through the medium | {r['medium_iid'] * 1e6:.1f} "
            f"| {r['medium_mem'] * 1e6:.1f} | {ratio_medium:.2f}× |",
            "",
            f"Target ≤ 2× the i.i.d. model per frame: {ratio_medium:.2f}× through the medium "
            f"(round by round {lo:.2f}–{hi:.2f}×, median {median:.2f}×) — "
            f"{'met' if ratio_medium <= 2.0 else 'NOT met'}. "
            f"The row alone costs {added:.0f} µs more: the i.i.d. row is a view into gains "
            "pre-drawn 81 frames at a time, while the correlated row evaluates the Bessel "
            "functions, the conditional step and the LOS phase of every link at the frame's own "
            "lag, the shadowing update, and the counter-based draws of both stages (a SplitMix64 "
            "hash per draw, 81 frames at a time per sender).",
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--markdown", type=Path, help="also write the section to this file")
    parser.add_argument(
        "--memory-only", action="store_true", help="only the channels-with-memory comparison"
    )
    args = parser.parse_args()
    if args.memory_only:
        section = memory_section(measure_memory())
        note = f"_{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}._"
        sys.stdout.write(section + "\n")
        if args.markdown:
            args.markdown.parent.mkdir(parents=True, exist_ok=True)
            args.markdown.write_text(f"{section}\n\n{note}\n", encoding="utf-8")
        return
    rician_rows = measure(sinr=False)
    threshold = table("Friis → Rician K=3 → threshold", rician_rows)
    rayleigh = table("Friis → Rayleigh → threshold", measure(sinr=False, rician=False))
    sinr = table("Friis → Rician K=3 → SINR + NIST", measure(sinr=True))
    machine = (
        f"Python {platform.python_version()}, NumPy {np.__version__}, {platform.machine()}, "
        f"{os.cpu_count()} CPUs"
    )
    heading = "Targets (threshold model, Rician K = 3):"
    targets = "\n".join([heading, "", *target_lines(rician_rows)])
    note = f"_{machine}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}._"
    memory = memory_section(measure_memory())
    report = "\n\n".join([INTRO, threshold, rayleigh, sinr, targets, memory, note])
    sys.stdout.write(report + "\n")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(report + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
