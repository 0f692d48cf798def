"""``analyze`` at scale: ≥ 100 virtual samples on the local pool of 2 and on a Dask
``LocalCluster`` of 2 worker processes, the cost split, and the projection to a campaign of
1000 samples × 150 camera-size frames (issue 13 item 7).

Measured in one run, on this machine (2 cores; the only machine there is, so N workers is
a model, not a measurement):

- the pool run: wall time, the client's CPU time (``RUSAGE_SELF``: manifest, cache look-ups,
  the outputs) and the workers' (``RUSAGE_CHILDREN``: hashing, samples, design summaries,
  figures), so the serial fraction and the per-sample worker cost;
- hashing alone (:func:`~stretchcap.pipeline.runner.hash_inputs` of every sample here) and
  SHA-256's throughput on one buffer;
- one camera-size frame (2448 × 2048, 8-bit PNG) and one of the campaign's small frames:
  decoded (``cv2.imread``) and gauged (:func:`stretchcap.imaging.measure_width`);
- the same campaign on the ``LocalCluster`` (skipped with the reason without the ``dask``
  extra): its wall time against the pool's (goal ≤ 1.2: shipping manifest entries, not
  data, costs little).

The projection (printed with its terms): a sample costs its fixed part ``a`` (the per-sample
worker CPU less its frames) plus ``F`` frames × (decode + gauge + hash of one frame); the
client's part grows with the samples (taken proportional: an upper bound, some of it is
fixed). On N workers::

    T(N) ≈ C + n (a + F (g + h)) / N

Run: ``python benchmarks/bench_scale.py [SAMPLES_PER_DESIGN]`` (default 26: 104 samples).
"""

from __future__ import annotations

import hashlib
import importlib
import resource
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from _harness import optional, record

DESIGNS = ["standard", "half-length", "half-width", "double-thickness"]
PER_DESIGN = 26
FRAME_SCALE = 0.25  # small frames: the frame cost is measured apart, at camera size
CAMERA = (2048, 2448)  # rows × columns
PX_PER_MM = 12.0
TARGET_SAMPLES, TARGET_FRAMES = 1000, 150
CLUSTER = (2, 8, 32, 128)


def quick() -> None:
    """Only whether the Dask part could run here."""
    if optional("distributed", "scale: Dask LocalCluster") is not None:
        print("   Dask LocalCluster: not part of --quick")


def _cpu() -> tuple[float, float]:
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def _best(func: object, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.process_time()
        func()  # type: ignore[operator]
        best = min(best, time.process_time() - t)
    return best


def frame_cost(path: Path) -> float:
    """CPU time [s] to decode and gauge one frame (best of 3; SciPy's import paid before)."""
    from stretchcap.imaging import measure_width

    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    measure_width(image, PX_PER_MM)
    return _best(lambda: measure_width(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), PX_PER_MM))


def camera_frame(path: Path) -> int:
    """Write one camera-size frame (bench_imaging's strip) as PNG; its size [bytes]."""
    from bench_imaging import write_frame

    write_frame(str(path), 0, 8)
    return path.stat().st_size


def sha256_rate() -> float:
    """SHA-256 throughput [bytes/s] on a 64 MiB buffer."""
    data = np.random.default_rng(0).integers(0, 256, 64 << 20, dtype=np.uint8).tobytes()
    return len(data) / _best(lambda: hashlib.sha256(data).digest())


def _pool_run(lab: Path, out: Path) -> tuple[float, float, float]:
    """Wall, client CPU and workers' CPU [s] of ``analyze --workers 2``."""
    from stretchcap.report import analyze

    c0 = _cpu()
    t = time.perf_counter()
    analyze(lab, out, workers=2)
    wall = time.perf_counter() - t
    client, workers = (b - a for a, b in zip(c0, _cpu(), strict=True))
    return wall, client, workers


def _hashing(lab: Path) -> tuple[float, int, int]:
    """CPU time [s] of hashing every sample here, the bytes hashed and the frames."""
    from stretchcap.io import read_manifest
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import hash_inputs, sample_files

    campaign, _ = read_manifest(lab)
    settings = AnalysisSettings()
    files = [f for s in campaign.samples for f in sample_files(s)]
    frames = sum(1 for f in files if f.suffix.lower() in (".png", ".tif", ".tiff"))
    t = time.process_time()
    for s in campaign.samples:
        hash_inputs(s, campaign.designs[s.design], settings)
    return time.process_time() - t, sum(f.stat().st_size for f in files), frames


