"""The physical lab (``simulate --physics fe``) at the demo campaign's size, and where its
time goes, against the lumped lab at the same size in the same run.

The demo's campaign: the six designs of :data:`stretchcap.virtual_lab.DESIGNS`, the paper's
6 samples each (4 for the two prediction-only designs), 32 samples, on 2 workers. The FE
lab's time is taken apart: the solves (:func:`stretchcap.virtual_lab.fe_lab.solve_all`, one
per design at :data:`stretchcap.paper.SOLVE_MESH`, three meshes and the mechanics' own
fourth, into an empty cache; each section once: the six designs have four), the writing of the campaign from the cached solves (LCR logs,
frames, tensile logs) and ``analyze``. The lumped lab's simulate + analyze at the same size
is the baseline.

Goal (issue 23): the demo's size with ``--physics fe`` on 2 cores in ≤ 10 min, simulate and
analyze together (recorded as that wall time over 600 s, goal ≤ 1). The CPU time of every
phase (this process and its reaped workers) is printed and recorded beside the wall time:
on a machine shared with other work the wall time stretches and the CPU time much less (it
grows too on an oversubscribed machine: cache and memory contention), and the CPU time over
the 2 cores bounds the wall time on an idle machine from below (recorded against the goal
too).

The FE campaign is analysed a second time with ``free_edge`` (``analyze
--free-edge-correction``, the lab's own stack as a STACK.toml): the truth table then shows the
empirical model's C(ε_max) error with and without the correction (issue 23, goal ≤ 2 %), and
the corrected analysis's time against the plain one's.

``quick()``: one design, 2 samples, the coarsest mesh and one level on a 5-point grid (the
test suite's FE campaign): the same phases in seconds, no goal.
"""

from __future__ import annotations

import os
import resource
import tempfile
import time
from pathlib import Path
from typing import Any

from _harness import optional, record
from stretchcap.pipeline.free_edge import ALL_DESIGNS
from stretchcap.report import analyze  # as `stretchcap analyze` runs: figures and report too
from stretchcap.virtual_lab import DESIGNS, simulate_campaign

WORKERS = 2
GOAL_S = 600.0  # issue 23: ≤ 10 min for simulate + analyze on 2 cores


CPU: dict[str, float] = {}  # phase → CPU seconds of this process and its reaped workers


