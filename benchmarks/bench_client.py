"""What the client of a run receives and what it still does itself (issue 27 items 4, 5).

Measured in one run, on this machine:

- **bytes to the client** of ``analyze --scheduler`` on a Dask ``LocalCluster`` of 2 worker
  processes (a virtual campaign of ``SAMPLES`` samples, 4 designs, with the report), from
  Dask's own transfer log: each worker's ``transfer_outgoing_log`` records, per transfer
  of results out of the worker (to the client, directly or relayed by the scheduler), the
  bytes it wrote on the wire (``compressed``). The results now carry their per-sample
  figures as the paths and SHA-256 of the files the worker wrote, not their bytes; the
  baseline of the same run is what they carried before: the same bytes plus the PNG
  bytes of every per-sample figure the workers wrote (``OUT/cache/*.png``), and the goal
  is a ratio ≤ 0.10;
- **bytes to the workers** of the same run, from Dask's own byte counters of its batched
  streams (``BatchedSend.byte_count``): the client's to the scheduler (the task graph: the
  samples', summaries' and figures' tasks with their arguments) and the scheduler's to
  each worker (every task it hands out, with its arguments). With ``--before SRC`` the
  same run under the old code gives the ratio: the paper's figure tasks are now sent each
  figure's designs' rows of the tables it reads, not the full tables;
- **the client's serial part** of ``analyze --workers 2`` (the local pool) on the same
  campaign: the client's CPU time (``RUSAGE_SELF``) against the workers'
  (``RUSAGE_CHILDREN``), and the client's CPU time split by what it runs (a
  ``cProfile`` of the client, timed by CPU time, so the waits for the workers count
  nothing): reading the manifest and the input sizes, collecting the tables, the CSV
  files and the models, the report page, the rest. ``docs/performance.md`` names them.

No quick part: it needs the ``dask`` extra and a campaign of its own.

Run: ``python benchmarks/bench_client.py [SAMPLES] [--before SRC]`` (default 16 samples).
"""

from __future__ import annotations

import cProfile
import importlib
import json
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import optional, record

SAMPLES = 16
DESIGNS = ["standard", "half-length", "half-width", "double-thickness"]
FRAME_SCALE = 0.25

# what the client runs, by the functions whose cumulative CPU time is the part's
PARTS = {
    "manifest and input sizes": ("read_manifest", "input_bytes"),
    "campaign checks and tables": ("_campaign_checks", "_collect"),
    "CSV tables and models": ("to_csv", "_write_models"),
    "report page": ("write_report",),
}


def bytes_to_client(lab: Path, out: Path) -> tuple[int, int, int, int]:
    """Bytes the workers sent out during ``analyze --scheduler``, the PNG bytes of the
    per-sample figures they wrote, and the bytes sent the other way: the client's to the
    scheduler and the scheduler's to the workers."""
    import distributed

    from stretchcap.report import analyze

    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as local,
        distributed.Client(local) as client,
    ):
        # the bytes each worker wrote sending results out (its own transfer log); a lambda,
        # so that it travels by value (run.py imports this script as a module, which the
        # workers could not import)
        def wire() -> int:
            return sum(
                client.run(
                    lambda dask_worker: int(
                        sum(e["compressed"] for e in dask_worker.transfer_outgoing_log)
                    )
                ).values()
            )

        # a cluster's workers run for many jobs: stretchcap imported once (as bench_scale;
        # on a loaded machine the import alone can outlast the pre-flight's answer time)
        def outgoing() -> tuple[int, int]:  # Dask's batched streams count what they write
            to_workers = client.run_on_scheduler(
                lambda dask_scheduler: int(
                    sum(b.byte_count for b in dask_scheduler.stream_comms.values())
                )
            )
            return int(client.scheduler_comm.byte_count), int(to_workers)

        client.run(importlib.import_module, "stretchcap.report.files")
        before, (up0, down0) = wire(), outgoing()
        analyze(lab, out, scheduler=client)
        sent = wire() - before
        up, down = outgoing()
    pngs = sum(p.stat().st_size for p in (out / "cache").glob("*.png"))
    return sent, pngs, up - up0, down - down0


