"""A deployed model's pooled interval (``calibrate --recalibrate-every N``): the Beran
calibration of the mixture over N trials, against the same bounds taken the direct way
(every reading's value of its series' mixture, readings × components, N² in N) in the same
run (issue 26's leftover: 0.9 s at N = 50, 9.8 s at N = 200).

Figures, best of ``REPEATS`` each, the cache emptied before every call:

- ``N = 200 / N = 50``: how the time grows with N, our way (near-linear gives about 4; the
  direct way, in the same run, about 16). Goal ≤ ``GROWTH_GOAL``.
- ``direct / ours at N = 200``: the speed-up. Goal ≥ ``SPEEDUP_GOAL``.

The bounds are checked equal to the bit first (tests/test_deployment.py checks them too).
The goals are the issue's (near-linear; the direct way took 9.8 s), not a measurement.

Run: ``python benchmarks/bench_deployment.py``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from _harness import record
from _timing import best_of

REPEATS = 2
SIZES = (50, 200)
GROWTH_GOAL = 6.0
SPEEDUP_GOAL = 3.0


def _model() -> dict:
    """A model's trial scatter with a walk (as tests/test_deployment.py draws one)."""
    from stretchcap.calibration.deployment import estimate_walk

    rng = np.random.default_rng(8)
    walk = estimate_walk(np.cumsum(rng.normal(0, 1e-3, 10)) + rng.normal(0, 5e-4, 10), 2e-7)
    return {"random_walk": walk, "sigma_within": 1.3e-3}


def _pooled(ts: dict, every: int, direct: bool) -> Callable[[], np.ndarray]:
    from stretchcap.calibration import deployment

    trials = np.arange(11, 11 + every, dtype=float)

    def run() -> np.ndarray:
        deployment._levels.cache_clear()
        fast = deployment._pooled_quantiles
        if direct:
            deployment._pooled_quantiles = deployment._pooled_quantiles_direct
        try:
            return deployment.calibrated_levels(ts, trials, 0.95, pooled=True)
        finally:
            deployment._pooled_quantiles = fast

    return run


def main() -> dict[str, float]:
    ts = _model()
    times = {}
    for every in SIZES:
        ours, direct = _pooled(ts, every, False), _pooled(ts, every, True)
        assert np.array_equal(ours(), direct()), every  # the same bounds, to the bit
        times[every] = (best_of(ours, REPEATS), best_of(direct, REPEATS))
        print(f"   N = {every}: ours {times[every][0]:.2f} s, direct {times[every][1]:.2f} s")
    lo, hi = SIZES
    growth = record(f"pooled interval: N = {hi} / N = {lo}", times[hi][0] / times[lo][0],
                    GROWTH_GOAL)  # fmt: skip
    direct_growth = times[hi][1] / times[lo][1]
    speedup = record(f"pooled interval at N = {hi}: direct / ours", times[hi][1] / times[hi][0],
                     SPEEDUP_GOAL, better="higher")  # fmt: skip
    print(f"   growth {growth:.1f} (direct {direct_growth:.1f}), speed-up {speedup:.1f}")
    return {"growth": growth, "direct_growth": direct_growth, "speedup": speedup}


if __name__ == "__main__":
    main()
