"""The virtual lab: a 4-design, 24-sample campaign (744 frames), against the floor of merely
PNG-encoding as many noisy frames of the same sizes with cv2.imwrite, in the same run.

Goal (issue 3): the campaign in under 10 s at the default frame size.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from stretchcap.virtual_lab import VIEWS, simulate_campaign

DESIGNS = ["standard", "half-length", "half-width", "double-thickness"]


def _campaign(root: Path, workers: int | None) -> tuple[float, int]:
    t = time.perf_counter()
    out = simulate_campaign(
        root / f"campaign-{workers}", designs=DESIGNS, samples=6, workers=workers
    )
    elapsed = time.perf_counter() - t
    return elapsed, sum(1 for _ in out.rglob("*.png"))


def _png_floor(root: Path, n_frames: int) -> float:
    """Write n_frames noisy 8-bit frames of the two views' sizes: I/O a campaign cannot skip."""
    rng = np.random.default_rng(0)
    images = [
        np.clip(rng.normal(128, 40, size[::-1]), 0, 255).astype(np.uint8)
        for size in (VIEWS["width"]["size"], VIEWS["thickness"]["size"])
    ]
    (root / "floor").mkdir()
    t = time.perf_counter()
    for i in range(n_frames):
        cv2.imwrite(str(root / "floor" / f"{i:04d}.png"), images[i % 2])
    return time.perf_counter() - t


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        serial, n_frames = _campaign(root, 1)
        pooled, _ = _campaign(root, None)
        floor = _png_floor(root, n_frames)
    print(f"   4 designs x 6 samples, {n_frames} frames, {os.cpu_count()} CPUs")
    print(f"   one process:     {serial:6.2f} s  ({serial / floor:5.1f} x the PNG-writing floor)")
    print(f"   process pool:    {pooled:6.2f} s  ({pooled / floor:5.1f} x; goal < 10 s)")
    print(f"   PNG floor alone: {floor:6.2f} s")


if __name__ == "__main__":
    main()
