"""``analyze`` at scale: ≥ 100 virtual samples on the local pool of 2 and on a Dask
``LocalCluster`` of 2 worker processes, the cost split, and a model of a campaign of
1000 samples × 150 camera-size frames on 2, 8, 32 and 128 workers (issues 13 item 7 and
27 item 9).

Measured in one run, on this machine (2 cores; the only machine there is, so N > 2 workers
is the model, extrapolated, not a measurement):

- the pool run: wall time, the client's CPU time (``RUSAGE_SELF``: manifest, cache look-ups,
  the outputs) and the workers' (``RUSAGE_CHILDREN``: hashing, samples, design summaries,
  figures), so the serial fraction and the per-sample worker cost;
- hashing alone (:func:`~stretchcap.pipeline.runner.hash_inputs` of every sample here) and
  SHA-256's throughput on one buffer;
- how many times an analysis opens each frame, ``R`` (the opens of the frame files, counted
  by an audit hook over an analysis in this process, ``--workers 1``, of one sample per
  design, its imports paid by a first run): about 2, each frame read once to hash it and
  once to gauge it (and 3 of a sample's frames again for its figure). Since issue 27
  item 3 all of a sample's opens are made by its one task, seconds apart, so the file
  system serves each frame once (``FS_READS``) and the worker's page cache the rest: the
  model takes that (an assumption: the node's free memory holds one sample's frames,
  about 345 MB at camera size; not measured on a shared file system here);
- one camera-size frame (2448 × 2048, 8-bit PNG) and one of the campaign's small frames:
  decoded (``cv2.imread``) and gauged (:func:`stretchcap.imaging.measure_width`), and its
  bytes;
- with the ``dask`` extra (else skipped with the reason): the same campaign on the
  ``LocalCluster`` (goal ≤ 1.2 of the pool: shipping manifest entries, not data, costs
  little) and the scheduler's cost per task, from ``TASKS`` empty tasks through it.

The model (printed with its terms): a sample costs the workers ``w = a + F (g + h)``, its
fixed part ``a`` (the per-sample worker CPU less its frames) plus ``F`` frames × (decode and
gauge ``g`` + hash ``h``); the frames come over a shared file system of ``SHARED_FS``
bytes/s (10 GbE, our assumption), ``R_fs`` reads of ``B`` bytes each; the client's part ``C``
grows with the samples (taken proportional: an upper bound, some of it is fixed) and the
scheduler handles ``TASKS_PER_SAMPLE`` tasks a sample at ``τ`` each, one after another.
On N workers, for n samples::

    T(N) ≈ C + n k τ + max(n w / N, n F B R_fs / SHARED_FS)

The file system is what breaks first from ``N* = w SHARED_FS / (F B R_fs)`` workers on.

``quick()`` (``run.py --quick``, CI): the same on 2 samples of one design, small frames, no
cluster and ``R`` taken as 2, so its figures are the model's plumbing, not a calibration
(the design's summary and figures then weigh on ``a``).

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
SHARED_FS = 10e9 / 8  # a shared file system behind 10 GbE [bytes/s] (ours)
TASKS = 500  # empty tasks timed through the scheduler
TASKS_PER_SAMPLE = 1  # one task hashes and analyses it (the design and figure tasks are few)
READS_TODAY = 2.0  # each frame opened to hash it, then to gauge it (the quick mode's value)
FS_READS = 1.0  # of those, read from the shared file system: the first (module docstring)


def quick() -> None:
    """The model on 1 sample per design, small frames, no cluster (the plumbing, for CI)."""
    if optional("distributed", "scale: Dask LocalCluster") is not None:
        print("   Dask LocalCluster: not part of --quick")
    with tempfile.TemporaryDirectory() as tmp:
        run(Path(tmp), 2, cluster=False, designs=DESIGNS[:1])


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


_OPENED: list[str] | None = None  # the paths opened while a count runs (audit hook)


def _count_open(event: str, args: tuple) -> None:  # type: ignore[type-arg]
    if event == "open" and _OPENED is not None and isinstance(args[0], str | Path):
        _OPENED.append(str(args[0]))


def read_amplification(root: Path) -> float:
    """How many times an analysis in this process (``--workers 1``) of one sample per design
    opens each frame file (hashing, gauging, the per-sample figure), over every frame; a
    first run pays the imports. Counted by an audit hook (``open``: Python's and NumPy's
    reads of a file alike); each open of a frame reads it whole."""
    global _OPENED
    from stretchcap.io import read_manifest
    from stretchcap.pipeline.runner import sample_files
    from stretchcap.report import analyze
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(root / "reads", designs=DESIGNS, samples=1, frame_scale=FRAME_SCALE)
    campaign, _ = read_manifest(lab)
    frames = {
        str(f) for s in campaign.samples for f in sample_files(s) if f.suffix.lower() == ".png"
    }
    analyze(lab, root / "reads-warm", workers=1)
    sys.addaudithook(_count_open)  # stays installed, idle once _OPENED is None
    _OPENED = []
    try:
        analyze(lab, root / "reads-out", workers=1)  # a new folder: no cache
        opened = sum(1 for path in _OPENED if path in frames)
    finally:
        _OPENED = None
    return opened / len(frames)


def task_overhead(client: object) -> float:
    """Wall time [s] per empty task through a Dask scheduler (``TASKS`` of them, mapped and
    gathered; the scheduler handles them one after another)."""
    futures = client.map(int, range(TASKS), pure=False)  # type: ignore[attr-defined]
    client.gather(futures)  # type: ignore[attr-defined]  # warm: the workers answer
    t = time.perf_counter()
    futures = client.map(int, range(TASKS), pure=False)  # type: ignore[attr-defined]
    client.gather(futures)  # type: ignore[attr-defined]
    return (time.perf_counter() - t) / TASKS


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
               camera: float, camera_bytes: int, rate: float,
               tau: float) -> dict[str, float]:  # fmt: skip
    """The cost model's terms and T(N) [s] for the target campaign (module docstring)."""
    a = max(workers / n - frames / n * small, 0.0)  # a sample less its frames [s]
    g, h = camera, camera_bytes / rate
    c = client / n * TARGET_SAMPLES
    w = a + TARGET_FRAMES * (g + h)
    io = TARGET_SAMPLES * TARGET_FRAMES * camera_bytes * FS_READS / SHARED_FS
    sched = TARGET_SAMPLES * TASKS_PER_SAMPLE * tau
    terms = {"a": a, "g": g, "h": h, "C": c, "w": w, "io": io, "sched": sched,
             "bytes": TARGET_SAMPLES * TARGET_FRAMES * camera_bytes * FS_READS,
             "N*": w * SHARED_FS / (TARGET_FRAMES * camera_bytes * FS_READS)}  # fmt: skip
    for k in CLUSTER:
        terms[f"compute({k})"] = TARGET_SAMPLES * w / k
        terms[f"T({k})"] = c + sched + max(terms[f"compute({k})"], io)
    return terms


