"""The calibrated model's readings: what the band costs, and the C header against Python.

Figures, each a ratio against a baseline timed in the same run:
- ``CalibratedModel.strain`` (strain with its 95 % band from 200 bootstrap draws) against
  the exact inverse alone (``strain_from_capacitance``), per reading;
- the exported C header's routine (compiled with the machine's C compiler, -O2, one call
  per reading in a loop) against the vectorised Python inverse, per reading;
- ``calibrate`` with 200 bootstrap refits against the fit alone.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core

import numpy as np  # noqa: E402

from _timing import best_of  # noqa: E402
from stretchcap import capacitance as cap  # noqa: E402
from stretchcap.calibration import calibrate  # noqa: E402
from stretchcap.export import export_c_header  # noqa: E402

C0 = 50e-12
N_TRUE = (1.32, -0.06)

_C_LOOP = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "model.h"
int main(int argc, char **argv) {
    long n = atol(argv[1]);
    double lo = atof(argv[2]), hi = atof(argv[3]), sum = 0.0;
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long i = 0; i < n; i++)
        sum += stretchcap_bench_strain_from_capacitance(lo + (hi - lo) * (double)i / (double)n);
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.9f %.6f\n", (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec), sum);
    return 0;
}
"""


def _c_seconds_per_reading(model, lo_pf: float, hi_pf: float, n: int) -> float | None:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "model.h").write_text(export_c_header(model, name="stretchcap_bench"))
        (folder / "main.c").write_text(_C_LOOP)
        exe = folder / "main"
        subprocess.run(
            [compiler, "-std=c99", "-O2", "-o", str(exe), str(folder / "main.c")], check=True
        )
        runs = [
            float(subprocess.run([str(exe), str(n), repr(lo_pf), repr(hi_pf)], check=True,
                                 capture_output=True, text=True).stdout.split()[0])
            for _ in range(3)
        ]  # fmt: skip
    return min(runs) / n


def main() -> None:
    rng = np.random.default_rng(0)
    eps = np.tile(np.linspace(0, 1.5, 16), 6)
    c = cap.predict(eps, "effective-exponent", c0=C0, exponent=N_TRUE)
    c = c * np.exp(rng.normal(0, 0.003, eps.size))
    groups = np.repeat(np.arange(6), 16)

    t_fit = best_of(lambda: calibrate(eps, c, groups=groups, n_boot=0))
    t_boot = best_of(lambda: calibrate(eps, c, groups=groups, n_boot=200), repeat=1)
    model = calibrate(eps, c, groups=groups, n_boot=200)
    print(f"calibrate, 96 readings: fit {1e3 * t_fit:.2f} ms; with 200 bootstrap refits "
          f"{1e3 * t_boot:.1f} ms = {t_boot / t_fit:.0f}x the fit")  # fmt: skip

    readings = model.predict(rng.uniform(0, 1.5, 10_000))
    t_exact = best_of(lambda: model.exact_strain(readings))
    t_band = best_of(lambda: model.strain(readings), repeat=1)
    print(f"strain of 10^4 readings: exact inverse {1e6 * t_exact / readings.size:.3f} µs/reading; "
          f"with the 95 % band (200 draws) {1e6 * t_band / readings.size:.1f} µs/reading = "
          f"{t_band / t_exact:.0f}x")  # fmt: skip

    n = 10_000_000
    lo_pf, hi_pf = (float(v) * 1e12 for v in model.predict(np.array(model.strain_range)))
    grid = np.linspace(lo_pf, hi_pf, n, endpoint=False) * 1e-12
    t_py = best_of(lambda: model.exact_strain(grid)) / n
    t_c = _c_seconds_per_reading(model, lo_pf, hi_pf, n)
    if t_c is None:
        print("C header: no C compiler (cc or gcc) here; not measured")
        return
    print(f"C header routine, one call per reading: {1e9 * t_c:.1f} ns/reading; vectorised Python "
          f"inverse {1e9 * t_py:.1f} ns/reading; C is {t_py / t_c:.2f}x the Python speed")  # fmt: skip


if __name__ == "__main__":
    main()
