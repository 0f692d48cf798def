"""strain_from_capacitance for the empirical model: samples per second on one core,
against scipy.optimize.brentq per sample in the same run; and the start-up cost of
``import stretchcap.capacitance`` in a fresh interpreter, against numpy's alone.

Goals: (issue 2) >= 1e7 samples/s and >= 1000x the per-sample root finder; (issue 9) the
import loads neither pandas, SciPy, OpenCV nor matplotlib, so it costs little beyond numpy.
"""

from __future__ import annotations

import os
import subprocess
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core

import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from _timing import best_of  # noqa: E402
from stretchcap import capacitance as cap  # noqa: E402
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W  # noqa: E402

PARAMS = {"c0": 50e-12, "nu_w": PAPER_NU_W, "nu_t": PAPER_NU_T}


def main() -> None:
    rng = np.random.default_rng(0)
    n = 10_000_000
    strain = rng.uniform(0.0, 1.5, n)  # the paper's range
    c = cap.predict(strain, "empirical", **PARAMS)

    t_vec = best_of(lambda: cap.strain_from_capacitance(c, "empirical", **PARAMS))
    err = np.max(np.abs(cap.strain_from_capacitance(c, "empirical", **PARAMS) - strain))

    m = 2000
    sub = c[:m]

    (w0, w1), (t0, t1), c0 = PAPER_NU_W.coefficients, PAPER_NU_T.coefficients, PARAMS["c0"]

    def f(e: float, v: float) -> float:  # Eq 5 in plain floats: a fair, overhead-free baseline
        return c0 * (1.0 + e) ** (1.0 - (w0 + w1 * e) + (t0 + t1 * e)) - v

    def per_sample() -> None:
        for v in sub:
            brentq(f, -0.5, 3.0, args=(v,), xtol=1e-12)

    def per_sample_library() -> None:  # what a user would write around the library's model
        for v in sub[:200]:
            brentq(
                lambda e, v=v: cap.empirical(e, c0, PAPER_NU_W, PAPER_NU_T) - v,
                -0.5,
                3.0,
                xtol=1e-12,
            )

    rate_vec = n / t_vec
    rate_brent = m / best_of(per_sample, repeat=1)
    rate_lib = 200 / best_of(per_sample_library, repeat=1)
    print(f"vectorised: {rate_vec:.3g} samples/s (max |error| {err:.2g} in strain; goal >= 1e7)")
    print(f"brentq per sample on stretchcap.capacitance.empirical: {rate_lib:.3g} samples/s")
    print(f"  ratio: {rate_vec / rate_lib:.0f}x (goal >= 1000x)")
    print(f"brentq per sample on Eq 5 inlined as plain floats: {rate_brent:.3g} samples/s")
    print(f"  ratio: {rate_vec / rate_brent:.0f}x")
    import_time()


def import_time() -> None:
    """Best-of-5 wall time of a fresh interpreter importing the module, against numpy alone."""

    def fresh(statement: str) -> float:
        return best_of(lambda: subprocess.run([sys.executable, "-c", statement], check=True), 5)

    t_numpy = fresh("import numpy")
    t_cap = fresh("import stretchcap.capacitance")
    print(f"import stretchcap.capacitance: {t_cap * 1e3:.0f} ms in a fresh interpreter")
    print(f"  python + numpy alone: {t_numpy * 1e3:.0f} ms (ratio {t_cap / t_numpy:.2f}x)")


if __name__ == "__main__":
    main()