def _print_model(t: dict[str, float], reads: float, tau: float, measured_tau: bool) -> None:
    print(
        "   model for 1000 samples × 150 camera-size frames: T(N) ≈ C + n k τ + "
        "max(n w / N, n F B R_fs / W) with n = 1000, F = 150, "
        f"w = a + F (g + h) = {t['w']:.2f} s (a = {t['a']:.3f} s, g = {t['g'] * 1e3:.0f} ms, "
        f"h = {t['h'] * 1e3:.1f} ms), R = {reads:.2f} opens a frame, R_fs = {FS_READS:g} "
        "from the file system (one task a sample: the rest from the page cache), W = 10 GbE: "
        f"{t['bytes'] / 1e9:.0f} GB read, {t['io'] / 60:.1f} min of file-system time; "
        f"C = {t['C']:.0f} s (client, ∝ n); k τ = {TASKS_PER_SAMPLE} × {tau * 1e3:.2f} ms "
        f"({'measured' if measured_tau else 'Dask documentation, not measured here'}): "
        f"{t['sched']:.0f} s"
    )
    print("   " + "; ".join(
        f"N = {k}: compute {t[f'compute({k})'] / 60:.1f} min, T {t[f'T({k})'] / 60:.1f} min"
        + (" (file system bound)" if t["io"] > t[f"compute({k})"] else "")
        for k in CLUSTER
    ) + f"; the file system breaks first from N* = {t['N*']:.1f} workers on "
        "(N > 2: extrapolated, not measured)")  # fmt: skip


def run(
    root: Path, per_design: int, cluster: bool = True, designs: list[str] = DESIGNS
) -> dict[str, float]:
    """Measure on ``per_design`` samples of each of ``designs`` (and, with ``cluster``, on a
    Dask ``LocalCluster``), print and record the figures and the model; the model's terms."""
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(
        root / "lab", designs=designs, samples=per_design, frame_scale=FRAME_SCALE
    )
    n = len(designs) * per_design
    hash_cpu, hashed, frames = _hashing(lab)
    small = frame_cost(next(lab.glob("*/frames/*.png")))
    camera_bytes = camera_frame(root / "camera.png")
    camera = frame_cost(root / "camera.png")
    rate = sha256_rate()
    wall, client, workers = _pool_run(lab, root / "pool")
    reads = READS_TODAY if not cluster else read_amplification(root)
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
        f"({camera_bytes / 1e6:.1f} MB PNG); reads of each frame "
        + (f"{reads:.2f} (measured)" if cluster else f"{reads:g} (taken, not measured)")
    )
    record(f"scale: {n} samples, serial fraction of the pool of 2 (CPU)", serial)
    tau, measured_tau = 1e-3, False  # Dask's documentation: about a millisecond a task
    distributed = optional("distributed", "scale: Dask LocalCluster") if cluster else None
    if distributed is not None:
        from stretchcap.report import analyze

        with (
            distributed.LocalCluster(
                n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
            ) as local,
            distributed.Client(local) as dask_client,
        ):
            # a cluster's workers run for many jobs: stretchcap imported once, as
            # `dask worker --preload stretchcap.pipeline.sample` would (the pool's workers
            # are forks of a process that has imported it)
            dask_client.run(importlib.import_module, "stretchcap.pipeline.sample")
            dask_client.run(importlib.import_module, "stretchcap.report.files")
            tau, measured_tau = task_overhead(dask_client), True
            t0 = time.perf_counter()
            analyze(lab, root / "dask", scheduler=dask_client)
            dask = time.perf_counter() - t0
        print(f"   LocalCluster of 2 {dask:.1f} s against the pool's {wall:.1f} s; "
              f"{tau * 1e3:.2f} ms a task through its scheduler")  # fmt: skip
        record(f"scale: {n} samples, LocalCluster(2) / pool(2)", dask / wall, 1.2)
    t = projection(n, frames, client, workers, small, camera, camera_bytes, rate, tau)
    _print_model(t, reads, tau, measured_tau)
    record(f"scale: model from {n} samples, file-system time / compute at N = 32",
           t["io"] / t["compute(32)"])  # fmt: skip
    return t


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    per_design = int(args[0]) if args and args[0].isdigit() else PER_DESIGN
    with tempfile.TemporaryDirectory() as tmp:
        run(Path(tmp), per_design)


if __name__ == "__main__":
    main()
