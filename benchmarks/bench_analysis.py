"""``analyze`` with 1 and 2 workers, and a rerun served from the cache, in one run.

- the demo campaign (the paper's six designs) and a 24-sample campaign (4 designs × 6),
  each analyzed with 1 and with 2 worker processes, pairs alternated, median of ``PAIRS``
  pairs; one untimed run first, so the 1-worker run does not pay the one-time imports
  (issue 13 item 1: ≥ 1.7× on 24 samples, ≥ 1.5× on the demo);
- ``analyze --force`` into the same output with nothing changed against the fresh run of the
  demo campaign (item 2: ≤ 0.15×);
- the share of frame decoding (every frame decoded once with OpenCV in this process).

Run: ``python benchmarks/bench_analysis.py``.
"""

from __future__ import annotations

import shutil
import statistics
import tempfile
import time
from pathlib import Path

from _harness import record
from stretchcap.pipeline import analyze
from stretchcap.virtual_lab import simulate_campaign

PAIRS = 3
DESIGNS_24 = ["standard", "half-length", "half-width", "double-thickness"]


def _timed(campaign: Path, out: Path, workers: int) -> float:
    shutil.rmtree(out, ignore_errors=True)  # a fresh run: no cache
    t = time.perf_counter()
    analyze(campaign, out, workers=workers)
    return time.perf_counter() - t


def _speed_up(label: str, campaign: Path, root: Path, pairs: int) -> None:
    ratios = []
    for _ in range(pairs):
        one = _timed(campaign, root / "out1", 1)
        two = _timed(campaign, root / "out2", 2)
        ratios.append(one / two)
        print(f"   {label}: 1 worker {one:.2f} s, 2 workers {two:.2f} s: {one / two:.2f}x")
    return statistics.median(ratios)


def main() -> None:
    import cv2

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        demo = simulate_campaign(root / "demo", seed=0)
        c24 = simulate_campaign(root / "c24", designs=DESIGNS_24, samples=6, seed=1)
        frames = sorted(demo.glob("*/frames/*.png"))
        t = time.perf_counter()
        for path in frames:
            cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        decode = time.perf_counter() - t
        analyze(demo, root / "warm-up", workers=1)  # one-time imports, untimed
        fresh = _timed(demo, root / "rerun", 1)
        t = time.perf_counter()
        analyze(demo, root / "rerun", workers=1, force=True)
        rerun = time.perf_counter() - t
        print(f"   demo: {len(frames)} frames, decoding them all once {decode:.2f} s")
        print(f"   demo: fresh {fresh:.2f} s, rerun from the cache {rerun:.2f} s")
        record("analysis: demo rerun (--force, unchanged) / fresh", rerun / fresh, 0.15)
        record("analysis: demo frame decoding / 1-worker analyze", decode / fresh)
        r24 = _speed_up("24 samples", c24, root, PAIRS)
        record("analysis: 24 samples, 1 worker / 2 workers (median)", r24, 1.7, "higher")
        rdemo = _speed_up("demo", demo, root, PAIRS)
        record("analysis: demo, 1 worker / 2 workers (median)", rdemo, 1.5, "higher")


if __name__ == "__main__":
    main()