def bytes_before(src: Path, lab: Path, out: Path) -> dict[str, int]:
    """:func:`bytes_to_client`'s bytes for the analysis of ``lab`` by the code in ``src``
    (a child process, ``PYTHONPATH=src``: the old path, measured): ``sent`` (to the
    client), ``up`` (client to scheduler), ``down`` (scheduler to workers)."""
    env = {**os.environ, "PYTHONPATH": os.fspath(src.resolve())}
    done = subprocess.run(
        [sys.executable, __file__, "--bytes-only", os.fspath(lab), os.fspath(out)],
        env=env, check=True, capture_output=True, text=True,
    )  # fmt: skip
    got = json.loads(done.stdout.strip().splitlines()[-1])
    return {k: int(got[k]) for k in ("sent", "up", "down")}


def _cpu() -> tuple[float, float]:
    me, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def client_parts(lab: Path, out: Path) -> tuple[float, float, float, dict[str, float]]:
    """Wall [s], the client's and the workers' CPU [s] of ``analyze --workers 2``, and the
    client's CPU [s] by part (:data:`PARTS`)."""
    from stretchcap.report import analyze

    profile = cProfile.Profile(time.process_time)
    c0, t = _cpu(), time.perf_counter()
    profile.enable()
    analyze(lab, out, workers=2)
    profile.disable()
    wall = time.perf_counter() - t
    client, workers = (b - a for a, b in zip(c0, _cpu(), strict=True))
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    parts = {}
    for part, names in PARTS.items():
        parts[part] = sum(v[3] for (_, _, name), v in stats.items() if name in names)
    return wall, client, workers, parts


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--bytes-only"]:  # the child of bytes_before, under the old code
        sent, pngs, up, down = bytes_to_client(Path(args[1]), Path(args[2]))
        print(json.dumps({"sent": sent, "pngs": pngs, "up": up, "down": down}))
        return
    n = int(args[0]) if args and args[0].isdigit() else SAMPLES
    before = Path(args[args.index("--before") + 1]) if "--before" in args else None
    from stretchcap.virtual_lab import simulate_campaign

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        lab = simulate_campaign(root / "lab", designs=DESIGNS, samples=max(1, n // 4),
                                frame_scale=FRAME_SCALE, seed=3)  # fmt: skip
        samples = 4 * max(1, n // 4)
        wall, client, workers, parts = client_parts(lab, root / "pool")
        split = "; ".join(f"{k} {v:.2f} s ({v / client:.0%})" for k, v in parts.items())
        rest = client - sum(parts.values())
        print(f"   {samples} samples, pool of 2: {wall:.1f} s; client CPU {client:.2f} s, "
              f"workers' {workers:.1f} s: serial share {client / (client + workers):.3f}; "
              f"the client's CPU: {split}; the rest {rest:.2f} s "
              f"({rest / client:.0%}: imports, scheduling, waiting loops)")  # fmt: skip
        record(f"client: {samples} samples, client CPU / all CPU (pool of 2)",
               client / (client + workers))  # fmt: skip
        if optional("distributed", "client: bytes to the client on a LocalCluster") is None:
            return
        sent, pngs, up, down = bytes_to_client(lab, root / "dask")
        print(f"   LocalCluster of 2: {up / 1e6:.3f} MB from the client to the scheduler, "
              f"{down / 1e6:.3f} MB from the scheduler to the workers")  # fmt: skip
        print(f"   LocalCluster of 2: {sent / 1e6:.3f} MB from the workers to the client; "
              f"the per-sample PNGs they wrote (which the results carried before) "
              f"{pngs / 1e6:.2f} MB: before at least {(sent + pngs) / 1e6:.2f} MB")  # fmt: skip
        if before is None:
            record(f"client: {samples} samples, bytes to the client / before's lower bound",
                   sent / (sent + pngs), 0.10)  # fmt: skip
            return
        old = bytes_before(before, lab, root / "before")
        print(f"   the old code ({before}): {old['sent'] / 1e6:.3f} MB from the workers to "
              f"the client, {old['up'] / 1e6:.3f} MB client to scheduler, "
              f"{old['down'] / 1e6:.3f} MB scheduler to workers")  # fmt: skip
        record(f"client: {samples} samples, bytes to the client / the old code's",
               sent / old["sent"], 0.10)  # fmt: skip
        for what, new in (("client to scheduler", up), ("scheduler to workers", down)):
            key = "up" if what.startswith("client") else "down"
            record(f"client: {samples} samples, bytes {what} / the old code's", new / old[key])


if __name__ == "__main__":
    main()
