"""``analyze`` on a Dask ``LocalCluster`` of 2 worker processes against the local 2-worker
pool, on a virtual campaign of small frames, in the same run (issue 13 item 7).

Skipped with the reason when the ``dask`` extra (``distributed``) is not installed.

Run: ``python benchmarks/bench_scale.py [SAMPLES_PER_DESIGN]``.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from _harness import optional, record

DESIGNS = ["standard", "half-length", "half-width", "double-thickness"]


def quick() -> None:
    """Only whether the Dask part could run here."""
    if optional("distributed", "scale: Dask LocalCluster") is not None:
        print("   Dask LocalCluster: not part of --quick")


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    per_design = int(args[0]) if args and args[0].isdigit() else 3
    distributed = optional("distributed", "scale: Dask LocalCluster")
    if distributed is None:
        return
    from stretchcap.pipeline import analyze
    from stretchcap.virtual_lab import simulate_campaign

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        lab = simulate_campaign(root / "lab", designs=DESIGNS, samples=per_design, frame_scale=0.5)
        n = len(DESIGNS) * per_design
        t = time.perf_counter()
        analyze(lab, root / "pool", workers=2)
        pool = time.perf_counter() - t
        with distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster:
            t = time.perf_counter()
            analyze(lab, root / "dask", scheduler=cluster.scheduler_address)
            dask = time.perf_counter() - t
    print(
        f"   {n} samples (frame_scale 0.5): pool of 2 {pool:.2f} s, LocalCluster of 2 {dask:.2f} s"
    )
    record(f"scale: {n} samples, LocalCluster(2) / pool(2)", dask / pool, 1.2)


if __name__ == "__main__":
    main()
