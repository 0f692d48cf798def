"""Benchmark: `stretchcap measure width` as a whole command against decoding alone.

Frames of the paper's camera size (2448 × 2048 px) are written once (a few distinct frames,
linked under many names); then, in the same run and each in a fresh subprocess:

- a script that only decodes the frames with ``cv2.imread`` (the baseline), and
- ``stretchcap.cli.main(["measure", "width", FOLDER, ...])`` with 1 and 2 workers,

for 100 8-bit PNG and 100 16-bit TIFF frames; then the command with 1 and 2 workers over
1000 PNG frames, and once more with 2 workers for the peak resident memory (psutil samples
of the sum over the command's process and all its workers: a run of its own, as the
sampling takes CPU time from the timed command).
Goals (issue 4): command ≤ 1.5 × the decode time, peak memory ≤ 300 MB. Issue 27 item 8:
the gauge's uncertainty no longer costs more than the gauge, the command with 1 worker ≤ 1.3 ×
decoding, by CPU time (user + system of the process, :func:`cpu`: on a loaded machine wall time
moves with the load, CPU time much less), best of ``CPU_REPEATS`` runs of each. Issue 13 item 5:
the command with 2 workers ≥ 1.8 × as fast as with 1 over the 1000 frames, and gauging one
frame (:func:`stretchcap.imaging.measure_width`, uncertainty included, in this process)
≤ 1.25 × decoding it (``cv2.imread``), best of ``REPEATS`` each, timed in turn.

Over 100 frames the two-worker ratio is printed and recorded without a goal: what a run of
either kind pays once (the interpreter, the imports, the table; the command on one frame,
timed here) weighs on a 4 s run, and the bound it leaves is printed beside it.

Every process runs with its bytecode cached, as an installed package starts
(:func:`_harness.bytecode_env`; the command is run once on one frame first, untimed, to
write it): where the environment forbids bytecode, each start would compile stretchcap's
modules again and the figures would count the compiler.

Run: ``.venv/bin/python benchmarks/bench_imaging.py [N_FRAMES] [N_LONG]`` (``N_LONG`` 0 leaves
the long series and its memory out).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from _harness import bytecode_env, record, run_process

SHAPE = (2048, 2448)  # rows × columns: the paper's camera
PX_PER_MM = 12.0
DISTINCT = 4
REPEATS = 7
CPU_REPEATS = 3

DECODE = """
import sys, cv2
from pathlib import Path
for p in sorted(Path(sys.argv[1]).iterdir()):
    cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
"""
MEASURE = """
import sys
from stretchcap.cli import main
sys.exit(main(["measure", "width", sys.argv[1], "--px-per-mm", "{px}", "--workers", sys.argv[2],
               "--out", sys.argv[3]]))
"""


def frame(seed: int, bits: int) -> np.ndarray:
    """A dark strip ≈ 10 mm wide, tilted 0.5°, blurred, with noise and uneven light."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]].astype(np.float32)
    centre = SHAPE[1] / 2 + (y - SHAPE[0] / 2) * np.tan(np.radians(0.5))
    half = 0.5 * (10.0 - 0.1 * seed) * PX_PER_MM
    d = np.abs(x - centre) - half
    level = 60 + 140 / (1 + np.exp(-d / 1.0)) * (1 + 0.1 * x / SHAPE[1])
    level += rng.normal(0, 2, SHAPE).astype(np.float32)
    scale = (2**bits - 1) / 255
    return np.clip(level * scale, 0, 2**bits - 1).astype(np.uint8 if bits == 8 else np.uint16)


def write_frame(path: str, seed: int, bits: int) -> None:
    cv2.imwrite(path, frame(seed, bits))


def folder(root: Path, name: str, suffix: str, bits: int, n: int) -> Path:
    out = root / name
    out.mkdir()
    sources = [root / f"src_{name}_{k}{suffix}" for k in range(DISTINCT)]
    # rendered in a spawned process: a forked child inherits this process's peak RSS
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        pool.starmap(write_frame, [(str(src), k, bits) for k, src in enumerate(sources)])
    for i in range(n):
        (out / f"frame_{i:05d}{suffix}").symlink_to(sources[i % DISTINCT])
    return out


def gauge_vs_decode(path: str) -> float:
    """Best time of gauging a decoded frame over best time of decoding it, timed in turn."""
    import time

    from stretchcap.imaging import measure_width

    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    measure_width(image, PX_PER_MM)  # the first call imports SciPy's parts
    best = {"decode": np.inf, "gauge": np.inf}
    for _ in range(REPEATS):
        for name, func in (
            ("decode", lambda: cv2.imread(path, cv2.IMREAD_UNCHANGED)),
            ("gauge", lambda: measure_width(image, PX_PER_MM)),
        ):
            t = time.perf_counter()
            func()
            best[name] = min(best[name], time.perf_counter() - t)
    return best["gauge"] / best["decode"]


