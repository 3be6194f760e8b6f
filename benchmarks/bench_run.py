"""Wall time of whole `cosim run` invocations, as a user types them (process start included).

    python benchmarks/bench_run.py [--repeat 3] [--markdown docs/perf/run.md]

Cases, each with a fresh output directory:
- emergency_stop without awareness (motion + sensing + 802.11p + channel + outputs);
- emergency_stop end to end, cold: models learned from perimeter_monitoring (empty cache);
- emergency_stop end to end, warm: models from the cache of the cold run.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "emergency_stop.toml"


def cosim_run(out: Path, *overrides: str) -> float:
    """Run `python -m cosim.cli run` once; return its wall time (s)."""
    argv = [
        sys.executable,
        "-m",
        "cosim.cli",
        "run",
        str(SCENARIO),
        "--out",
        str(out),
        "--no-progress",
    ]
    for item in overrides:
        argv += ["--set", item]
    start = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()
    rows: list[tuple[str, list[float], float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        plain = [
            cosim_run(base / f"plain{i}", "awareness.enabled=false") for i in range(args.repeat)
        ]
        rows.append(("emergency_stop, no awareness (motion + network)", plain, 10.0))
        cold, warm = [], []
        for i in range(args.repeat):
            cache = base / f"cache{i}"
            cold.append(cosim_run(base / f"cold{i}", f"awareness.cache_dir={cache}"))
            warm.append(cosim_run(base / f"warm{i}", f"awareness.cache_dir={cache}"))
            shutil.rmtree(cache)
        rows.append(("emergency_stop end to end, models learned (cold cache)", cold, 30.0))
        rows.append(("emergency_stop end to end, models from cache", warm, 15.0))
    lines = [
        "## Whole runs (`benchmarks/bench_run.py`)",
        "",
        f"`cosim run scenarios/emergency_stop.toml` as a subprocess, {args.repeat} repeats each "
        "(180 s simulated, 2 vehicles, 2 × 2 MJPFs of 200 particles when awareness is on).",
        "",
        "| case | median wall (s) | min (s) | target (s) | met |",
        "|---|---|---|---|---|",
    ]
    for name, times, target in rows:
        median = statistics.median(times)
        lines.append(
            f"| {name} | {median:.2f} | {min(times):.2f} | ≤ {target:g} | "
            f"{'yes' if median <= target else 'no'} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        args.markdown.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