def projection(n: int, frames: int, client: float, workers: float, small: float,
               camera: float, camera_bytes: int, rate: float) -> dict[str, float]:  # fmt: skip
    """The cost model's terms and T(N) [s] for the target campaign (module docstring)."""
    a = max(workers / n - frames / n * small, 0.0)  # a sample less its frames [s]
    g, h = camera, camera_bytes / rate
    c = client / n * TARGET_SAMPLES
    per_sample = a + TARGET_FRAMES * (g + h)
    terms = {"a": a, "g": g, "h": h, "C": c, "per_sample": per_sample}
    for k in CLUSTER:
        terms[f"T({k})"] = c + TARGET_SAMPLES * per_sample / k
    return terms


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    per_design = int(args[0]) if args and args[0].isdigit() else PER_DESIGN
    from stretchcap.virtual_lab import simulate_campaign

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        lab = simulate_campaign(
            root / "lab", designs=DESIGNS, samples=per_design, frame_scale=FRAME_SCALE
        )
        n = len(DESIGNS) * per_design
        hash_cpu, hashed, frames = _hashing(lab)
        small = frame_cost(next(lab.glob("*/frames/*.png")))
        camera_bytes = camera_frame(root / "camera.png")
        camera = frame_cost(root / "camera.png")
        rate = sha256_rate()
        wall, client, workers = _pool_run(lab, root / "pool")
        serial = client / (client + workers)
        print(
            f"   {n} samples, {frames} frames ({hashed / 1e6:.0f} MB): pool of 2 {wall:.1f} s; "
            f"client CPU {client:.2f} s, workers' CPU {workers:.1f} s "
            f"({workers / n:.3f} s a sample): serial fraction {serial:.3f}"
        )
        print(
            f"   hashing every input here {hash_cpu:.2f} s ({hashed / hash_cpu / 1e6:.0f} MB/s "
            f"with file reads; SHA-256 alone {rate / 1e6:.0f} MB/s); one frame decoded and "
            f"gauged: campaign's {small * 1e3:.1f} ms, camera-size {camera * 1e3:.0f} ms "
            f"({camera_bytes / 1e6:.1f} MB PNG)"
        )
        record(f"scale: {n} samples, serial fraction of the pool of 2 (CPU)", serial)
        t = projection(n, frames, client, workers, small, camera, camera_bytes, rate)
        print(
            "   projection for 1000 samples × 150 camera-size frames: "
            "T(N) ≈ C + n (a + F (g + h)) / N with n = 1000, F = 150, "
            f"a = {t['a']:.3f} s, g = {t['g'] * 1e3:.0f} ms, h = {t['h'] * 1e3:.1f} ms, "
            f"C = {t['C']:.0f} s (client, ∝ n)"
        )
        print(
            "   "
            + ", ".join(f"N = {k}: {t[f'T({k})'] / 3600:.2f} h" for k in CLUSTER)
            + f"; serial client share at N = {CLUSTER[-1]}: "
            f"{t['C'] / t[f'T({CLUSTER[-1]})']:.2f}"
        )
        distributed = optional("distributed", "scale: Dask LocalCluster")
        if distributed is None:
            return
        from stretchcap.report import analyze

        with (
            distributed.LocalCluster(
                n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            # a cluster's workers run for many jobs: stretchcap imported once, as
            # `dask worker --preload stretchcap.pipeline.sample` would (the pool's workers
            # are forks of a process that has imported it)
            client.run(importlib.import_module, "stretchcap.pipeline.sample")
            client.run(importlib.import_module, "stretchcap.report.files")
            t0 = time.perf_counter()
            analyze(lab, root / "dask", scheduler=client)
            dask = time.perf_counter() - t0
    print(f"   LocalCluster of 2 {dask:.1f} s against the pool's {wall:.1f} s")
    record(f"scale: {n} samples, LocalCluster(2) / pool(2)", dask / wall, 1.2)


if __name__ == "__main__":
    main()
