"""Acquisition with the virtual rig, in real time (speed-up 1) on this machine.

Figures:
- sustained LCR readings through ``acquire`` with SHORT integration at 400 Hz and 1 kHz,
  against the meter's rate (1 / :data:`stretchcap.paper.LCR_MEASUREMENT_TIME`), with the
  time-stamp jitter (standard deviation and largest deviation of the intervals);
- 8-bit 2448 × 2048 frames from a pre-rendered set (rendering not timed) at 10 fps through
  the writer thread: frames written, frames dropped; the same for 16-bit frames;
- ``live``: latency per reading (reading's arrival → its record, strain with its 95 % band).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from stretchcap import io, paper  # noqa: E402
from stretchcap.acquire import acquire, live  # noqa: E402
from stretchcap.calibration import CalibratedModel  # noqa: E402
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, PoissonCurve  # noqa: E402
from stretchcap.virtual_lab.rig import VirtualRig  # noqa: E402

SECONDS = 4.0


def lcr_rate(tmp: Path, frequency: float) -> None:
    rig = VirtualRig("half-thickness", 1)  # a prediction-only design: no camera
    rig.lcr.configure(frequency=frequency)
    acquire(tmp / f"lcr-{frequency:g}", "s-1", "half-thickness", rig=rig, duration_s=SECONDS)
    t = io.read_e4980(tmp / f"lcr-{frequency:g}" / "s-1" / "lcr.csv")[0]["time_s"].to_numpy()
    dt = np.diff(t)
    period = paper.LCR_MEASUREMENT_TIME[("SHORT", frequency)]
    print(
        f"LCR SHORT {frequency:6g} Hz: {1 / dt.mean():6.1f} readings/s (meter: {1 / period:.1f}/s), "
        f"jitter sd {1e3 * dt.std():.2f} ms, largest {1e3 * np.abs(dt - period).max():.2f} ms"
    )


def frames(tmp: Path, depth: int) -> None:
    base = VirtualRig("standard", 1)
    assert base.camera is not None
    rendered = [base.camera.grab().image for _ in range(4)]
    images = [cv2.resize(im, (2448, 2048), interpolation=cv2.INTER_LINEAR) for im in rendered]
    if depth == 16:
        images = [im.astype(np.uint16) * 257 for im in images]
    rig = VirtualRig("standard", 1, images=images)
    r = acquire(tmp / f"frames-{depth}", "s-1", "standard", rig=rig, duration_s=SECONDS,
                frame_interval_s=0.1)  # fmt: skip
    planned = int(SECONDS / 0.1)
    print(
        f"{depth:2d}-bit 2448x2048 at 10 fps for {SECONDS:g} s: {r.frames} written, "
        f"{r.dropped} dropped of ~{planned} ({r.frames / SECONDS:.1f} fps on disk)"
    )


def live_latency(tmp: Path) -> None:
    cov = np.diag([1e-4, 4e-5])
    nu_w = PoissonCurve(PAPER_NU_W.coefficients, covariance=cov, strain_range=(0, 1.5))
    nu_t = PoissonCurve(PAPER_NU_T.coefficients, covariance=cov, strain_range=(0, 1.5))
    model = CalibratedModel.from_fit(
        "standard", "empirical", 65e-12, {"nu_w": nu_w, "nu_t": nu_t}, (0.0, 1.5)
    )
    for band, n in ((True, 30), (False, 300)):
        rig = VirtualRig("standard", 1, speed_up=1000)
        lat = np.array([r.latency_s for r in live(model, rig.lcr, rig.clock, count=n, band=band)])
        what = "with the 95 % band (covariance draws)" if band else "strain only (--no-band)"
        print(
            f"live latency per reading, {what}: median {1e3 * np.median(lat):.3f} ms, "
            f"99th percentile {1e3 * np.percentile(lat, 99):.3f} ms ({n} readings)"
        )


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for f in (400.0, 1000.0):
            lcr_rate(tmp, f)
        frames(tmp, 8)
        frames(tmp, 16)
        live_latency(tmp)


if __name__ == "__main__":
    main()
