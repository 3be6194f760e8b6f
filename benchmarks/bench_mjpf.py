"""Benchmark: MJPF particle-steps per second, vectorised vs a per-particle Python loop.

Run from the repository root: ``python benchmarks/bench_mjpf.py``. Prints Markdown tables.
The model is trained on the tests' synthetic 4-lap run; filtering runs on a held-out lap with
every observation present (full work per step: transition sampling, prediction, Joseph update,
weights, θ, discrete abnormality, resampling when needed).

The loop reference does the same work per particle with numpy on small arrays (one 2d × 2d
Kalman filter per particle, as a textbook MJPF would), drawing from the same kind of rng stream.
Both run side by side in one process; figures are the best of the repeats.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.abnormality import hellinger_distance, symmetric_kl
from agents.mjpf import MJPF, MJPFConfig, PositionNoise, systematic_resample
from tests.agents.learning.synthetic import standard_scenario

REPEATS = 3


class LoopFilter:
    """Per-particle MJPF: the straightforward implementation the vectorised one replaces."""

    def __init__(self, filt: MJPF) -> None:
        m = filt.model
        d = m.n_columns
        self.filt, self.model, self.d, self.n = filt, m, d, filt.n_particles
        self.rng = filt.rng
        self.q = filt.process_cov
        self.r = filt.obs_cov
        self.a = np.zeros((2 * d, 2 * d))
        self.a[:d, :d] = np.eye(d)
        self.b = np.vstack([np.eye(d) * m.dt_s, np.eye(d)])
        self.h = np.hstack([np.eye(d), np.zeros((d, d))])
        self.row_cdf = []
        self.row_cols = []
        for w in range(m.n_words):
            nz = np.flatnonzero(m.transition[w])
            cdf = np.cumsum(m.transition[w, nz])
            cdf[-1] = 1.0
            self.row_cols.append(nz)
            self.row_cdf.append(cdf)
        self.words = [int(w) for w in filt.words]
        self.means = [x.copy() for x in filt.means]
        p0 = np.eye(2 * d)
        p0[:d, :d] = filt.obs_cov
        self.covs = [p0.copy() for _ in range(self.n)]
        self.w = np.full(self.n, 1.0 / self.n)

    def step(self, z: np.ndarray) -> float:
        m, d, n = self.model, self.d, self.n
        zn = (z - m.bounds_low) / m.bounds_span
        u = self.rng.random(n)
        log_w = np.log(self.w)
        thetas = np.empty(n)
        new_words = np.empty(n, dtype=np.int64)
        for i in range(n):
            wi = self.words[i]
            j = min(
                int(np.searchsorted(self.row_cdf[wi], u[i], side="right")),
                len(self.row_cols[wi]) - 1,
            )
            w_new = int(self.row_cols[wi][j])
            new_words[i] = w_new
            mu = self.a @ self.means[i] + self.b @ m.word_control[w_new]
            p = self.a @ self.covs[i] @ self.a.T + self.q[w_new]
            s = self.h @ p @ self.h.T + self.r
            k = np.linalg.solve(s, self.h @ p).T
            y = zn - self.h @ mu
            i_kh = np.eye(2 * d) - k @ self.h
            self.means[i] = mu + k @ y
            self.covs[i] = i_kh @ p @ i_kh.T + k @ self.r @ k.T
            _, logdet = np.linalg.slogdet(s)
            log_w[i] += -0.5 * (y @ np.linalg.solve(s, y) + logdet + d * np.log(2 * np.pi))
            thetas[i] = hellinger_distance(self.h @ mu, self.h @ p @ self.h.T, zn, self.r)
        theta = float(self.w @ thetas)
        predicted_words = np.bincount(new_words, weights=self.w, minlength=m.n_words).astype(float)
        support = self.filt._normalise_log(self.filt._word_log_support(zn))
        symmetric_kl(predicted_words, support)
        w = np.exp(log_w - log_w.max())
        w /= w.sum()
        if 1.0 / np.sum(w**2) < 0.5 * n:
            idx = systematic_resample(w, self.rng)
            self.means = [self.means[j].copy() for j in idx]
            self.covs = [self.covs[j].copy() for j in idx]
            new_words = new_words[idx]
            w = np.full(n, 1.0 / n)
        self.words = [int(x) for x in new_words]
        self.w = w
        return theta


def _vectorised_rate(model: object, obs: np.ndarray, n: int, cfg: MJPFConfig) -> float:
    best = np.inf
    for rep in range(REPEATS):
        f = MJPF(model, n, np.random.default_rng(rep), cfg)  # type: ignore[arg-type]
        f.step(obs[0])
        t0 = time.perf_counter()
        for z in obs[1:]:
            f.step(z)
        best = min(best, (time.perf_counter() - t0) / (obs.shape[0] - 1))
    return best


def _loop_rate(model: object, obs: np.ndarray, n: int, steps: int) -> float:
    best = np.inf
    for rep in range(REPEATS):
        f = MJPF(model, n, np.random.default_rng(rep))  # type: ignore[arg-type]
        f.step(obs[0])
        loop = LoopFilter(f)
        t0 = time.perf_counter()
        for z in obs[1 : steps + 1]:
            loop.step(z)
        best = min(best, (time.perf_counter() - t0) / steps)
    return best


def main() -> None:
    sc = standard_scenario()
    obs = sc.normal_lap.observations
    print(f"## MJPF: particle-steps per second ({sc.model.n_words} words, d = 4)")
    print()
    print("Per-step time on a held-out lap, best of", REPEATS, "repeats. Default config")
    print("(pooled position noise); *per-word Q* is `PositionNoise.WORD` (exact sharing per")
    print("distinct word history). The loop does the same work one particle at a time.")
    print()
    print(
        "| particles | vectorised (µs/step) | particle-steps/s | per-word Q (µs/step) |"
        " loop (µs/step) | loop particle-steps/s | speed-up vs loop |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n in (100, 1000, 10_000):
        vec = _vectorised_rate(sc.model, obs, n, MJPFConfig())
        word = _vectorised_rate(
            sc.model, obs[:200], n, MJPFConfig(position_noise=PositionNoise.WORD)
        )
        loop_steps = max(3, min(60, 20_000 // n))
        loop = _loop_rate(sc.model, obs, n, loop_steps)
        print(
            f"| {n} | {vec * 1e6:,.0f} | {n / vec:,.0f} | {word * 1e6:,.0f} | {loop * 1e6:,.0f} |"
            f" {n / loop:,.0f} | {loop / vec:,.0f}× |"
        )
    print()
    print("Single-step latency at small particle counts (vectorised, default config):")
    print()
    print("| particles | µs/step |")
    print("|---:|---:|")
    for n in (50, 100, 150, 200):
        print(f"| {n} | {_vectorised_rate(sc.model, obs, n, MJPFConfig()) * 1e6:,.0f} |")


if __name__ == "__main__":
    main()
