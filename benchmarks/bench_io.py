"""Reading a one-hour 100 Hz Bluehill log (360 000 rows): read_bluehill vs plain pandas.

Both read the same file in the same run; the figure is the ratio of the best of
``REPEATS`` timings (goal: ≤ 2).
"""

from __future__ import annotations

import csv
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from _timing import best_of
from stretchcap.io import read_bluehill

ROWS = 360_000  # 1 h at 100 Hz
REPEATS = 3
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


def main() -> dict[str, float]:
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        for quoted in (False, True):
            label = "quoted" if quoted else "bare"
            path = Path(tmp) / f"Specimen_RawData_{label}.csv"
            write_log(path, quoted)
            baseline = best_of(
                lambda p=path: pd.read_csv(p, skiprows=[*range(SKIP), SKIP + 1]), REPEATS
            )
            ours = best_of(lambda p=path: read_bluehill(p), REPEATS)
            df, _ = read_bluehill(path)
            assert len(df) == ROWS
            ratio = ours / baseline
            print(
                f"bench_io ({label} numbers): read_bluehill {ours * 1e3:.0f} ms vs "
                f"pandas.read_csv {baseline * 1e3:.0f} ms for {ROWS} rows: ratio {ratio:.2f} "
                "(goal <= 2)"
            )
            figures[f"ratio_{label}"] = ratio
    return figures


if __name__ == "__main__":
    main()
