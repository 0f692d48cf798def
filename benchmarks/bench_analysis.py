"""The demo campaign analyzed with 1 and with 2 workers, and the share of frame decoding.

Issue 5: report the time of `analyze` on the paper's virtual campaign with 1 and 2 worker
processes, and how much of it is decoding frames (every frame decoded once with OpenCV in
this process, the same work the gauges start with) against the rest.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import cv2

from stretchcap.pipeline import analyze
from stretchcap.virtual_lab import simulate_campaign


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        campaign = simulate_campaign(Path(tmp) / "lab", seed=0)
        frames = sorted(Path(campaign).glob("*/frames/*.png"))
        t = time.perf_counter()
        for path in frames:
            cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        decode = time.perf_counter() - t
        times = {}
        for workers in (1, 2):
            t = time.perf_counter()
            analyze(campaign, Path(tmp) / f"out{workers}", workers=workers)
            times[workers] = time.perf_counter() - t
    print(f"{len(frames)} frames; decoding them all once: {decode:.2f} s")
    for workers, seconds in times.items():
        print(
            f"analyze, {workers} worker(s): {seconds:.2f} s (decoding {100 * decode / seconds:.0f} %)"
        )
    print(f"speed-up with 2 workers: {times[1] / times[2]:.2f}x")


if __name__ == "__main__":
    main()