def run(code: str, *args: str, env: dict[str, str], memory: bool = False) -> tuple[float, float]:
    """Wall time [s] of a fresh interpreter running ``code`` in ``env``, and with ``memory``
    the peak resident memory [MB] of its whole process tree (the command and its worker
    processes, summed; a separate run: the sampling would slow the timed one)."""
    return run_process([sys.executable, "-c", code, *args], env=env, memory=memory)


def cpu(code: str, *args: str, env: dict[str, str]) -> float:
    """CPU time [s] (user + system) of a fresh interpreter running ``code`` in ``env``, its
    own and its children's (the workers of ``--workers 2``, which end before it)."""
    import resource
    import subprocess

    def used() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    before = used()
    subprocess.run([sys.executable, "-c", code, *args], env=env, check=True,
                   stdout=subprocess.DEVNULL)  # fmt: skip
    return used() - before


def cpu_ratio(measure: str, path: str, csv: str, env: dict[str, str]) -> tuple[float, float]:
    """Best CPU time of the command with 1 worker and of decoding alone over the frames of
    ``path``, each of ``CPU_REPEATS`` runs in turn [s]."""
    best = {"decode": np.inf, "measure": np.inf}
    for _ in range(CPU_REPEATS):
        best["decode"] = min(best["decode"], cpu(DECODE, path, env=env))
        best["measure"] = min(best["measure"], cpu(measure, path, "1", csv, env=env))
    return best["measure"], best["decode"]


def main(argv: list[str] | None = None) -> None:
    args = argv or []  # run.py calls main() with none
    n = int(args[0]) if args else 100
    n_long = int(args[1]) if len(args) > 1 else 1000
    measure = MEASURE.format(px=PX_PER_MM)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        csv = str(root / "out.csv")
        env = bytecode_env(root / "pycache")
        print(f"bench_imaging: {n} frames of {SHAPE[1]} × {SHAPE[0]} px, cpus={os.cpu_count()}")
        for label, suffix, bits in (("8-bit PNG", ".png", 8), ("16-bit TIFF", ".tif", 16)):
            path = str(folder(root, suffix[1:], suffix, bits, n))
            first = str(next(iter(sorted(Path(path).iterdir()))))
            run(measure, first, "2", csv, env=env)  # writes the bytecode of every module it imports
            decode, _ = run(DECODE, path, env=env)
            print(f"  {label}: decode only {decode:.2f} s ({n / decode:.1f} frames/s)")
            walls = {}
            for workers in ("1", "2"):
                wall, _ = run(measure, path, workers, csv, env=env)
                walls[workers] = wall
                print(
                    f"    measure width, workers={workers}: {wall:.2f} s ({n / wall:.1f} frames/s)"
                    f" = {wall / decode:.2f} × decode (goal ≤ 1.5)"
                )
                record(f"imaging: measure {label} w={workers} / decode", wall / decode, 1.5)
            busy, idle = cpu_ratio(measure, path, csv, env)
            print(
                f"    measure width, workers=1, CPU time: {busy:.2f} s against {idle:.2f} s "
                f"decoding = {busy / idle:.2f} × (goal ≤ 1.3)"
            )
            record(f"imaging: measure {label} w=1 CPU / decode CPU", busy / idle, 1.3)
            once, _ = run(measure, first, "1", csv, env=env)
            speedup = walls["1"] / walls["2"]
            bound = walls["1"] / (once + (walls["1"] - once) / 2)
            print(
                f"    measure width, 2 workers against 1: {speedup:.2f} × (the command on one "
                f"frame takes {once:.2f} s: at most {bound:.2f} × on {n} frames)"
            )
            record(f"imaging: measure {label} w=1 / w=2, {n} frames", speedup, better="higher")
            ratio = gauge_vs_decode(str(next(iter(sorted(Path(path).iterdir())))))
            print(f"    gauging one frame: {ratio:.2f} × decoding it (goal ≤ 1.25)")
            record(f"imaging: gauge {label} frame / decode", ratio, 1.25)
        if n_long < 2:  # ``N_LONG`` 0: the long series left out (a quick run)
            return
        many = str(folder(root, "many", ".png", 8, n_long))
        one, _ = run(measure, many, "1", csv, env=env)
        two, _ = run(measure, many, "2", csv, env=env)
        _, peak = run(measure, many, "2", csv, env=env, memory=True)
        print(
            f"  {n_long} PNG frames: workers=1 {one:.1f} s, workers=2 {two:.1f} s: "
            f"{one / two:.2f} × (goal ≥ 1.8); peak memory of the process tree with 2 workers "
            f"{peak:.0f} MB (goal ≤ 300 MB, a run of its own)"
        )
        record(f"imaging: measure PNG w=1 / w=2, {n_long} frames", one / two, 1.8, better="higher")
        record(f"imaging: {n_long} frames, tree memory / 300 MB", peak / 300.0, 1.0)


if __name__ == "__main__":
    main(sys.argv[1:])
