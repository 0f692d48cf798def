"""The physical lab (``simulate --physics fe``) at the demo campaign's size, and where its
time goes, against the lumped lab at the same size in the same run.

The demo's campaign: the six designs of :data:`stretchcap.virtual_lab.DESIGNS`, the paper's
6 samples each (4 for the two prediction-only designs), 32 samples, on 2 workers. The FE
lab's time is taken apart: the solves (:func:`stretchcap.virtual_lab.fe_lab.solve_all`, one
per design at :data:`stretchcap.paper.SOLVE_MESH`, three meshes and the mechanics' own
fourth, into an empty cache), the writing of the campaign from the cached solves (LCR logs,
frames, tensile logs) and ``analyze``. The lumped lab's simulate + analyze at the same size
is the baseline.

Goal (issue 23): the demo's size with ``--physics fe`` on 2 cores in ≤ 10 min, simulate and
analyze together (recorded as that wall time over 600 s, goal ≤ 1).

``quick()``: one design, 2 samples, the coarsest mesh and one level on a 5-point grid (the
test suite's FE campaign): the same phases in seconds, no goal.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any

from _harness import optional, record
from stretchcap.pipeline import analyze
from stretchcap.virtual_lab import DESIGNS, simulate_campaign

WORKERS = 2
GOAL_S = 600.0  # issue 23: ≤ 10 min for simulate + analyze on 2 cores


def _timed(fn: Any) -> tuple[Any, float]:
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _phases(
    root: Path, designs: list[str] | None, samples: int | None, fe: dict[str, Any]
) -> dict[str, float]:
    """Wall seconds of each phase: lumped simulate and analyze, FE solve, write, analyze."""
    from stretchcap.virtual_lab.fe_lab import solve_all

    kw: dict[str, Any] = {"designs": designs, "samples": samples, "workers": WORKERS}
    lumped, t_lumped = _timed(lambda: simulate_campaign(root / "lumped", **kw))
    _, t_lumped_an = _timed(lambda: analyze(lumped, root / "lumped-out", workers=WORKERS))
    _, t_solve = _timed(lambda: solve_all(DESIGNS, designs, None, WORKERS, fe))
    campaign, t_write = _timed(
        lambda: simulate_campaign(root / "fe", physics="fe", fe=fe, **kw)  # the cache is warm
    )
    fe_result, t_fe_an = _timed(lambda: analyze(campaign, root / "fe-out", workers=WORKERS))
    _print_truth(fe_result.results)
    return {
        "lumped simulate": t_lumped,
        "lumped analyze": t_lumped_an,
        "fe solve": t_solve,
        "fe write": t_write,
        "fe analyze": t_fe_an,
    }


def _print_truth(results: dict[str, Any]) -> None:
    """What the FE campaign's analysis gives against its solve, per design (for
    docs/physical-truth.md): the truth errors at ε_max and ν measured / FE mean / FE edge."""
    print("   | design | ε_max | (C/C0)_FE | empirical | empirical-incompr. | isotropic | "
          "ν_w meas./mean/edge | ν_t meas./mean/edge |")  # fmt: skip
    for name, d in (results.get("designs") or {}).items():
        err = d.get("truth_error")
        if not err:
            continue

        def pct(model: str, err: dict[str, Any] = err) -> str:
            v = err.get(model)
            return "—" if v is None else f"{100 * v:+.1f} %"

        def nu(direction: str, d: dict[str, Any] = d) -> str:
            p = d["truth_poisson"][direction]
            return "/".join("—" if p[k] is None else f"{p[k]:.3f}"
                            for k in ("measured", "fe_mean", "fe_edge"))  # fmt: skip

        print(f"   | {name} | {100 * d['truth_strain']:.0f} % | {d['truth_c_over_c0']:.3f} | "
              f"{pct('empirical')} | {pct('empirical-incompressible')} | {pct('isotropic')} | "
              f"{nu('nu_w')} | {nu('nu_t')} |")  # fmt: skip


def _report(label: str, t: dict[str, float], goal: bool) -> None:
    fe_total = t["fe solve"] + t["fe write"] + t["fe analyze"]
    lumped_total = t["lumped simulate"] + t["lumped analyze"]
    print(f"   {WORKERS} workers, {os.cpu_count()} CPUs (wall times)")
    for name, seconds in t.items():
        print(f"   {name:16} {seconds:7.1f} s")
    print(f"   FE lab total     {fe_total:7.1f} s   lumped lab total {lumped_total:7.1f} s")
    record(f"fe lab {label}: simulate+analyze FE / lumped", fe_total / lumped_total)
    simulate_fe = t["fe solve"] + t["fe write"]
    record(f"fe lab {label}: simulate FE / lumped", simulate_fe / t["lumped simulate"])
    for phase in ("fe solve", "fe write", "fe analyze"):
        record(f"fe lab {label}: {phase.removeprefix('fe ')} / FE total", t[phase] / fe_total)
    if goal:
        record(f"fe lab {label}: FE simulate+analyze / 10 min", fe_total / GOAL_S, 1.0)


def quick() -> None:
    """One design, two samples, the coarsest solve: the phases in seconds."""
    if optional("felupe", "fe lab") is None or optional("skfem", "fe lab") is None:
        return
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        fe = {"mesh": {"n_width": 4, "n_layer": 2, "n_air": 4}, "levels": 1,
              "grid": [0.0, 0.4, 0.8, 1.2, 1.6], "cache_dir": root / "cache"}  # fmt: skip
        print("   standard design, 2 samples, the coarsest mesh, one level")
        _report("quick", _phases(root, ["standard"], 2, fe), False)


def main() -> None:
    """The demo campaign's size at the FE lab's default mesh and grid."""
    if optional("felupe", "fe lab") is None or optional("skfem", "fe lab") is None:
        return
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        fe = {"cache_dir": root / "cache"}  # empty: every design is solved
        print("   the demo's size: 6 designs, 32 samples, paper.SOLVE_MESH, three levels")
        _report("demo", _phases(root, None, None, fe), True)


if __name__ == "__main__":
    main()
