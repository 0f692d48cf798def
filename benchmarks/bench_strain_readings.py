"""``stretchcap strain --model-file M READINGS.csv --no-band`` on 300 000 readings, against
pandas reading the same CSV (trust round two, item 3: 300 000 readings took minutes, the
band costing one inversion per draw and reading).

Both in this process: ``main([...])`` with its output into a buffer, and
``pandas.read_csv`` of the file; best of ``REPEATS`` each. Goal: the command ≤ ``GOAL``
× the read: about 10 s where pandas reads the file in 0.1 s, seconds and not minutes (the
issue's goal; the figure is set by it, not by a measurement). Measured on this project's
shared 2-core machine: ≈ 45 × (3.9 s) in process; with the band the same file took 84 s,
and it is now refused over 10⁵ readings.

Run: ``python benchmarks/bench_strain_readings.py``.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path

import numpy as np

from _harness import record
from _timing import best_of

N = 300_000
REPEATS = 2
GOAL = 100.0


def _files(folder: Path) -> tuple[Path, Path]:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from _calibrated import exponent

    model = exponent().to_json(folder / "model.json")
    readings = folder / "readings.csv"
    c = np.linspace(50.5, 58.0, N)
    np.savetxt(readings, c, header="capacitance_pf", comments="", fmt="%.6f")
    return model, readings


def main() -> dict[str, float]:
    import pandas as pd

    from stretchcap.cli import main as cli

    with tempfile.TemporaryDirectory() as tmp:
        model, readings = _files(Path(tmp))
        args = ["strain", "--model-file", str(model), str(readings), "--no-band",
                "--format", "csv"]  # fmt: skip

        def ours() -> None:
            with contextlib.redirect_stdout(io.StringIO()):
                assert cli(args) == 0

        base = best_of(lambda: pd.read_csv(readings), REPEATS)
        t = best_of(ours, REPEATS)
    ratio = record(f"strain --no-band {N:.0e} readings (CSV) / pandas.read_csv", t / base, GOAL)
    print(f"   strain --no-band: {t:.2f} s, read_csv {base:.3f} s, ratio {ratio:.1f}")
    return {"seconds": t, "ratio": ratio}


if __name__ == "__main__":
    main()
