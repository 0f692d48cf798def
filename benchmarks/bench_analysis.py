"""``analyze`` with 1 and 2 workers, and a rerun served from the cache, in one run.

- the demo campaign (the paper's six designs) and a 24-sample campaign (4 designs × 6),
  each analyzed with 1 and with 2 worker processes, pairs alternated, median of ``PAIRS``
  pairs; one untimed run first, so the 1-worker run does not pay the one-time imports
  (issue 13 item 1: ≥ 1.7× on 24 samples, ≥ 1.5× on the demo);
- ``analyze --force`` into the same output with nothing changed against the fresh run of the
  demo campaign (item 2: ≤ 0.15×);
- the share of frame decoding (every frame decoded once with OpenCV in this process);
- the serial fraction of each 2-worker run, which wall-clock pairs cannot show on a machine
  busy with other work: the CPU time of this process (the client: manifest, hashing, the
  design summaries, the outputs) over the CPU time of this process and its workers
  (``getrusage`` ``RUSAGE_SELF`` and ``RUSAGE_CHILDREN``, the pool's processes being reaped
  when ``analyze`` returns), and the speed-up it bounds (Amdahl):
  S(N) ≤ 1 / (s + (1 − s) / N) for a serial fraction s on N workers.

Run: ``python benchmarks/bench_analysis.py``.
"""

from __future__ import annotations

import resource
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from _harness import record
from stretchcap.report import analyze
from stretchcap.virtual_lab import simulate_campaign

PAIRS = 3
DESIGNS_24 = ["standard", "half-length", "half-width", "double-thickness"]


def _cpu() -> tuple[float, float]:
    """CPU time [s] (user + system) of this process and of its reaped children."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def _timed(campaign: Path, out: Path, workers: int) -> tuple[float, float]:
    """Wall time [s] of a fresh run and its serial fraction (client CPU / all CPU)."""
    shutil.rmtree(out, ignore_errors=True)  # a fresh run: no cache
    c0 = _cpu()
    t = time.perf_counter()
    analyze(campaign, out, workers=workers)
    wall = time.perf_counter() - t
    client, workers_cpu = (b - a for a, b in zip(c0, _cpu(), strict=True))
    return wall, client / (client + workers_cpu) if workers > 1 else 1.0


def amdahl(serial: float, n: int) -> float:
    """The largest speed-up on ``n`` workers of a job whose serial fraction is ``serial``."""
    return 1.0 / (serial + (1.0 - serial) / n)


def _speed_up(label: str, campaign: Path, root: Path, pairs: int) -> tuple[float, float]:
    """Median wall ratio 1 worker / 2 workers over ``pairs`` pairs, and the median serial
    fraction of the 2-worker runs."""
    ratios, serials = [], []
    for _ in range(pairs):
        one, _ = _timed(campaign, root / "out1", 1)
        two, serial = _timed(campaign, root / "out2", 2)
        ratios.append(one / two)
        serials.append(serial)
        print(
            f"   {label}: 1 worker {one:.2f} s, 2 workers {two:.2f} s: {one / two:.2f}x; "
            f"serial fraction {serial:.3f} (Amdahl bound {amdahl(serial, 2):.2f}x)"
        )
    return statistics.median(ratios), statistics.median(serials)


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
        fresh, _ = _timed(demo, root / "rerun", 1)
        t = time.perf_counter()
        analyze(demo, root / "rerun", workers=1, force=True)
        rerun = time.perf_counter() - t
        print(f"   demo: {len(frames)} frames, decoding them all once {decode:.2f} s")
        print(f"   demo: fresh {fresh:.2f} s, rerun from the cache {rerun:.2f} s")
        record("analysis: demo rerun (--force, unchanged) / fresh", rerun / fresh, 0.15)
        record("analysis: demo frame decoding / 1-worker analyze", decode / fresh)
        for label, folder, goal in (("24 samples", c24, 1.7), ("demo", demo, 1.5)):
            ratio, serial = _speed_up(label, folder, root, PAIRS)
            record(f"analysis: {label}, 1 worker / 2 workers (median)", ratio, goal, "higher")
            record(f"analysis: {label}, serial fraction of 2 workers (CPU)", serial)
            record(
                f"analysis: {label}, Amdahl bound of 2 workers", amdahl(serial, 2), goal, "higher"
            )


if __name__ == "__main__":
    main()