def _cpu() -> float:
    """CPU time [s] (user + system) of this process and of its reaped children."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn: Any, phase: str) -> tuple[Any, float]:
    """``fn()`` and its wall time [s]; its CPU time into :data:`CPU` (a figure that does
    not depend on what else the machine runs: the pools' workers are reaped by then)."""
    c, t = _cpu(), time.perf_counter()
    out = fn()
    wall = time.perf_counter() - t
    CPU[phase] = _cpu() - c
    return out, wall


def _phases(
    root: Path, designs: list[str] | None, samples: int | None, fe: dict[str, Any]
) -> dict[str, float]:
    """Wall seconds of each phase: lumped simulate and analyze, FE solve, write, analyze."""
    from stretchcap.virtual_lab.fe_lab import solve_all

    kw: dict[str, Any] = {"designs": designs, "samples": samples, "workers": WORKERS}
    lumped, t_lumped = _timed(lambda: simulate_campaign(root / "lumped", **kw), "lumped simulate")
    _, t_lumped_an = _timed(
        lambda: analyze(lumped, root / "lumped-out", workers=WORKERS), "lumped analyze"
    )
    _, t_solve = _timed(lambda: solve_all(DESIGNS, designs, None, WORKERS, fe), "fe solve")
    campaign, t_write = _timed(  # the cache is warm: writing only
        lambda: simulate_campaign(root / "fe", physics="fe", fe=fe, **kw), "fe write"
    )
    fe_result, t_fe_an = _timed(
        lambda: analyze(campaign, root / "fe-out", workers=WORKERS), "fe analyze"
    )
    stack = {ALL_DESIGNS: _stack_file(root, fe)}
    corrected, t_corr = _timed(
        lambda: analyze(campaign, root / "fe-corr", workers=WORKERS, free_edge=stack),
        "fe analyze, corrected",
    )
    _print_truth(fe_result.results, corrected.results)
    return {
        "lumped simulate": t_lumped,
        "lumped analyze": t_lumped_an,
        "fe solve": t_solve,
        "fe write": t_write,
        "fe analyze": t_fe_an,
        "fe analyze, corrected": t_corr,
    }


def _stack_file(root: Path, fe: dict[str, Any]) -> Path:
    """The FE lab's stack (the standard design's layers) as a STACK.toml in ``root``."""
    from stretchcap.virtual_lab.fe_lab import FE_DEFAULT_STACK, design_stack

    name = fe.get("stack") or FE_DEFAULT_STACK
    path = root / f"{name}.toml"
    path.write_text(design_stack(name, DESIGNS["standard"]).to_toml(name), encoding="utf-8")
    return path


def _print_truth(results: dict[str, Any], corrected: dict[str, Any]) -> None:
    """What the FE campaign's analysis gives against its solve, per design (for
    docs/physical-truth.md): the truth errors at ε_max, ν measured / FE mean / FE edge, and
    with the free-edge correction the empirical model's error, the corrected ν_t and the
    largest mesh error of the Δν_t applied."""
    print("   | design | ε_max | (C/C0)_FE | empirical | empirical-incompr. | isotropic | "
          "ν_w meas./mean/edge | ν_t meas./mean/edge | empirical, free-edge corrected | "
          "ν_t corrected | Δν_t mesh error |")  # fmt: skip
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

        c = corrected["designs"][name]
        c_err = c["truth_error"].get("empirical")
        c_nu = c["truth_poisson"]["nu_t"]["measured"]
        mesh = (c.get("free_edge_correction") or {}).get("max_mesh_error")
        print(f"   | {name} | {100 * d['truth_strain']:.0f} % | {d['truth_c_over_c0']:.3f} | "
              f"{pct('empirical')} | {pct('empirical-incompressible')} | {pct('isotropic')} | "
              f"{nu('nu_w')} | {nu('nu_t')} | "
              f"{'—' if c_err is None else f'{100 * c_err:+.1f} %'} | "
              f"{'—' if c_nu is None else f'{c_nu:.3f}'} | "
              f"{'—' if mesh is None else f'{mesh:.4f}'} |")  # fmt: skip


def _report(label: str, t: dict[str, float], goal: bool) -> None:
    fe_total = t["fe solve"] + t["fe write"] + t["fe analyze"]
    lumped_total = t["lumped simulate"] + t["lumped analyze"]
    print(f"   {WORKERS} workers, {os.cpu_count()} CPUs; wall and CPU time (this process and its "
          "workers: a machine shared with others stretches the wall time, the CPU time less)")  # fmt: skip
    for name, seconds in t.items():
        print(f"   {name:21} {seconds:7.1f} s wall  {CPU[name]:7.1f} s CPU")
    fe_cpu = sum(CPU[p] for p in ("fe solve", "fe write", "fe analyze"))
    print(f"   {'FE lab total':21} {fe_total:7.1f} s wall  {fe_cpu:7.1f} s CPU "
          f"(≥ {fe_cpu / WORKERS:.0f} s on {WORKERS} idle cores);"
          f" lumped lab total {lumped_total:7.1f} s wall")  # fmt: skip
    record(f"fe lab {label}: simulate+analyze FE / lumped", fe_total / lumped_total)
    simulate_fe = t["fe solve"] + t["fe write"]
    record(f"fe lab {label}: simulate FE / lumped", simulate_fe / t["lumped simulate"])
    for phase in ("fe solve", "fe write", "fe analyze"):
        record(f"fe lab {label}: {phase.removeprefix('fe ')} / FE total", t[phase] / fe_total)
    record(f"fe lab {label}: analyze free-edge corrected / plain, CPU time",
           CPU["fe analyze, corrected"] / CPU["fe analyze"])  # fmt: skip
    lumped_cpu = CPU["lumped simulate"] + CPU["lumped analyze"]
    record(f"fe lab {label}: FE / lumped, CPU time", fe_cpu / lumped_cpu)
    if goal:
        record(f"fe lab {label}: FE simulate+analyze wall / 10 min", fe_total / GOAL_S, 1.0)
        record(
            f"fe lab {label}: FE CPU / (10 min x {WORKERS} cores)", fe_cpu / (GOAL_S * WORKERS), 1.0
        )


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
