"""The readers against plain pandas on the same file (issue 13 item 4).

- ``read_e4980`` on a host-timestamped E4980A log of 1e6 rows (``time_s,cp_f,d``, written
  as the virtual lab writes it) against ``pandas.read_csv`` of the same file (goal ≤ 1.5);
- ``read_bluehill`` on a one-hour 100 Hz Bluehill log (360 000 rows), bare and quoted
  numbers, against ``pandas.read_csv`` skipping its results block and unit row (goal ≤ 1.5).

The reader does more than the baseline (inference, masking, time checks), which is what the
ratio prices. Each file is read once before timing (a campaign pays the first call's imports
once), then baseline and reader are timed in turn ``REPEATS`` times, so both see the same
load; the figure is the ratio of the best wall times. Wall, not CPU: pandas reads a path in
parallel (so does the E4980A reader, which hands pandas the path of a long ASCII log), so
CPU time would not price what the user waits for. On a busy machine the second core the
baseline counts on may be taken: measure on a quiet one.

Run: ``python benchmarks/bench_io.py [E4980_ROWS]``.
"""

from __future__ import annotations

import csv
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from _harness import record
from stretchcap.io import read_bluehill, read_e4980

ROWS = 360_000  # 1 h at 100 Hz
E4980_ROWS = 1_000_000
REPEATS = 5
GOAL = 1.5
HEADER = (
    'Sample ID,"bench-1"\r\nCrosshead Rate,5.00,mm/s\r\nGauge Length,110.0,mm\r\n\r\n'
    "Time,Extension,Load\r\n(s),(mm),(N)\r\n"
)
SKIP = 4  # results block and its blank line; then header, unit row


def write_log(path: Path, quoted: bool = False) -> None:
    """A Bluehill-style log: stretch-and-return cycles with noise, 100 Hz.

    ``quoted``: every value in double quotes, as Bluehill's English exports (and the
    virtual lab) write them.
    """
    rng = np.random.default_rng(0)
    t = np.arange(ROWS) / 100.0
    ext = 165.0 * np.abs(((t / 66.0) % 2.0) - 1.0)
    load = 0.3 * ext + rng.normal(0, 0.01, ROWS)
    body = pd.DataFrame({"t": t, "e": ext, "f": load})
    with path.open("w", newline="") as fh:
        fh.write(HEADER)
        body.to_csv(
            fh,
            header=False,
            index=False,
            float_format="%.5f",
            lineterminator="\r\n",
            quoting=csv.QUOTE_ALL if quoted else csv.QUOTE_MINIMAL,
        )


def write_e4980(path: Path, rows: int) -> None:
    """A host-timestamped E4980A log at 100 Hz: a sensor of ≈ 50 pF stretched in cycles,
    with noise, in the virtual lab's columns and number formats."""
    rng = np.random.default_rng(1)
    t = np.arange(rows) / 100.0
    cp = 50e-12 * (1 + 0.3 * np.abs(((t / 66.0) % 2.0) - 1.0)) + rng.normal(0, 2e-15, rows)
    d = 0.01 + rng.normal(0, 1e-4, rows)
    table = np.column_stack([t, cp, d])
    np.savetxt(
        path,
        table,
        fmt=["%.3f", "%.6e", "%.6f"],
        delimiter=",",
        header="time_s,cp_f,d",
        comments="",
    )


CPU: dict[str, float] = {}
"""The best CPU times [s] of the last :func:`paired` call (``baseline``, ``ours``), printed
beside the wall times: on a loaded machine the steadier figure."""


def paired(baseline: Callable[[], object], ours: Callable[[], object]) -> tuple[float, float]:
    """Best wall times [s] of ``baseline`` and ``ours``, timed in turn ``REPEATS`` times
    (their best CPU times into :data:`CPU`)."""
    best, cpu = [np.inf, np.inf], [np.inf, np.inf]
    for _ in range(REPEATS):
        for k, func in enumerate((baseline, ours)):
            t, c = time.perf_counter(), time.process_time()
            func()
            best[k] = min(best[k], time.perf_counter() - t)
            cpu[k] = min(cpu[k], time.process_time() - c)
    CPU.update(baseline=cpu[0], ours=cpu[1])
    return best[0], best[1]


def _quiet(func: Callable[[], object]) -> Callable[[], object]:
    def run() -> object:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a reader's notes (masked readings)
            return func()

    return run


def main(argv: list[str] | None = None) -> dict[str, float]:
    args = argv or []  # run.py calls main() with none
    n = int(args[0]) if args else E4980_ROWS
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "lcr.csv"
        write_e4980(path, n)
        df, meta = _quiet(lambda: read_e4980(path))()  # type: ignore[misc]
        assert len(df) == n and meta["layout"] == "host-csv"
        base, ours = paired(lambda: pd.read_csv(path), _quiet(lambda: read_e4980(path)))
        ratio = record(f"io: read_e4980 {n:.0e} rows / pandas.read_csv", ours / base, GOAL)
        print(
            f"bench_io (E4980A host log): read_e4980 {ours * 1e3:.0f} ms vs pandas.read_csv "
            f"{base * 1e3:.0f} ms for {n} rows: ratio {ratio:.2f} (goal <= {GOAL})"
        )
        figures["ratio_e4980"] = ratio
        for quoted in (False, True):
            label = "quoted" if quoted else "bare"
            path = Path(tmp) / f"Specimen_RawData_{label}.csv"
            write_log(path, quoted)
            df, _ = _quiet(lambda p=path: read_bluehill(p))()  # type: ignore[misc]
            assert len(df) == ROWS
            base, ours = paired(
                lambda p=path: pd.read_csv(p, skiprows=[*range(SKIP), SKIP + 1]),
                _quiet(lambda p=path: read_bluehill(p)),
            )
            ratio = record(f"io: read_bluehill {label} / pandas.read_csv", ours / base, GOAL)
            print(
                f"bench_io ({label} numbers): read_bluehill {ours * 1e3:.0f} ms vs "
                f"pandas.read_csv {base * 1e3:.0f} ms for {ROWS} rows: ratio {ratio:.2f} "
                f"(goal <= {GOAL}); CPU {CPU['ours'] * 1e3:.0f} ms vs {CPU['baseline'] * 1e3:.0f}"
                f" ms: {CPU['ours'] / CPU['baseline']:.2f}"
            )
            figures[f"ratio_{label}"] = ratio
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
