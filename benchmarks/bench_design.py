"""Benchmark of the design search (issue 17, item 5).

Prints the time of a Pareto front over the default grid (20-120 mm × 3-15 mm × three
dielectric thicknesses: about 15 000 geometries, laminate ratios from the standard stack)
as a ratio to one 31-point laminate curve (0-150 %) timed in the same run. The target: at
most 1000× the curve, which the design meets by solving the laminate once per thickness
pair and reusing its ratios across lengths and widths.
"""

from __future__ import annotations

import time

import numpy as np

from stretchcap.design import Requirements, design
from stretchcap.laminate import solve, standard_stack


def _timed(fun, repeat: int = 1):
    t = time.perf_counter()
    for _ in range(repeat):
        out = fun()
    return out, (time.perf_counter() - t) / repeat


def main() -> None:
    stack = standard_stack()
    _, t_curve = _timed(lambda: solve(stack, np.linspace(0, 1.5, 31)), repeat=20)
    req = Requirements(c0_range=(40e-12, 60e-12))
    for ratios, label in ((stack, "laminate stack"), (None, "the paper's measured ratios")):
        result, t_front = _timed(lambda ratios=ratios: design(req, ratios), repeat=3)
        print(
            f"design front ({label}): {result.n_geometries} geometries, "
            f"{result.n_feasible} feasible, {len(result.candidates)} on the front in "
            f"{t_front * 1e3:.0f} ms = x{t_front / t_curve:.0f} one laminate curve "
            f"({t_curve * 1e3:.2f} ms; target <= x1000)"
        )


if __name__ == "__main__":
    main()
